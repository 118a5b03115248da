"""Limit-cycle stability (taga_mj.analysis.floquet): the section's coordinates round-trip
exactly, the strike is located inside its step, the return map forgets translations,
has a fixed point and is smooth at the finite-difference step; Newton, the multipliers
and the decay measurement on maps with known answers; and (slow) the whole analysis:
the orbit is stable and an actual perturbation decays at the rate of the largest
multiplier."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.analysis import floquet as F
from taga_mj.analysis.gait import SIDES
from taga_mj.sim.engines.factory import make_engine
from taga_mj.model.functions import RAMP_WIDTH, ramp1
from taga_mj.config.load import load_config
from taga_mj.config.params import apply_overrides
from taga_mj.model.neural.sensory import CONTACT_SIGNALS

#: Strides of P iterated from the 60 s walk's strike: the orbit contracts by ~0.6 per
#: stride, so ~4e-3 (scaled) shrinks below 1e-9.
REFINE_STRIDES = 40
#: The orbit's period (`taga-mj experiment floquet`, MuJoCo native RK4, dt 0.25 ms; the
#: default configuration) [s].
PERIOD_S = 1.0839469863541689


@pytest.fixture(scope="module")
def orbit():
    """(return map, fixed point z* refined by iterating P, scale, the strike of the walk)."""
    cfg = load_config("default")
    pmap, cr = F.walk_to_section(cfg, F.WALK_S)
    z = pmap.section.to_z(cr.state)
    for _ in range(REFINE_STRIDES):
        z = pmap(z)
    return pmap, z, F.orbit_scales(pmap, z), cr


def test_z_to_state_to_z_is_exact(orbit):
    pmap, z, _, _ = orbit
    st = pmap.section.from_z(z, x_pelvis=3.7, t=2.0)
    np.testing.assert_allclose(pmap.section.to_z(st), z, rtol=0, atol=1e-14)
    assert st.t == 2.0 and st.q[B.X][B.PELVIS] == 3.7


def test_state_to_z_to_state_is_exact_up_to_what_z_drops(orbit):
    pmap, _, _, cr = orbit
    sec, st = pmap.section, cr.state
    back = sec.from_z(sec.to_z(st), x_pelvis=st.q[B.X][B.PELVIS], t=st.t)
    for a, b in ((back.q, st.q), (back.qd, st.qd), (back.c, st.c),
                 (back.latch.x_rest[sec.latched], st.latch.x_rest[sec.latched])):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    assert np.array_equal(back.latch.engaged, st.latch.engaged)


def test_section_refuses_another_latch_pattern(orbit):
    pmap, z, _, _ = orbit
    st = pmap.section.from_z(z)
    st.latch.engaged[B.CONTACTS.index("heel_l")] = True
    with pytest.raises(F.SectionError, match="latch pattern"):
        pmap.section.to_z(st)
    with pytest.raises(ValueError, match="right foot is free"):
        F.Section(pmap.engine, [True, False, False, True])


def test_section_needs_flat_ground():
    cfg = apply_overrides(load_config("default"), {"ground.terrain": "slope",
                                                   "ground.slope": 0.05})
    with pytest.raises(ValueError, match="flat ground"):
        F.Section(make_engine(cfg), [False, False, False, True])


def test_section_uses_the_engines_coordinates_and_terrain(orbit):
    pmap, _, _, _ = orbit
    assert pmap.section.coords is pmap.engine.coords
    assert pmap.section.terrain is pmap.engine.terrain


def test_strike_is_located_inside_its_step(orbit):
    pmap, z, _, _ = orbit
    _, cr = pmap.apply(z)
    steps = cr.state.t / pmap.engine.dt
    assert abs(steps - round(steps)) > 1e-3          # the period is off the step grid
    assert 0.0 < cr.fraction < 1.0
    assert cr.point == F.HEEL_R
    pos, _, _ = B.contact_kinematics(cr.state.q, cr.state.qd, pmap.section.cfg.body)
    assert abs(pos[F.HEEL_R, 1] - pmap.section.cfg.ground.height) < 1e-12   # at the ground [m]
    assert abs(pmap.section.heel_height(cr.state)) < 1e-12
    eng = cr.state.latch.engaged
    assert not eng[F.HEEL_R] and not eng[F.TOE_R]    # free at the strike, latched next step
    st = cr.state.copy()
    pmap.runner.advance(st, 1, check_fall=False)
    assert st.latch.engaged[F.HEEL_R]


def test_return_map_has_the_refined_fixed_point(orbit):
    pmap, z, scale, _ = orbit
    Pz, T = pmap.stride(z)
    assert F.scaled_max(Pz - z, scale) < 1e-8
    assert 1.0 < T < 1.3
    assert T == pytest.approx(PERIOD_S, abs=1e-8)


def test_translation_leaves_P_unchanged(orbit):
    pmap, z, scale, _ = orbit
    at0, cr0 = pmap.apply(z, x_pelvis=0.0)
    at12, cr12 = pmap.apply(z, x_pelvis=12.3)
    assert F.scaled_max(at12 - at0, scale) < 1e-10      # measured 2e-13
    assert abs(cr12.state.t - cr0.state.t) < 1e-12
    dx = cr12.state.q[B.X][B.PELVIS] - cr0.state.q[B.X][B.PELVIS]
    assert abs(dx - 12.3) < 1e-9


@pytest.mark.parametrize("name", ["qpos:hip_r", "u:trunk_ext", "u:hip_flex_r",
                                  "x_rest-x_pelvis:toe_l"])
def test_P_is_smooth_at_the_fd_step(orbit, name):
    """Central differences (scaled) at the step and at a tenth of it agree to the
    rounding of P (measured 2e-7; the loop's own P, located=False, differs by 9e-3 in
    the hip_r column)."""
    pmap, z, scale, _ = orbit
    i = pmap.section.names.index(name)
    e = np.zeros(z.shape[0])

    def column(h):
        e[i] = h * scale[i]
        return (pmap(z + e) - pmap(z - e)) / (2 * e[i]) * scale[i] / scale
    assert np.max(np.abs(column(F.FD_STEP) - column(F.FD_STEP / 10))) < 2e-6


def test_coordinate_indices():
    """The z layout of the module docstring: 9 qpos, 10 qvel, 28 neurons, then the
    rest points (the indices the smoothness test once named by number)."""
    sec = F.Section(make_engine(load_config("default")), [False, False, False, True])
    assert sec.n == 48
    assert [sec.names[i] for i in (3, 20, 21, 47)] == [
        "qpos:hip_r", "u:trunk_ext", "u:hip_flex_r", "x_rest-x_pelvis:toe_l"]


def test_section_normal_is_the_heels_height_gradient(orbit):
    """The exact dh/dz (coordinate Jacobian) against central differences of the heel's
    height itself (step 1e-7 of the ranges: truncation and rounding ~1e-8)."""
    pmap, z, scale, _ = orbit
    sec = pmap.section
    g = F.heel_gradient(sec, z)
    fd = np.zeros(sec.n)
    for i in range(sec.n):
        e = np.zeros(sec.n)
        e[i] = 1e-7 * scale[i]
        fd[i] = (sec.heel_height(sec.from_z(z + e)) - sec.heel_height(sec.from_z(z - e))) / (
            2 * e[i])
    np.testing.assert_allclose(g, fd, rtol=0, atol=1e-6 * np.max(np.abs(fd)))
    assert np.all(g[len(F.QPOS_KEPT):] == 0.0)      # no velocity, neuron or rest point enters
    assert abs(g[0] - 1.0) < 1e-12                   # rootz lifts the heel one for one


def test_foot_force_is_the_argument_of_the_loops_contact_signals(orbit):
    """ramp1(foot_force) is the loop's own s_ron, s_lon (eq. 24) along a stride."""
    pmap, z, _, _ = orbit
    runner, st = pmap.runner, pmap.section.from_z(z)
    seen = set()
    for _ in range(300):
        runner.advance(st, 15, check_fall=False)
        for side in SIDES:
            f = F.foot_force(runner, st, side)
            s_on = runner.work.contact[CONTACT_SIGNALS.index(f"s_{side}on")]
            assert ramp1(f) == s_on
            seen.add((side, f >= RAMP_WIDTH))
    assert len(seen) == 4                            # each foot loaded and unloaded


