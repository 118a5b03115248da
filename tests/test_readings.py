"""The readings of the printed paper (taga_mj.studies.readings): each switch at taga-mj's
reading is the configuration as it was, each other reading changes what it should,
and the campaign's design covers every pair of readings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from taga_mj.model.body import segments as B
from taga_mj.studies import readings as R
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.body.ground import ContactLatch, update_latches
from taga_mj.model.neural.motor import joint_matrix, rhythmic_torques
from taga_mj.model.neural.rhythm import time_constants
from taga_mj.errors import ConfigError
from taga_mj.config.packing import pack, pack_group
from taga_mj.config.params import apply_overrides
from taga_mj.model.body.passive import passive_torques
from taga_mj.model.neural.sensory import (RAMP, STEP, ContactSignals, Sensory, contact_signals,
                                          contact_signals_read, cop_velocity, global_angle_of,
                                          global_states, global_states_read, indicator,
                                          moving_cop_correction)

C = {n: i for i, n in enumerate(B.CONTACTS)}


def _with(cfg, **sets):
    return apply_overrides(cfg, {k.replace("__", "."): v for k, v in sets.items()})


# -- taga-mj's readings are the configuration as it was ----------------------------------

def test_first_level_of_every_reading_is_the_paper_configuration(cfg):
    for r in R.READINGS:
        assert apply_overrides(cfg, r.levels[0][1]) == cfg, r.key


def test_design_first_point_is_the_paper_configuration_bit_for_bit(cfg):
    _, rows = R.design()
    assert rows[0] == (0,) * len(R.READINGS)
    assert np.array_equal(pack(apply_overrides(cfg, R.overrides_of(rows[0]))), pack(cfg))


def test_every_level_is_a_valid_configuration(cfg):
    for r in R.READINGS:
        assert len(set(r.names)) == len(r.names) >= 2
        for name, o in r.levels:
            apply_overrides(cfg, o, source=f"{r.key}={name}")
    with pytest.raises(ConfigError, match="choose one of"):
        apply_overrides(cfg, {"sensory.phidot": "sometimes"})


# -- each other reading changes what it should --------------------------------------------

def test_adaptation_readings_of_eq8(cfg):
    tau, tp = time_constants(cfg.oscillator)
    assert tp[0] == cfg.oscillator.tau_prime_trunk and tp[5] == cfg.oscillator.tau_prime_limb
    _, tp1 = time_constants(dataclasses.replace(cfg.oscillator, adaptation="unit"))
    assert np.all(tp1 == 1.0)
    tau2, tp2 = time_constants(dataclasses.replace(cfg.oscillator, adaptation="tau"))
    assert np.array_equal(tp2, tau2) and np.array_equal(tau2, tau)


def test_second_tau_line_of_list_Jb(cfg):
    tau, _ = time_constants(dataclasses.replace(cfg.oscillator, tau_limb_line="second"))
    assert tau[0] == cfg.oscillator.tau_trunk
    assert np.all(tau[2:] == cfg.oscillator.tau_prime_limb)


def test_eq15_as_printed_has_no_right_ankle_torque(cfg):
    Cm = joint_matrix(cfg.muscle)
    Cp = joint_matrix(dataclasses.replace(cfg.muscle, second_Ta5="printed"))
    ankle_r = B.JOINTS.index("ankle_r") if "ankle_r" in B.JOINTS else 5
    assert np.any(Cm[ankle_r] != 0) and np.all(Cp[ankle_r] == 0)
    rows = [j for j in range(7) if j != ankle_r]
    assert np.array_equal(Cm[rows], Cp[rows])


def test_knee_flexion_limit_sign_of_Tp4_as_printed(cfg):
    theta = np.full(8, math.pi / 2)
    excess = 0.1
    theta[B.SHANK_R] = theta[B.THIGH_R] + 5 * math.pi / 6 + excess   # right knee beyond its limit
    theta[B.SHANK_L] = theta[B.THIGH_L] + 5 * math.pi / 6 + excess   # left knee as well
    dtheta = np.zeros(8)
    T, Tp = np.empty(7), np.empty(7)
    passive_torques(theta, dtheta, pack_group(cfg.passive), T)
    passive_torques(theta, dtheta,
                    pack_group(dataclasses.replace(cfg.passive, knee_flex_limit="printed")), Tp)
    assert T[3] == pytest.approx(cfg.passive.k1 * excess)
    assert Tp[3] == pytest.approx(-cfg.passive.k1 * excess)
    assert Tp[4] == T[4] and np.array_equal(np.delete(T, 3), np.delete(Tp, 3))


def test_eq29_right_limb_with_s_lon_as_printed(cfg):
    fu = np.linspace(0.5, 2.0, 14)
    c = ContactSignals(1.0, 0.0, 0.0, 1.0, 1.0, 0.0)       # right foot on, left off
    T, Tp = np.empty(20), np.empty(20)
    rhythmic_torques(fu, c, 1.0, 0.0, pack_group(cfg.rhythmic), T)
    rhythmic_torques(fu, c, 1.0, 0.0,
                     pack_group(dataclasses.replace(cfg.rhythmic, right_contact="printed")), Tp)
    changed = [3, 4, 7, 8, 12, 15, 16]                     # T_mr numbers (reading right_contact)
    for i in range(1, 21):
        if i in changed:
            assert Tp[i - 1] == 0.0 and T[i - 1] > 0.0, i  # s_lon = 0, s_roff = 0
        else:
            assert Tp[i - 1] == T[i - 1], i                # T_mr19 keeps s_ron


def test_indicator_ramp_and_step():
    assert indicator(0.005, RAMP) == 0.5 and indicator(0.005, STEP) == 1.0
    assert indicator(0.0, STEP) == 0.0 and indicator(-1e-9, STEP) == 0.0
    assert indicator(2.0, RAMP) == indicator(2.0, STEP) == 1.0


def test_contact_signals_with_steps():
    F = np.zeros((4, 2))
    F[C["heel_r"], 1] = 0.002                               # 1(0.002) = 0.2 as a ramp
    pos = np.zeros((4, 2))
    pos[C["heel_r"], 0], pos[C["heel_l"], 0] = 0.503, 0.5
    dx = pos[C["heel_r"], 0] - pos[C["heel_l"], 0]
    assert contact_signals_read(F, dx, RAMP, RAMP) == contact_signals(F, pos)
    c = contact_signals_read(F, 0.003, STEP, RAMP)
    assert (c.s_ron, c.s_roff, c.s_lon) == (1.0, 0.0, 0.0) and c.s_r == pytest.approx(0.3)
    c = contact_signals_read(F, 0.003, RAMP, STEP)
    assert c.s_ron == pytest.approx(0.2) and (c.s_r, c.s_l) == (1.0, 0.0)


def test_global_states_with_a_step_in_phi():
    c = ContactSignals(s_ron=1.0, s_roff=0.0, s_lon=0.0, s_loff=1.0, s_r=0.0, s_l=0.0)
    phi = math.pi / 2 - 0.004
    assert global_states_read(c, phi, RAMP) == global_states(c, phi)
    assert global_states(c, phi)[1] == pytest.approx(0.4)
    assert global_states_read(c, phi, STEP)[1:3] == (1.0, 0.0)


def _list_k_frame(cfg):
    from taga_mj.model.frame import BodyFrame
    from taga_mj.model.body.ground import ground_forces
    geom = B.Geometry.from_params(cfg.body)
    q, qd = B.initial_state(cfg, geom)
    pos, vel, _ = B.contact_kinematics(q, qd, cfg.body)
    g = pack_group(cfg.ground)
    latch = ContactLatch()
    update_latches(pos, latch.engaged, latch.x_rest, g)
    F = np.empty((4, 2))
    ground_forces(pos, vel, latch.engaged, latch.x_rest, g, pack_group(cfg.extensions), F)
    return BodyFrame(q, qd, pos, vel, F, latch, np.zeros(7)), vel


def test_s_r_from_the_feet_centres(cfg):
    frame, _ = _list_k_frame(cfg)
    q = np.array(frame.q, float)
    feet = q[B.FOOT_R] - q[B.FOOT_L]
    assert feet > 0.01                                     # list K: the right foot ahead
    pos = frame.pos.copy()
    pos[C["heel_l"], 0] = pos[C["heel_r"], 0] + 0.05        # but the left heel ahead
    frame = dataclasses.replace(frame, pos=pos) if dataclasses.is_dataclass(frame) \
        else frame._replace(pos=pos)
    s_h = Sensory(cfg)(frame).contact
    s_f = Sensory(_with(cfg, sensory__ahead_points="feet"))(frame).contact
    assert (s_h.s_r, s_h.s_l) == (0.0, 1.0)
    assert (s_f.s_r, s_f.s_l) == (1.0, 0.0)


def test_cop_velocity_of_one_loaded_point_is_its_velocity(cfg):
    frame, vel = _list_k_frame(cfg)
    F = np.zeros((4, 2))
    k = C["heel_l"]
    F[k, 1] = 100.0
    x_r = frame.pos[:, 0].copy()
    g = pack_group(cfg.ground)
    xd, yd = cop_velocity(np.asarray(frame.q), np.asarray(frame.qd), frame.pos, F,
                          frame.latch.x_rest, x_r, x_r[k], 0.0, g, 0.0)
    assert xd == pytest.approx(vel[k, 0], rel=1e-12) and yd == 0.0      # flat ground
    xd_l, _ = cop_velocity(np.asarray(frame.q), np.asarray(frame.qd), frame.pos, F,
                           frame.latch.x_rest, frame.latch.x_rest.copy(),
                           frame.latch.x_rest[k], 1.0, g, 0.0)
    assert xd_l == 0.0                                     # a latched place does not move
    assert math.isnan(cop_velocity(np.asarray(frame.q), np.asarray(frame.qd), frame.pos,
                                   np.zeros((4, 2)), frame.latch.x_rest, x_r, 0.0, 0.0, g,
                                   0.0)[0])


def test_moving_cop_phidot_is_the_full_derivative_of_eq5():
    x_cg, y_cg, xd, yd = 0.02, 0.95, 1.1, -0.1
    x_cp, y_cp, xd_cp, yd_cp = 0.1, 0.0, 0.4, 0.05
    h = 1e-7
    phi0, phidot = global_angle_of(x_cg, y_cg, xd, yd, x_cp, y_cp)
    phi1, _ = global_angle_of(x_cg + xd * h, y_cg + yd * h, xd, yd, x_cp + xd_cp * h,
                              y_cp + yd_cp * h)
    full = phidot + moving_cop_correction(x_cg, y_cg, x_cp, y_cp, xd_cp, yd_cp)
    assert full == pytest.approx((phi1 - phi0) / h, rel=1e-5)
    assert abs(full - phidot) > 0.1
    assert moving_cop_correction(x_cg, y_cg, math.nan, math.nan, 1.0, 1.0) == 0.0


def test_phidot_reading_reaches_the_sensory_block(cfg):
    frame, _ = _list_k_frame(cfg)
    a = Sensory(cfg)(frame).angle
    b = Sensory(_with(cfg, sensory__phidot="cop_moving"))(frame).angle
    assert a.phi == b.phi and a.phidot != b.phidot


def test_latch_by_foot_keeps_a_rest_point_while_the_foot_is_down(cfg):
    for rule, kept in (("point", False), ("foot", True)):
        g = pack_group(dataclasses.replace(cfg.ground, latch=rule))
        latch = ContactLatch()
        h, t = C["heel_r"], C["toe_r"]
        pos = np.array([[1.0, 0.01], [2.0, 0.05], [1.2, 0.05], [2.2, 0.05]])
        pos[h], pos[t] = (0.30, -0.002), (0.50, -0.001)
        update_latches(pos, latch.engaged, latch.x_rest, g)
        assert latch.engaged[h] and latch.engaged[t]
        pos[h] = (0.31, 0.001)                 # the heel rises, the toe stays down
        update_latches(pos, latch.engaged, latch.x_rest, g)
        assert latch.engaged[h] == kept, rule
        pos[h] = (0.32, -0.001)                # and comes down again
        update_latches(pos, latch.engaged, latch.x_rest, g)
        assert latch.x_rest[h] == (0.30 if kept else 0.32), rule
        pos[h], pos[t] = (0.4, 0.01), (0.6, 0.01)   # the whole foot off: released
        update_latches(pos, latch.engaged, latch.x_rest, g)
        assert not latch.engaged[h] and not latch.engaged[t], rule


def test_left_hip_start_readings(cfg):
    r = next(r for r in R.READINGS if r.key == "left_hip_start")
    for name, o in r.levels:
        c0 = NeuralController(apply_overrides(cfg, o)).initial_state()
        u5, u6 = c0[4], c0[5]
        assert (u5, u6) == {"printed": (1.0, 1.0), "u5=-1": (-1.0, 1.0),
                            "u6=-1": (1.0, -1.0)}[name]
        assert np.all(c0[14:] == cfg.initial.v)


# -- the design -------------------------------------------------------------------------

def test_design_is_the_full_factorial_of_the_defensible_readings_and_pairwise(cfg):
    assert R.full_size() > R.FULL_LIMIT
    defensible = [i for i, r in enumerate(R.READINGS) if not r.literal]
    assert R.full_size([R.READINGS[i] for i in defensible]) <= R.FULL_LIMIT
    kind, rows = R.design()
    assert kind == "full+pairwise"
    assert len(set(rows)) == len(rows)
    literal_default = [r for r in rows if all(r[i] == 0 for i in range(len(r))
                                              if i not in defensible)]
    assert len(literal_default) == R.full_size([R.READINGS[i] for i in defensible])


def test_design_covers_every_pair_of_readings():
    _, rows = R.design()
    levels = [len(r.levels) for r in R.READINGS]
    covered = set().union(*[R._pairs(r) for r in rows])
    assert covered == R.all_pairs(levels)
    for row in rows:
        assert all(0 <= a < k for a, k in zip(row, levels))


def test_design_holds_every_reading_alone():
    _, rows = R.design()
    for i, r in enumerate(R.READINGS):
        for a in range(1, len(r.levels)):
            alone = tuple(a if j == i else 0 for j in range(len(R.READINGS)))
            assert alone in rows, (r.key, a)


@pytest.mark.parametrize("levels", [(2, 2, 2), (3, 2, 2, 3), (2,) * 9, (4, 3, 2)])
def test_covering_design_on_small_cases(levels):
    rows = R.covering_design(levels, seed=3)
    assert set().union(*[R._pairs(r) for r in rows]) == R.all_pairs(levels)
    assert rows == R.covering_design(levels, seed=3)


def test_full_factorial_when_small():
    small = R.READINGS[:3]
    kind, rows = R.design(small)
    assert kind == "full" and len(rows) == R.full_size(small) == 12


def test_every_reading_is_different_in_its_configuration(cfg):
    # a level changes the packed parameters or the initial conditions
    for r in R.READINGS:
        base = apply_overrides(cfg, r.levels[0][1])
        for name, o in r.levels[1:]:
            other = apply_overrides(cfg, o)
            assert (not np.array_equal(pack(base), pack(other))
                    or base.initial != other.initial), (r.key, name)


def test_paper_values_fall_at_1233_ms_and_the_runs_take_overrides(tmp_path, cfg):
    from taga_mj.studies.pool import Point
    task = R._task(1.5, ())
    rec = task(Point("run-0000", 0, R.overrides_of((0,) * len(R.READINGS))))
    assert rec["status"] == "fell" and rec["t_fall"] == pytest.approx(1.233, abs=0.002)
    with pytest.raises(ConfigError):
        R._task(1.0, ("sim.nonsense=1",)).base()


# -- the campaign and its command ---------------------------------------------------------

def _two_readings():
    return tuple(r for r in R.READINGS if r.key in ("knee_flex_limit", "latch"))


def test_campaign_writes_its_tables_and_resumes(tmp_path):
    from taga_mj.studies.sweep import SweepError
    two = _two_readings()
    res = R.run(tmp_path, jobs=1, screen_s=0.4, confirm_s=0.5, readings=two)
    assert res["design"] == "full" and res["n_points"] == 4
    assert res["n_screen_walking"] == 4 and res["n_walkers"] == 4      # no fall before 1.2 s
    assert [r["changed"] for r in res["rows"]][0].startswith("as taga-mj")
    assert len(list((tmp_path / "screen" / "runs").glob("*.json"))) == 4
    assert len(list((tmp_path / "confirm" / "runs").glob("*.json"))) == 4
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "screen" / "runs").glob("*.json")}
    again = R.run(tmp_path, jobs=1, screen_s=0.4, confirm_s=0.5, readings=two, resume=True)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps         # nothing run again
    assert [r["screen_t_fall"] for r in again["rows"]] == [r["screen_t_fall"] for r in res["rows"]]
    with pytest.raises(SweepError, match="--resume"):
        R.run(tmp_path, jobs=1, screen_s=0.4, confirm_s=0.5, readings=two)
    md = R.results_markdown(res)
    assert "4 walk 0.4 s" in md and "`latch` | `foot` | 2 | 2" in md


def test_campaign_takes_overrides_for_every_run(tmp_path):
    res = R.run(tmp_path, jobs=1, screen_s=0.3, confirm_s=0.3, readings=_two_readings()[:1],
                sets=("sim.dt=0.0005", "sim.record_dt=0.005"))
    assert res["sets"] == ["sim.dt=0.0005", "sim.record_dt=0.005"]
    task = __import__("json").loads((tmp_path / "screen" / "sweep.json").read_text())["task"]
    assert task["fields"]["sets"] == ["sim.dt=0.0005", "sim.record_dt=0.005"]


def test_command_line_passes_jobs_resume_and_set(monkeypatch, tmp_path):
    from taga_mj.cli import main
    seen = {}

    def fake_main(out, *, jobs=None, dask=None, resume=False, sets=()):
        seen.update(out=out, jobs=jobs, resume=resume, sets=sets)
        return 0

    monkeypatch.setattr(R, "main", fake_main)
    assert main(["experiment", "readings", "--jobs", "1", "--resume", "--set",
                 "sim.dt=0.000125", "--out", str(tmp_path / "r")]) == 0
    assert seen["jobs"] == 1 and seen["resume"] and seen["sets"] == ("sim.dt=0.000125",)


def test_analyses_without_overrides_refuse_set(capsys, tmp_path):
    from taga_mj.cli import main
    assert main(["experiment", "robustness", "--set", "sensory.q6=2.9",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--set" in capsys.readouterr().err
