"""Gait-cycle analysis (taga_mj.analysis: clinical, cycles, gait_analysis, comparison, human)
on signals with known answers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import taga_mj
from taga_mj.analysis.clinical import (clinical_joint_angles, clinical_moments, foot_grf,
                                       joint_powers, leg_length, neutral_foot_angle, segment_angles)
from taga_mj.analysis.comparison import HUMAN_CURVES, SCALAR_LABELS, compare_curve, human_comparison
from taga_mj.analysis.cycles import (COLLISION_WINDOW_PCT, N_PCT, Profile, convergence_time,
                                     count_peaks, cycle_phases, events_from_loaded, grf_peaks,
                                     peaks_per_cycle, phase_lag, profile)
from taga_mj.analysis.gait_analysis import GaitAnalysis, analyse
from taga_mj.analysis.resim import FINE_FILE, fine_cycles
from taga_mj.analysis.run import Run, load_run
from taga_mj.analysis.gait import TRANSIENT_S
from taga_mj.model.body import segments as B
from taga_mj.analysis import human
from taga_mj.model.body.passive import joint_angles
from taga_mj.config.params import paper_config

PERIOD = 1.1
STANCE = 0.6
DT = 0.001


# -- a synthetic gait -----------------------------------------------------------------

def synthetic_loaded(t: np.ndarray) -> np.ndarray:
    """(n, 4) heel/toe loads: each foot on the ground for STANCE of the PERIOD, heel
    0-30 %, toe 10-60 % of its stance; the left foot half a period later."""
    out = np.zeros((len(t), 4), dtype=bool)
    for side, shift in (("r", 0.0), ("l", 0.5)):
        p = ((t / PERIOD) - shift) % 1.0
        out[:, B.CONTACTS.index(f"heel_{side}")] = p < 0.30
        out[:, B.CONTACTS.index(f"toe_{side}")] = (p >= 0.10) & (p < STANCE)
    return out


def synthetic_fy(pct: np.ndarray) -> np.ndarray:
    """A vertical GRF [BW] with a 1.5 BW spike at 2.5 % (0.4 % wide), peaks of 1.10 at
    15 % and 1.05 at 45 %, a trough between, zero after 60 %."""
    y = (1.5 * np.exp(-0.5 * ((pct - 2.5) / 0.2) ** 2)
         + 1.10 * np.exp(-0.5 * ((pct - 15.0) / 4.0) ** 2)
         + 1.05 * np.exp(-0.5 * ((pct - 45.0) / 4.0) ** 2))
    return np.where(pct < STANCE * 100, y, 0.0)


def synthetic_fx(pct: np.ndarray) -> np.ndarray:
    y = (-0.15 * np.exp(-0.5 * ((pct - 18.0) / 5.0) ** 2)
         + 0.20 * np.exp(-0.5 * ((pct - 52.0) / 4.0) ** 2))
    return np.where(pct < STANCE * 100, y, 0.0)


@pytest.fixture(scope="module")
def sine_gait():
    t = np.arange(0.0, 6 * PERIOD + 0.05, DT)
    return t, events_from_loaded(t, synthetic_loaded(t), transient=0.0)


def test_events_give_the_known_period_stance_and_phases(sine_gait):
    t, ev = sine_gait
    assert len(ev.cycles) == 5                       # strikes at 1, 2, ..., 6 periods
    np.testing.assert_allclose(np.diff(ev.cycles, axis=1), PERIOD, atol=1.5 * DT)
    ph = cycle_phases(ev)
    assert ph["toe_off_r"] == pytest.approx(100 * STANCE, abs=0.2)
    assert ph["strike_l"] == pytest.approx(50.0, abs=0.2)
    assert ph["toe_off_l"] == pytest.approx(100 * (STANCE - 0.5), abs=0.2)
    assert ph["double_support"] == pytest.approx(100 * 2 * (STANCE - 0.5), abs=0.4)
    assert ph["period_s"] == pytest.approx(PERIOD, abs=DT)


def test_steady_cycles_start_after_the_transient():
    t = np.arange(0.0, 14.0, DT)
    ev = events_from_loaded(t, synthetic_loaded(t))
    assert ev.steady.any() and not ev.steady.all()
    assert np.all(ev.steady_cycles[:, 0] >= TRANSIENT_S)


def test_normalised_cycles_of_a_sine(sine_gait):
    t, ev = sine_gait
    x = np.sin(2 * np.pi * t / PERIOD) + 3.0
    p = profile(t, x, ev.cycles, "1")
    assert p.cycles.shape == (5, N_PCT)
    expect = np.sin(2 * np.pi * p.pct / 100.0) + 3.0
    np.testing.assert_allclose(p.mean, expect, atol=0.01)
    assert p.sd.max() < 0.01


def test_grf_peaks_of_a_known_curve():
    pct = np.linspace(0, 100, 1001)
    pk = grf_peaks(pct, synthetic_fy(pct), synthetic_fx(pct), 100 * STANCE)
    assert pk["collision_vertical"] == pytest.approx(1.5, abs=0.01)
    assert pk["collision_vertical_pct"] == pytest.approx(2.5, abs=0.1)
    assert pk["first_peak_pct"] == pytest.approx(15.0, abs=0.3)
    assert pk["first_peak"] == pytest.approx(1.10, abs=0.01)
    assert pk["second_peak_pct"] == pytest.approx(45.0, abs=0.3)
    assert pk["second_peak"] == pytest.approx(1.05, abs=0.01)
    assert 15.0 < pk["trough_pct"] < 45.0
    assert pk["trough"] < 1.0
    assert pk["braking_peak"] == pytest.approx(-0.15, abs=0.005)
    assert pk["braking_peak_pct"] == pytest.approx(18.0, abs=0.3)
    assert pk["propulsive_peak"] == pytest.approx(0.20, abs=0.005)
    assert pk["propulsive_peak_pct"] == pytest.approx(52.0, abs=0.3)
    # without a collision window the spike would be the "first peak"
    raw = grf_peaks(pct, synthetic_fy(pct), synthetic_fx(pct), 100 * STANCE, collision_pct=0.0)
    assert raw["first_peak"] == pytest.approx(1.5, abs=0.01)
    idx = count_peaks(synthetic_fy(pct)[pct <= 60])
    assert len(idx) == 3


def test_peaks_per_cycle_keep_a_short_spike_that_the_cycle_grid_blunts(sine_gait):
    """The 0.4 %-wide spike (4 ms) at 1 ms samples keeps its height on the run's own
    samples; resampled to the 101-point cycle it loses most of it."""
    t, ev = sine_gait
    cfg = paper_config()
    weight = B.Geometry.from_params(cfg.body).total_mass * cfg.body.g
    F = np.zeros((len(t), 4, 2))
    for side, shift in (("r", 0.0), ("l", 0.5)):
        pct = 100 * (((t / PERIOD) - shift) % 1.0)
        F[:, B.CONTACTS.index(f"heel_{side}"), 1] = synthetic_fy(pct) * weight
        F[:, B.CONTACTS.index(f"heel_{side}"), 0] = synthetic_fx(pct) * weight
    run = Run({"t": t, "F_g": F}, {}, cfg)
    pk = peaks_per_cycle(run, ev)
    assert pk["collision_vertical"] == pytest.approx(1.5, abs=0.05)   # 1 ms samples of a 2 ms sigma
    assert pk["first_peak"] == pytest.approx(1.10, abs=0.01)
    assert pk["second_peak"] == pytest.approx(1.05, abs=0.01)
    grid = profile(t, foot_grf(F, weight)["r"][:, 1], ev.cycles, "BW")
    assert grid.mean[grid.pct <= 10].max() < 1.3


@pytest.mark.parametrize("lag", [1 / 6, -1 / 6, 0.1234, 0.45])
def test_phase_lag_of_a_shifted_periodic_signal(lag):
    p = np.arange(100) / 100.0
    x = np.sin(2 * np.pi * p) + 0.4 * np.sin(4 * np.pi * p + 0.3)
    y = np.sin(2 * np.pi * (p - lag)) + 0.4 * np.sin(4 * np.pi * (p - lag) + 0.3)
    assert phase_lag(x, y) == pytest.approx(lag, abs=0.004)
    assert phase_lag(y, x) == pytest.approx(-lag, abs=0.004)


def test_antiphase_is_half_a_period():
    p = np.arange(200) / 200.0
    x = np.maximum(np.sin(2 * np.pi * p), 0.0)
    assert abs(phase_lag(x, np.roll(x, 100))) == pytest.approx(0.5, abs=1e-9)


# -- comparison with a human curve -------------------------------------------------------

def test_shifted_and_scaled_curve_against_the_human_mean():
    h = human.curves()["knee"].mean
    rms, r = compare_curve(h + 5.0, h)
    assert rms == pytest.approx(5.0, abs=1e-12)
    assert r == pytest.approx(1.0, abs=1e-12)
    rms, r = compare_curve(2.0 * h - 3.0, h)
    assert r == pytest.approx(1.0, abs=1e-12)
    assert rms == pytest.approx(math.sqrt(np.mean((h - 3.0) ** 2)), rel=1e-12)
    rms, r = compare_curve(-h, h)
    assert r == pytest.approx(-1.0, abs=1e-12)


def test_curve_with_known_rms_and_correlation():
    """model = human + e with e orthogonal to 1 and to the human curve: RMS = |e|/sqrt(n)
    and r = sd_h / sqrt(sd_h^2 + sd_e^2)."""
    rng = np.random.default_rng(5)
    h = human.curves()["hip"].mean
    n = len(h)
    basis = np.stack([np.ones(n), h - h.mean()], axis=1)
    e = rng.normal(size=n)
    e -= basis @ np.linalg.lstsq(basis, e, rcond=None)[0]
    e *= 8.0 / math.sqrt(np.mean(e * e))               # RMS of e = 8 deg
    rms, r = compare_curve(h + e, h)
    assert rms == pytest.approx(8.0, rel=1e-10)
    sd_h = h.std()
    assert r == pytest.approx(sd_h / math.sqrt(sd_h ** 2 + 64.0), rel=1e-10)
    # the same over the part after a window: only those points count
    pct = np.linspace(0, 100, n)
    rms_w, _ = compare_curve(h + np.where(pct <= 10, 100.0, 1.0), h, pct, exclude_below_pct=10)
    assert rms_w == pytest.approx(1.0)


# -- clinical conventions on hand-made postures ------------------------------------------

def posture(cfg, **deg):
    """Inertial angles of a standing posture (segments vertical, feet at the neutral
    angle) changed by the given clinical rotations [deg]."""
    th = np.full(8, np.pi / 2)
    th[[B.FOOT_R, B.FOOT_L]] = neutral_foot_angle(cfg)
    for name, d in deg.items():
        th[B.SEGMENTS.index(name)] += np.radians(d)
    return th


def test_standing_is_zero_everywhere(cfg):
    th = posture(cfg)
    for v in clinical_joint_angles(th, cfg).values():
        assert v == pytest.approx(0.0, abs=1e-12)
    for v in segment_angles(th, cfg).values():
        assert v == pytest.approx(0.0, abs=1e-12)


def test_thigh_forward_is_hip_and_knee_flexion(cfg, geom):
    th = posture(cfg, thigh_r=-30.0)                    # smaller theta: the knee swings forward
    ang = clinical_joint_angles(th, cfg)
    assert ang["hip_r"] == pytest.approx(30.0)
    assert ang["knee_r"] == pytest.approx(30.0)          # shank still vertical: knee bent
    assert ang["hip_l"] == pytest.approx(0.0, abs=1e-12)
    assert segment_angles(th, cfg)["thigh_r"] == pytest.approx(30.0)
    q, _ = B.assemble(0.0, 1.0, th, geom=geom)
    pa, _ = B.joint_points(q, geom)
    hip, knee = pa[B.JOINTS.index("hip_r")], pa[B.JOINTS.index("knee_r")]
    assert knee[0] > hip[0]                              # the knee is in front of the hip


def test_shank_and_foot_rotations(cfg):
    # shank and thigh forward together: straight knee, the foot keeps its angle -> plantarflexion
    th = posture(cfg, thigh_r=-20.0, shank_r=-20.0)
    ang = clinical_joint_angles(th, cfg)
    assert ang["knee_r"] == pytest.approx(0.0, abs=1e-12)
    assert ang["ankle_r"] == pytest.approx(-20.0)
    # toe up by 10 deg with a vertical shank: dorsiflexion
    th = posture(cfg, foot_r=-10.0)
    assert clinical_joint_angles(th, cfg)["ankle_r"] == pytest.approx(10.0)
    assert segment_angles(th, cfg)["foot_r"] == pytest.approx(10.0)
    off0 = B.foot_offsets(neutral_foot_angle(cfg), cfg.body)
    off = B.foot_offsets(th[B.FOOT_R], cfg.body)
    assert (off["toe"][1] - off["heel"][1]) > (off0["toe"][1] - off0["heel"][1])


def test_pelvis_and_trunk(cfg):
    th = posture(cfg, pelvis=10.0)                       # anterior tilt, thighs vertical
    ang = clinical_joint_angles(th, cfg)
    assert ang["hip_r"] == pytest.approx(10.0) and ang["hip_l"] == pytest.approx(10.0)
    assert ang["trunk"] == pytest.approx(-10.0)          # HAT upright over a tilted pelvis
    assert segment_angles(th, cfg)["pelvis"] == pytest.approx(10.0)
    th = posture(cfg, hat=20.0)
    assert clinical_joint_angles(th, cfg)["trunk"] == pytest.approx(20.0)
    assert segment_angles(th, cfg)["hat"] == pytest.approx(20.0)


def test_clinical_angles_are_the_passive_d_j_with_clinical_signs(cfg):
    rng = np.random.default_rng(1)
    th = np.pi / 2 + rng.uniform(-0.8, 0.8, size=(200, 8))
    ang = clinical_joint_angles(th, cfg)
    seg = segment_angles(th, cfg)
    d = np.degrees(np.array([joint_angles(x) for x in th]))
    a0 = np.degrees(cfg.passive.ankle_neutral)
    for s in ("r", "l"):
        k = "r" if s == "r" else "l"
        np.testing.assert_allclose(ang[f"hip_{s}"], d[:, B.JOINTS.index(f"hip_{k}")])
        np.testing.assert_allclose(ang[f"knee_{s}"], -d[:, B.JOINTS.index(f"knee_{k}")])
        np.testing.assert_allclose(ang[f"ankle_{s}"], d[:, B.JOINTS.index(f"ankle_{k}")] - a0)
        np.testing.assert_allclose(ang[f"hip_{s}"], seg[f"thigh_{s}"] + seg["pelvis"])
        np.testing.assert_allclose(ang[f"knee_{s}"], seg[f"thigh_{s}"] - seg[f"shank_{s}"])
        np.testing.assert_allclose(ang[f"ankle_{s}"], seg[f"foot_{s}"] - seg[f"shank_{s}"],
                                   atol=1e-9)
    np.testing.assert_allclose(ang["trunk"], d[:, 0])


def test_moment_signs_and_powers():
    mass = 70.0
    T = np.zeros(7)
    T[B.JOINTS.index("hip_r")] = 10.0                   # extensor torques
    T[B.JOINTS.index("knee_r")] = 10.0
    T[B.JOINTS.index("ankle_r")] = 10.0
    M = clinical_moments(T, mass)
    assert M["hip_r"] == pytest.approx(-10.0 / mass)      # hip: flexor positive
    assert M["knee_r"] == pytest.approx(10.0 / mass)      # knee: extensor positive
    assert M["ankle_r"] == pytest.approx(10.0 / mass)     # ankle: plantarflexor positive
    # an extensor torque while the hip extends (thigh rotating back: theta_thigh grows)
    dth = np.zeros(8)
    dth[B.THIGH_R] = 2.0
    assert joint_powers(T, dth, mass)["hip_r"] == pytest.approx(20.0 / mass)
    # in general: P = M_clinical x (clinical rate) with the sign of each joint's convention
    rng = np.random.default_rng(2)
    cfg = paper_config()
    T = rng.normal(size=(50, 7)) * 30
    th = np.pi / 2 + rng.uniform(-0.5, 0.5, (50, 8))
    dth = rng.normal(size=(50, 8))
    h = 1e-6
    rate = {k: np.radians(clinical_joint_angles(th + h * dth, cfg)[k]
                          - clinical_joint_angles(th, cfg)[k]) / h
            for k in ("hip_r", "knee_r", "ankle_r", "trunk")}
    M = clinical_moments(T, mass)
    P = joint_powers(T, dth, mass)
    np.testing.assert_allclose(P["hip_r"], M["hip_r"] * rate["hip_r"], rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(P["knee_r"], -M["knee_r"] * rate["knee_r"], rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(P["ankle_r"], -M["ankle_r"] * rate["ankle_r"], rtol=1e-5,
                               atol=1e-8)
    np.testing.assert_allclose(P["trunk"], -M["trunk"] * rate["trunk"], rtol=1e-5, atol=1e-8)


def test_grf_per_foot_in_body_weights():
    F = np.zeros((3, 4, 2))
    F[:, B.CONTACTS.index("heel_r"), 1] = 300.0
    F[:, B.CONTACTS.index("toe_r"), 1] = 386.0
    F[:, B.CONTACTS.index("toe_r"), 0] = 68.6
    g = foot_grf(F, 686.0)
    np.testing.assert_allclose(g["r"], [[0.1, 1.0]] * 3)
    np.testing.assert_allclose(g["l"], 0.0)


def test_leg_length_of_the_model(cfg):
    L = leg_length(cfg)
    assert 0.8 + 0.08 < L < 0.8 + 0.11                  # thigh + shank + ankle height (~9.5 cm)


def test_convergence_time_orders_fast_and_slow_decay():
    t = np.arange(0.0, 40.0, 0.005)
    cycles = np.stack([np.arange(0, 39), np.arange(1, 40)], axis=1).astype(float)
    times = []
    for tau in (1.0, 4.0):
        x = (1 + 2 * np.exp(-t / tau)) * np.sin(2 * np.pi * t)
        xd = np.gradient(x, t)
        tc, d = convergence_time(t, x, xd, cycles)
        assert np.all(np.diff(d[:10]) < 0)
        times.append(tc)
    assert times[0] < times[1]
    # exp(-t/tau) * 2 / (range 2) ~ 0.05 -> t ~ tau ln 20 (within a cycle or two)
    assert times[0] == pytest.approx(math.log(20), abs=2.0)


# -- the shipped human data ----------------------------------------------------------------

def test_human_data_is_shipped_with_attribution():
    text = (Path(taga_mj.__file__).parent / "data" / "ATTRIBUTION.md").read_text()
    assert "CC BY 4.0" in text and "Fukuchi" in text and "10.6084/m9.figshare.5722711" in text
    assert "CC BY 4.0" in human.ATTRIBUTION
    H = human.curves()
    for k in ("hip", "knee", "ankle", "moment_hip", "moment_knee", "moment_ankle",
              "grf_vertical", "grf_fore_aft"):
        assert H[k].mean.shape == (N_PCT,)
        assert np.all(H[k].lo <= H[k].mean + 1e-12) and np.all(H[k].mean <= H[k].hi + 1e-12)


def test_human_grf_landmarks_match_the_reference_table():
    """The README's WBDS01 values: first peak 1.02/1.10, trough 0.79, second 1.06/1.04,
    braking -0.16/-0.15, propulsive 0.19/0.20 BW (right/left)."""
    L = human.grf_landmarks()
    assert L["R"]["first_peak"] == pytest.approx(1.02, abs=0.01)
    assert L["L"]["first_peak"] == pytest.approx(1.10, abs=0.01)
    assert L["R"]["trough"] == pytest.approx(0.79, abs=0.01)
    assert L["R"]["second_peak"] == pytest.approx(1.06, abs=0.01)
    assert L["L"]["second_peak"] == pytest.approx(1.04, abs=0.01)
    assert L["R"]["braking_peak"] == pytest.approx(-0.16, abs=0.01)
    assert L["L"]["propulsive_peak"] == pytest.approx(0.20, abs=0.01)
    # the human curve has no collision spike: its early maximum is below the loading peak
    w = human.wbds01()
    early = w["grf_vert_R_BW"][w["pct"] <= COLLISION_WINDOW_PCT].max()
    assert early < L["R"]["first_peak"]


def test_normative_table():
    N = human.normative()
    assert N["knee_peak_swing_flexion_deg"].value == pytest.approx(62.4)
    assert N["speed_mps"].contains(1.23) and not N["speed_mps"].contains(1.5)
    assert N["double_support_fraction"].value == pytest.approx(2 * N["stance_fraction"].value - 1)
    assert N["froude_speed"].value == pytest.approx(
        1.23 / math.sqrt(human.G_HUMAN * human.HUMAN_LEG_LENGTH_M))
    for k, _ in SCALAR_LABELS:
        assert N[k].low <= N[k].value <= N[k].high, k


# -- a stored run ------------------------------------------------------------------------------

def test_analysis_of_the_stored_short_walk(short_run_dir):
    ga = analyse(load_run(short_run_dir), fine=False)
    assert ga.grf_source == "record" and ga.fine is None
    assert len(ga.cycles) >= 2
    for p in ga.profiles.values():
        assert p.mean.shape == (N_PCT,) and np.isfinite(p.mean).all()
    # the right foot is airborne in its swing, loaded again at the next strike (100 %)
    p = ga.profiles["grf_vertical"]
    swing = (p.pct > ga.phases["toe_off_r"] + 5) & (p.pct < 90)
    assert swing.any() and p.mean[swing].max() < 0.05
    rows = human_comparison(ga)
    assert [r.model for r in rows] == [m for m, _, _ in HUMAN_CURVES]
    assert all(-1 <= r.r <= 1 and r.rms >= 0 for r in rows)


def test_fine_cycles_continue_from_the_end_state(short_run_dir_with_state):
    short_run_dir = short_run_dir_with_state
    run = load_run(short_run_dir)
    fr = fine_cycles(run, n_cycles=0)
    assert fr is not None
    dt = run.cfg.sim.dt
    assert np.allclose(np.diff(fr.t), dt)
    assert fr.t[0] == pytest.approx(float(run["final_t"]))
    assert (short_run_dir / FINE_FILE).exists()
    with np.load(short_run_dir / FINE_FILE) as z:      # the cache: what the cycles need
        assert sorted(z.files) == ["F_g", "contact_events", "contact_initial", "t"]
        np.testing.assert_array_equal(z["t"], fr.t)
        np.testing.assert_array_equal(z["F_g"], fr["F_g"])
    again = fine_cycles(run, n_cycles=0)               # from the cache
    np.testing.assert_array_equal(again["F_g"], fr["F_g"])


def test_offset_and_centred_rms_of_a_shifted_curve():
    cfg = paper_config()
    t = np.arange(0.0, 4 * PERIOD + 0.05, DT)
    ev = events_from_loaded(t, synthetic_loaded(t), transient=0.0)
    h = human.curves()["knee"]
    profiles = {}
    for mk, hk, _ in HUMAN_CURVES:
        hc = human.curves()[hk]
        shift = 4.0 if mk == "knee_r" else 0.0
        cyc = np.tile(hc.mean + shift, (len(ev.cycles), 1))
        profiles[mk] = Profile(hc.pct, cyc, hc.unit)
    ga = GaitAnalysis(Run({"t": t}, {}, cfg), ev, ev.cycles, cycle_phases(ev), profiles,
                      None, None, "record", {}, {})
    rows = {r.model: r for r in human_comparison(ga)}
    assert rows["knee_r"].offset == pytest.approx(4.0)
    assert rows["knee_r"].rms == pytest.approx(4.0)
    assert rows["knee_r"].rms_centred == pytest.approx(0.0, abs=1e-12)
    assert rows["hip_r"].rms == pytest.approx(0.0, abs=1e-12)
    assert rows["knee_r"].human_range == pytest.approx(np.ptp(h.mean))
