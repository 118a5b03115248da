"""The extensions (config group 'extensions'), **not in Taga 1995**: off in every
shipped configuration but human-extended (the fit to human gait), so that the default's
run is bit for bit what it is without them; each
term, when on, what its equation says (ext. 1-3: taga_mj.model.neural.motor.
extension_torques; ext. 4, the heel pad: taga_mj.model.body.ground.heel_pad).

The golden end states and trajectory hashes of tests/data/golden_default_bits.json were
made on the code before the extensions (commit 908e115) by scripts/golden_bits.py."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from taga_mj.config.load import load_config, named_configs
from taga_mj.config.packing import EXT0, EXT_AT, pack_group, packed_index, packed_value
from taga_mj.config.params import apply_overrides
from taga_mj.errors import ConfigError
from taga_mj.model.body import segments as B
from taga_mj.model.body.ground import HEEL_L, HEEL_R, center_of_pressure, ground_forces, heel_pad
from taga_mj.model.body.passive import joint_angles
from taga_mj.model.neural import motor
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.neural.sensory import ContactSignals, cop_velocity
from taga_mj.sim.engines.factory import make_engine
from taga_mj.sim.simulate import simulate

DATA = Path(__file__).parent / "data"
GAINS = ("k_swing_ankle", "b_swing_ankle", "k_swing_hip", "b_swing_hip", "k_stance_knee",
         "b_stance_knee", "heel_pad_depth")
J = B.JOINTS.index


# -- off by default, and then the paper's model bit for bit ---------------------------------

#: The shipped configurations that switch the extensions on (the fits to people; each
#: file's header says they are not Taga 1995).
EXTENDED = ("human-extended", "human")


def test_the_extensions_are_off_in_every_shipped_configuration_but_the_human_fits():
    names = named_configs()
    assert "default" in names and "paper" in names and set(EXTENDED) <= set(names)
    for name in names:
        e = load_config(name).extensions
        assert all(getattr(e, g) == 0.0 for g in GAINS) != (name in EXTENDED), name


@pytest.fixture(scope="module")
def golden():
    return json.loads((DATA / "golden_default_bits.json").read_text())


_RUNS: dict = {}


def trajectory_hash(res) -> str:
    """sha256 of the float64 bytes of the recorded q, qd and c (scripts/golden_bits.py)."""
    h = hashlib.sha256()
    for a in (res.q, res.qd, res.c):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def _run(cfg, engine: str, duration: float):
    key = (json.dumps(cfg.to_dict(), sort_keys=True), engine, duration)
    if key not in _RUNS:
        _RUNS[key] = simulate(make_engine(cfg, engine), NeuralController(cfg), duration)
    return _RUNS[key]


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_the_default_runs_bit_for_bit_as_before_the_extensions(golden, engine):
    """The default's 2 s walk from list K on each engine's default scheme: its end state
    and every record of q, qd and c are the bits of the code before the group existed."""
    g = golden["engines"][engine]
    res = _run(load_config("default"), engine, golden["duration_s"])
    assert res.q.shape[0] == g["n_records"] and res.final.t == float.fromhex(g["t_end"])
    for name in ("q", "qd", "c"):
        want = np.array([float.fromhex(x) for x in g[f"final_{name}"]])
        got = getattr(res.final, name)
        assert np.array_equal(got, want), (name, np.max(np.abs(got - want)))
    assert trajectory_hash(res) == g["trajectory_sha256"]


def test_every_extension_at_zero_is_the_default_bit_for_bit(tmp_path):
    """An explicit [extensions] table, every gain 0 and every set angle moved, runs the
    default's walk bit for bit: the set angles act through their gains only."""
    f = tmp_path / "zero.toml"
    f.write_text('base = "default"\n[extensions]\n'
                 + "".join(f"{g} = 0.0\n" for g in GAINS)
                 + "swing_ankle_angle = 0.7\nswing_hip_angle = 0.4\nstance_knee_angle = -0.3\n")
    cfg = load_config(str(f))
    assert cfg.extensions.swing_hip_angle == 0.4 and cfg.name == "zero"
    a = _run(load_config("default"), "reference", 2.0)
    b = _run(cfg, "reference", 2.0)
    for k in ("q", "qd", "c", "T_a"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k


# -- ext. 1-3: the impedance terms, on the muscles of eq. 30 --------------------------------

def _state(rng):
    th = math.pi / 2 + rng.normal(0.0, 0.3, 8)
    th[B.FOOT_R], th[B.FOOT_L] = 1.0 + rng.normal(0.0, 0.2, 2)
    return th, rng.normal(0.0, 2.0, 8)


#: term: (gain fields, set angle field, joint kind, gate: 'swing' s_roff/s_loff or
#: 'stance' s_rst/s_lst, sign of the extensor torque per unit (d - a)).
TERMS = {
    "swing_ankle": (("k_swing_ankle", "b_swing_ankle"), "swing_ankle_angle", "ankle", "swing", 1.0),
    "swing_hip": (("k_swing_hip", "b_swing_hip"), "swing_hip_angle", "hip", "swing", 1.0),
    "stance_knee": (("k_stance_knee", "b_stance_knee"), "stance_knee_angle", "knee", "stance",
                    -1.0),
}


@pytest.mark.parametrize("term", list(TERMS))
def test_each_impedance_extension_is_its_restoring_spring_and_damper(default_cfg, term):
    """Ext. 1-3 through eq. 15: the joint torque (extensor positive) of each limb gains
    gate (k (d - a) + b w) at the ankle and hip, gate (k (a - d) - b w) at the knee, with
    d, w eq. 12's joint angle and its rate (passive.joint_angles), the gate s_roff, s_loff
    (swing) or s_rst, s_lst (stance); nothing at any other joint."""
    (kf, bf), af, joint, gate, sign = TERMS[term]
    k, b, a = 37.0, 2.5, {"ankle": 0.66, "hip": 0.45, "knee": -0.25}[joint]
    ep = pack_group(dataclasses.replace(default_cfg.extensions, **{kf: k, bf: b, af: a}))
    C = motor.joint_matrix(default_cfg.muscle)
    rng = np.random.default_rng(21)
    for _ in range(20):
        th, dth = _state(rng)
        on_r, on_l, s_rst, s_lst = rng.uniform(0.0, 1.0, 4)
        c = ContactSignals(on_r, 1.0 - on_r, on_l, 1.0 - on_l, 0.5, 0.5)
        T = np.zeros(motor.N_MUSCLE)
        motor.extension_torques(th, dth, c, s_rst, s_lst, ep, T)
        assert (T >= 0.0).all()                                  # muscles pull
        d, w = joint_angles(th), joint_angles(dth)
        want = np.zeros(B.N_JOINT)
        for side, g_sw, g_st in (("r", 1.0 - on_r, s_rst), ("l", 1.0 - on_l, s_lst)):
            j = J(f"{joint}_{side}")
            want[j] = (g_sw if gate == "swing" else g_st) * sign * (k * (d[j] - a) + b * w[j])
        np.testing.assert_allclose(C @ T, want, rtol=1e-12, atol=1e-12)


def test_the_swing_ankle_term_dorsiflexes_a_dropped_foot(default_cfg):
    """A swinging foot plantarflexed 30 deg below the set angle, at rest, takes a
    dorsiflexor (negative, flexor) ankle torque of k x 30 deg; a foot on the ground none."""
    k, a = 20.0, default_cfg.passive.ankle_neutral + math.radians(5.0)
    ep = pack_group(dataclasses.replace(default_cfg.extensions, k_swing_ankle=k,
                                        b_swing_ankle=1.0, swing_ankle_angle=a))
    th = np.full(8, math.pi / 2)
    th[B.FOOT_R] = th[B.SHANK_R] - (a - math.radians(30.0))       # d = a - 30 deg
    th[B.FOOT_L] = th[B.SHANK_L] - (a - math.radians(30.0))
    c = ContactSignals(0.0, 1.0, 1.0, 0.0, 0.0, 1.0)              # right off, left on
    T = np.zeros(motor.N_MUSCLE)
    motor.extension_torques(th, np.zeros(8), c, 0.0, 1.0, ep, T)
    T_a = motor.joint_matrix(default_cfg.muscle) @ T
    assert T_a[J("ankle_r")] == pytest.approx(-k * math.radians(30.0), rel=1e-12)
    assert T[motor.MUSCLES.index("tibialis_anterior_r")] == pytest.approx(k * math.radians(30.0))
    assert T_a[J("ankle_l")] == 0.0 and np.count_nonzero(T) == 1


def test_the_extensions_are_in_the_controllers_kernel_path(default_cfg):
    """The controller's T_mi (eq. 30) gains exactly extension_torques at the record's own
    contact signals and halves of the cycle, and T_a = C T_m with it."""
    on = apply_overrides(default_cfg, {"extensions.k_swing_ankle": 30.0,
                                       "extensions.b_swing_ankle": 2.0,
                                       "extensions.k_swing_hip": 40.0,
                                       "extensions.b_swing_hip": 3.0,
                                       "extensions.swing_hip_angle": 0.5,
                                       "extensions.k_stance_knee": 200.0,
                                       "extensions.b_stance_knee": 5.0,
                                       "extensions.stance_knee_angle": -0.3})
    eng = make_engine(default_cfg, "reference")
    ctl_off, ctl_on = NeuralController(default_cfg), NeuralController(on)
    st = eng.initial(ctl_off)
    gates_seen = np.zeros(4)
    for _ in range(16):                              # the first 0.8 s of the default's walk
        st = simulate(eng, ctl_off, 0.05, state=st, record_dt=0.05).final
        fr = eng.frame(st.q, st.qd, st.latch)
        a, b = ctl_off.record(0.0, fr, st.c), ctl_on.record(0.0, fr, st.c)
        T = np.zeros(motor.N_MUSCLE)
        motor.extension_torques(fr.q[B.TH], fr.qd[B.TH], ContactSignals(*a.contact),
                                float(a.s_rst), float(a.s_lst), pack_group(on.extensions), T)
        np.testing.assert_allclose(b.T_mi - a.T_mi, T, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(b.T_a, ctl_on.C @ b.T_m, rtol=1e-14, atol=1e-12)
        gates_seen += [a.contact[1] > 0, a.contact[3] > 0, a.s_rst > 0, a.s_lst > 0]
    assert (gates_seen > 0).all(), gates_seen


# -- ext. 4: the heel pad, eq. 11's heel with a soft onset ----------------------------------

def _one_point(cfg, point: str, pen: float, vy: float, depth: float, vx: float = 0.0):
    """F (2,) of one engaged point ``pen`` below flat ground, moving (vx, vy)."""
    k = B.CONTACTS.index(point)
    pos = np.zeros((4, 2)); pos[:, 1] = 1.0
    vel = np.zeros((4, 2))
    pos[k] = (0.002, -pen); vel[k] = (vx, vy)
    engaged = np.zeros(4, bool); engaged[k] = True
    F = np.full((4, 2), np.nan)
    ep = pack_group(dataclasses.replace(cfg.extensions, heel_pad_depth=depth))
    ground_forces(pos, vel, engaged, np.zeros(4), pack_group(cfg.ground), ep, F)
    return F[k]


def test_the_heel_pad_multiplies_the_heels_vertical_eq11_by_its_onset(default_cfg):
    """F_gy = {k_g p + b_g f(-ydot)} h(p) 1(p), h = 1 - exp(-p/d), for the heels: at p =
    d/2 the spring force is (1 - e^-1/2) of eq. 11's, at p = d (1 - 1/e) with the damper
    too; the horizontal force and the toes are eq. 11's, bit for bit."""
    kg, bg = default_cfg.ground.k_g, default_cfg.ground.b_g
    d = 0.004
    for heel in ("heel_r", "heel_l"):
        p = d / 2                                   # inside eq. 11's ramp: 1(p) = 100 p
        F = _one_point(default_cfg, heel, p, 0.0, d)
        assert F[1] == pytest.approx((1 - math.exp(-0.5)) * kg * p * (p / 0.01), rel=1e-12)
        F = _one_point(default_cfg, heel, d, -0.3, d, vx=0.2)
        F11 = _one_point(default_cfg, heel, d, -0.3, 0.0, vx=0.2)
        assert F11[1] == pytest.approx((kg * d + bg * 0.3) * d / 0.01, rel=1e-12)
        assert F[1] == pytest.approx((1 - 1 / math.e) * F11[1], rel=1e-12)
        assert F[0] == F11[0]                                     # horizontal: eq. 11
    for toe in ("toe_r", "toe_l"):
        assert np.array_equal(_one_point(default_cfg, toe, d, -0.3, d, vx=0.2),
                              _one_point(default_cfg, toe, d, -0.3, 0.0, vx=0.2))


def test_the_heel_pad_is_a_soft_continuous_onset(default_cfg):
    """The pad's force starts from 0 at touchdown (as p^3 against eq. 11's p^2), rises
    monotonically, is below eq. 11's everywhere and within 1 % of it beyond 5 depths; its
    depth 0 is eq. 11 exactly and a small depth tends to it."""
    d = 0.003
    p = np.linspace(1e-6, 0.03, 400)
    pad = np.array([_one_point(default_cfg, "heel_r", x, -0.2, d)[1] for x in p])
    eq11 = np.array([_one_point(default_cfg, "heel_r", x, -0.2, 0.0)[1] for x in p])
    assert (np.diff(pad) > 0).all() and (pad < eq11).all()
    assert (pad[p > 5 * d] / eq11[p > 5 * d] > 0.99).all()
    small = _one_point(default_cfg, "heel_r", 1e-6, 0.0, d)[1]
    assert small == pytest.approx(default_cfg.ground.k_g * 1e-6 * 1e-4 * (1e-6 / d), rel=1e-3)
    assert _one_point(default_cfg, "heel_r", 0.005, -0.2, 1e-9)[1] == pytest.approx(
        _one_point(default_cfg, "heel_r", 0.005, -0.2, 0.0)[1], rel=1e-12)
    assert heel_pad(0.0, d)[0] == 0.0 and heel_pad(-0.01, d)[0] == 0.0
    for x in (1e-4, d, 0.01):                                     # h' by central differences
        hh = 1e-8
        fd = (heel_pad(x + hh, d)[0] - heel_pad(x - hh, d)[0]) / (2 * hh)
        assert heel_pad(x, d)[1] == pytest.approx(fd, rel=1e-6)
    assert heel_pad(d, d)[0] == pytest.approx(1 - 1 / math.e, rel=1e-15)


def test_the_moving_cop_sees_the_heel_pad(default_cfg):
    """sensory.phidot = cop_moving: the COP's rate (cop_velocity) with the heel pad is the
    derivative of eq. 22's COP of the padded forces, for a body translating without
    rotation (the damper's own rate is then 0), both feet flat 5 mm in."""
    geom = B.Geometry.from_params(default_cfg.body)
    theta = np.full(8, math.pi / 2)
    theta[B.FOOT_R] = theta[B.FOOT_L] = 0.9849
    q, _ = B.assemble(0.0, 1.0, theta, geom=geom)
    pos, _, _ = B.contact_kinematics(q, np.zeros(24), default_cfg.body)
    q, _ = B.assemble(0.0, 1.0 - pos[:, 1].min() - 0.005, theta, geom=geom)
    qd = np.zeros(24)
    qd[B.X], qd[B.Y] = 0.3, -0.2                     # every segment translates alike
    pos, vel, _ = B.contact_kinematics(q, qd, default_cfg.body)
    g = pack_group(default_cfg.ground)
    engaged, x_rest = np.ones(4, bool), pos[:, 0] - 0.001
    depth = 0.004
    ep = pack_group(dataclasses.replace(default_cfg.extensions, heel_pad_depth=depth))

    def cop(h):
        F = np.empty((4, 2))
        p = pos + h * vel
        ground_forces(p, vel, engaged, x_rest, g, ep, F)
        return center_of_pressure(F, p[:, 0].copy(), g)[0], F

    x_cp, F = cop(0.0)
    assert F[HEEL_R, 1] < F[B.CONTACTS.index("toe_r"), 1] and F[HEEL_L, 1] > 0
    h = 1e-6
    fd = (cop(h)[0] - cop(-h)[0]) / (2 * h)
    xd, yd = cop_velocity(q, qd, pos, F, x_rest, pos[:, 0].copy(), x_cp, 0.0, g, depth)
    assert xd == pytest.approx(fd, rel=1e-6) and yd == 0.0
    xd0, _ = cop_velocity(q, qd, pos, F, x_rest, pos[:, 0].copy(), x_cp, 0.0, g, 0.0)
    assert abs(xd0 - fd) > 1e-3 * abs(fd)                # without the pad's term it is off


# -- the group: validation, packing, the command line, the engines -----------------------

@pytest.mark.parametrize("key, value, message", [
    ("extensions.k_swing_ankle", -1.0, "must be >= 0"),
    ("extensions.b_stance_knee", -0.5, "must be >= 0"),
    ("extensions.heel_pad_depth", 0.1, "between 0 and 0.05"),
    ("extensions.heel_pad_depth", -0.001, ">= 0 and <= 0.05"),
    ("extensions.stance_knee_angle", 0.2, "between -3.14159 and 0"),
    ("extensions.swing_hip_angle", 2.0, "between -1.5708 and 1.5708"),
    ("extensions.k_swing_hip", "stiff", "expected a number"),
])
def test_a_bad_extension_value_is_refused_with_its_key_and_range(default_cfg, key, value,
                                                                 message):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as e:
        apply_overrides(default_cfg, {key: value})
    assert message in str(e.value)
    if not isinstance(value, str):
        with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
            packed_value(key, value)                  # an experiment's [[change]] row alike


def test_the_extensions_are_packed_for_a_change_during_a_run(default_cfg):
    from taga_mj.config.packing import pack
    on = apply_overrides(default_cfg, {"extensions.heel_pad_depth": 0.004,
                                       "extensions.k_swing_hip": 12.0})
    P = pack(on)
    assert packed_index("extensions.heel_pad_depth") == EXT0 + EXT_AT.heel_pad_depth
    assert P[packed_index("extensions.heel_pad_depth")] == 0.004
    assert P[EXT0 + EXT_AT.k_swing_hip] == 12.0


def test_a_change_row_switches_an_extension_on_during_a_run(default_cfg):
    """[[change]] extensions.heel_pad_depth from t = 0 is the configuration's value, bit
    for bit (the compiled loop reads the group from P)."""
    from taga_mj.sim.schedule import ParameterChange, Schedule
    on = apply_overrides(default_cfg, {"extensions.heel_pad_depth": 0.004,
                                       "extensions.k_swing_ankle": 20.0})
    a = simulate(make_engine(on), NeuralController(on), 0.6)
    b = simulate(make_engine(default_cfg), NeuralController(default_cfg), 0.6,
                 schedule=Schedule(changes=(
                     ParameterChange(0.0, "extensions.heel_pad_depth", 0.004),
                     ParameterChange(0.0, "extensions.k_swing_ankle", 20.0))))
    assert np.array_equal(a.q, b.q) and np.array_equal(a.c, b.c)
    base = _run(default_cfg, "mujoco", 2.0)
    assert not np.array_equal(a.q, base.q[:a.q.shape[0]])


def test_taga_mj_config_prints_the_group(capsys):
    from taga_mj.cli import main
    assert main(["config", "--config", "default"]) == 0
    out = capsys.readouterr().out
    assert "[extensions]" in out and "heel_pad_depth = 0.0" in out
    assert main(["config", "--set", "extensions.k_swing_ankle=20", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["extensions"]["k_swing_ankle"] == 20.0


def test_mujocos_own_contact_refuses_the_heel_pad(default_cfg):
    on = apply_overrides(default_cfg, {"extensions.heel_pad_depth": 0.004})
    with pytest.raises(ValueError, match="heel_pad_depth"):
        make_engine(on, mode="native", contact="mujoco")


# -- compiled and uncompiled: the same source ---------------------------------------------

def _probe(seed: int = 5, n: int = 40) -> dict[str, np.ndarray]:
    """Ext. 1-4 over seeded random states, every term on: the muscle torques of
    extension_torques, the padded ground forces and the COP rate (cop_velocity)."""
    cfg = load_config("default")
    ep = pack_group(dataclasses.replace(
        cfg.extensions, k_swing_ankle=30.0, b_swing_ankle=2.0, swing_ankle_angle=0.7,
        k_swing_hip=40.0, b_swing_hip=3.0, swing_hip_angle=0.5, k_stance_knee=200.0,
        b_stance_knee=5.0, stance_knee_angle=-0.3, heel_pad_depth=0.004))
    g = pack_group(cfg.ground)
    rng = np.random.default_rng(seed)
    T = np.zeros((n, motor.N_MUSCLE))
    F = np.zeros((n, 4, 2))
    xd = np.zeros(n)
    for i in range(n):
        th, dth = _state(rng)
        on_r, on_l, s_rst, s_lst = rng.uniform(0.0, 1.0, 4)
        c = ContactSignals(on_r, 1.0 - on_r, on_l, 1.0 - on_l, 0.5, 0.5)
        motor.extension_torques(th, dth, c, s_rst, s_lst, ep, T[i])
        pos = np.column_stack([rng.uniform(-0.1, 0.1, 4), rng.uniform(-0.015, 0.002, 4)])
        vel = rng.normal(0.0, 0.5, (4, 2))
        ground_forces(pos, vel, np.ones(4, bool), pos[:, 0] + 0.001, g, ep, F[i])
        q = np.concatenate([np.zeros(8), np.full(8, 0.5), th])
        qd = rng.normal(0.0, 1.0, 24)
        xd[i] = cop_velocity(q, qd, pos, F[i], pos[:, 0] + 0.001, pos[:, 0].copy(),
                             0.0, 0.0, g, ep[EXT_AT.heel_pad_depth])[0]
    return {"T": T, "F": F, "xd": xd}


def test_the_extensions_compiled_and_uncompiled_agree(tmp_path):
    import os
    import subprocess
    import sys

    from taga_mj.jit import COMPILED
    if not COMPILED:
        pytest.skip("this process runs uncompiled already")
    path = tmp_path / "slow.npz"
    code = ("import sys, numpy as np; sys.path.insert(0, sys.argv[1]); "
            "import test_extensions as t; np.savez(sys.argv[2], **t._probe())")
    subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent), str(path)],
                   check=True, env=dict(os.environ, NUMBA_DISABLE_JIT="1"), timeout=600)
    fast = _probe()
    with np.load(path) as slow:
        for k, a in fast.items():
            assert np.count_nonzero(a) > a.size // 4, k
            np.testing.assert_allclose(a, slow[k], rtol=1e-12, atol=1e-12 * np.abs(a).max(),
                                       err_msg=k)