def _linear_map(rng, n=6, radius=0.7):
    """z -> A (z - z0) + z0 + a small quadratic term, A with a complex leading pair of
    magnitude ``radius``."""
    th = 1.9
    D = np.zeros((n, n))
    D[:2, :2] = radius * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    D[2:, 2:] = np.diag(np.linspace(0.5, 0.05, n - 2))
    V = rng.normal(size=(n, n))
    A = V @ D @ np.linalg.inv(V)
    z0 = rng.normal(size=n)
    return A, z0, lambda z: (A @ (z - z0) + z0 + 0.01 * (z - z0) ** 2, 1.0)


def test_newton_finds_the_fixed_point_and_its_multipliers():
    A, z0, stride = _linear_map(np.random.default_rng(3))
    fp = F.fixed_point(stride, z0 + 0.05, np.ones(z0.shape[0]))
    assert fp.residual < F.TOL and len(fp.history) <= 6
    np.testing.assert_allclose(fp.z, z0, atol=1e-10)
    lam = F.multipliers(fp.jacobian)
    want = np.linalg.eigvals(A)
    np.testing.assert_allclose(np.sort(np.abs(lam)), np.sort(np.abs(want)), atol=1e-7)
    assert np.all(np.diff(np.abs(lam)) <= 0)
    assert abs(abs(lam[0]) - 0.7) < 1e-7


def test_simulated_decay_measures_the_leading_multiplier():
    _, z0, stride = _linear_map(np.random.default_rng(4))
    scale = np.linspace(0.5, 2.0, z0.shape[0])       # distances are in scaled coordinates
    d = F.simulated_decay(stride, z0, scale, size=1e-4, n_strides=40,
                          first=10, floor=1e-14, rng=np.random.default_rng(0))
    assert abs(d.ratio - 0.7) < 0.01
    assert d.distance[0] == pytest.approx(1e-4)
    u = np.random.default_rng(0).standard_normal(z0.shape[0])    # replay it here
    z = z0 + 1e-4 * scale * u / np.linalg.norm(u)
    for k in range(1, 41):
        z = stride(z)[0]
        assert d.distance[k] == pytest.approx(np.linalg.norm((z - z0) / scale), rel=1e-12)
    assert (d.first, d.last) == (10, 40) and np.all(d.periods == 1.0)


def test_half_decay_strides():
    assert F.half_decay_strides(0.5) == pytest.approx(1.0)
    assert F.half_decay_strides(0.25) == pytest.approx(0.5)
    assert math.isinf(F.half_decay_strides(1.0)) and math.isinf(F.half_decay_strides(1.2))


@pytest.mark.slow
def test_whole_analysis_is_stable_and_the_simulated_decay_agrees(tmp_path):
    """`taga-mj experiment floquet` (floquet.main): 1 to 4 minutes on 2 cores."""
    assert F.main(tmp_path) == 0
    r = json.loads((tmp_path / F.RESULT_FILE).read_text())
    for key in ("multipliers", "max_abs", "half_decay_strides", "simulated_decay_ratio",
                "fixed_point_residual", "period_s", "dimension", "coordinates", "fd_step",
                "wall_s", "config", "engine"):
        assert key in r, key
    lam = np.array(r["multipliers"])
    mags = np.hypot(lam[:, 0], lam[:, 1])
    assert len(lam) == r["dimension"] == len(r["coordinates"])
    assert r["dimension"] == 48                      # 9 + 10 + 28 + the toe_l rest point
    assert np.all(np.diff(mags) <= 1e-12) and r["max_abs"] == pytest.approx(mags[0])
    assert r["max_abs"] < 1.0
    assert r["half_decay_strides"] == pytest.approx(math.log(0.5) / math.log(r["max_abs"]))
    # the published numbers (docs, "Stability of the limit cycle"; the default
    # configuration: p_i3 = 8000, p_12 = 0.30)
    np.testing.assert_allclose(lam[:6], [[0.1561, 0.2585], [0.1561, -0.2585],
                                         [0.1226, 0.1369], [0.1226, -0.1369],
                                         [-0.1732, 0.0366], [-0.1732, -0.0366]], atol=1e-4)
    assert r["max_abs"] == pytest.approx(0.3020, abs=1e-4)
    assert r["half_decay_strides"] == pytest.approx(0.579, abs=0.005)
    assert r["period_s"] == pytest.approx(PERIOD_S, abs=1e-8)
    assert np.min(mags) < 1e-8                       # the section normal's multiplier 0
    assert len(r["newton_residuals"]) == 4 and np.all(np.diff(r["newton_residuals"]) < 0)
    assert r["fixed_point_residual"] < F.TOL
    assert r["section_normal_gain"] < 1e-6
    # measured 0.298 against 0.302 (seed 0); the complex pair's turning and the
    # subdominant modes keep the two from agreeing better than a few per cent
    assert abs(r["simulated_decay_ratio"] - r["max_abs"]) < 0.05 * r["max_abs"]
    assert r["fd_step_check"]["max_abs"] == pytest.approx(r["max_abs"], rel=0.01)
    # the loop's own return map (floquet.LoopMap) on the schemes fourth order in every
    # force, switches located: Newton converges, the two schemes agree, and the largest
    # |multiplier| is the analysis's to 0.025 (measured 0.2810 coupled, 0.2815 reference,
    # against the analysis's 0.3020 at 0.25 ms; the analysis, on native RK4, gives 0.357
    # at 0.125 ms and 0.2835 at 0.0625 ms: its own step error, docs/experiments.md,
    # "Stability of the limit cycle")
    maps = {lp["label"]: lp for lp in r["loop_maps"]}
    pair = ("MuJoCo coupled RK4, located", "reference engine, located")
    for label in pair:
        lp = maps[label]
        assert lp["fixed_point_residual"] < 1e-8, label
        assert abs(lp["max_abs"] - r["max_abs"]) < 0.025, (label, lp["max_abs"])
        assert lp["period_s"] == pytest.approx(1.0839171, abs=1e-6)
    assert abs(maps[pair[0]]["max_abs"] - maps[pair[1]]["max_abs"]) < 2e-3


def test_the_loops_own_map_lands_on_the_section():
    """floquet.LoopMap: P(z) is the state the located loop landed on at the next right
    heel strike (the heel on the ground to 1e-9 m, read as free), one stride later."""
    pmap, hit = F.loop_to_section(load_config("default"), 10.0)
    assert hit.latch.engaged[F.HEEL_R] and not hit.latch.engaged[F.TOE_R]
    z0 = pmap.to_z(hit)
    z1, period = pmap.stride(z0)
    st = pmap.section.from_z(z1)
    assert not st.latch.engaged[F.HEEL_R]
    assert abs(pmap.section.heel_height(st)) < 1e-9
    assert 1.0 < period < 1.3
    with pytest.raises(ValueError, match="located"):
        F.LoopMap(F.make_runner(load_config("default", ["sim.switching=held"]),
                                F.SCHEME), pmap.section.engaged)
