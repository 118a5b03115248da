"""Quiet standing (taga_mj.studies.standing): the standing start is at
rest, the paper's equations fall from it, the posture term (config group 'posture', not
in Taga 1995) holds it.

Golden values from `taga-mj experiment standing --out DIR` (DIR/standing.json):
the paper falls at t = 1.21175 s on both engines, at 0.25, 0.125 and
0.0625 ms alike. The ankles' term stands 15 s; its sway is measured at dt 0.125 ms,
where it has converged: COG SD 7.5858 mm, COP range 58.308 mm over 5-15 s on the
reference engine, held and located switching alike to 1e-8 mm, and the same at
0.0625 ms. At the default 0.25 ms the stiff mode of a flat foot on eq. 11's damper is
integrated far from converged: held 7.011 mm on both engines, located 7.39-7.48 mm,
moving with the crossing search (its damping kink crosses 20000-60000 times in 15 s)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from taga_mj.config.load import load_config
from taga_mj.model.body import segments as B
from taga_mj.model.neural.controller import NeuralController
from taga_mj.model.neural.motor import PELVIS_REFERENCE
from taga_mj.sim.engines.factory import Scheme
from taga_mj.studies import standing as S


@pytest.fixture(scope="module")
def cfg():
    base = load_config("default")
    return dataclasses.replace(base, oscillator=dataclasses.replace(base.oscillator,
                                                                    u0=S.STAND_U0))


def test_the_standing_start_is_at_rest(cfg):
    q, qd = S.standing_posture(cfg)
    geom = B.Geometry.from_params(cfg.body)
    pos, _, _ = B.contact_kinematics(q, qd, cfg.body)
    th = q[B.TH]
    assert th[B.HAT] == th[B.PELVIS] == PELVIS_REFERENCE        # eq. 30's set points
    assert th[B.THIGH_R] == th[B.SHANK_R] == th[B.THIGH_L] == th[B.SHANK_L]  # straight legs
    assert np.ptp(pos[:, 1]) < 1e-6       # feet flat (0.9849 is the flat angle to 4 digits)
    assert B.cog(q, geom.mass)[0] == pytest.approx(0.5 * (pos[0, 0] + pos[2, 0]), abs=1e-9)
    weight = geom.mass.sum() * cfg.body.g
    assert -pos[:, 1].min() == pytest.approx(weight / (4 * cfg.ground.k_g), rel=1e-9)
    assert not np.any(qd)
    scfg = S.standing_config(cfg, q, S.STAND_U0, S.POSTURE)
    assert scfg.posture.ankle_angle == pytest.approx(th[B.SHANK_R] - th[B.FOOT_R])
    ctl = NeuralController(scfg)
    eng = Scheme(engine="reference").make_engine(scfg)
    st, resid = S.quiet_standing_state(scfg, eng, ctl, q, qd)
    assert st.latch.engaged.all() and resid < 1e-12
    # the fixed point of eq. 8: v_i = y_i = max(0, u_i) at rest
    n = 14
    assert np.allclose(st.c[n:], np.maximum(st.c[:n], 0.0), atol=1e-12)


def test_the_paper_falls_and_the_ankles_term_stands(cfg):
    paper = S.stand(cfg, Scheme(engine="reference"))
    assert not paper["stands"] and paper["t_end"] == pytest.approx(1.21175, abs=1e-5)
    post = dataclasses.replace(cfg, posture=dataclasses.replace(cfg.posture, **S.POSTURE),
                               sim=dataclasses.replace(cfg.sim, dt=0.000125))
    r = S.stand(post, Scheme(engine="reference"))
    assert r["stands"] and r["t_end"] == 15.0
    assert r["cog_x_sd_mm"] == pytest.approx(7.5858, abs=0.0005)
    assert r["cop_x_range_mm"] == pytest.approx(58.308, abs=0.005)
    assert r["neuron_u_range"] < 0.2 and max(r["joint_range_deg"].values()) < 3.0


def test_the_posture_term_is_off_in_every_shipped_configuration():
    from taga_mj.config.load import named_configs
    names = named_configs()
    assert "default" in names and "paper" in names
    for name in names:
        p = load_config(name).posture
        assert p.k_knee == p.b_knee == p.k_ankle == p.b_ankle == 0.0, name


@pytest.mark.slow
def test_the_shipped_initiation_reaches_the_default_cycle_from_rest():
    """`taga-mj experiment initiation` (taga_mj/config/experiments/initiation.toml, the
    protocol of docs/data/initiation/rest/protocol.json, found by `taga-mj tune initiation ...
    --rest`, its header; from the rest over the feet, standing.rest_offset): from quiet
    standing to the default's cycle 4 strides after the first toe-off on MuJoCo coupled.
    Golden values of `taga-mj experiment initiation --out renders/experiments/initiation`:
    first toe-off 1.0455 s, the cycle 4.787 s after it, step speeds 0.281,
    0.694, 0.718, 0.768, 0.724 m/s, the COP 93.8 mm back before the toe-off. 19 of 20
    spread starts reach the cycle (17 of 20 with the absolute timing spread), so a change
    of the loop's bits may move this run: then rerun the check."""
    from taga_mj.studies import experiment as E

    s = E.run(E.load("initiation")).summary
    m = s["initiation"]
    assert s["perturbed"]["status"] == "walking" and m["reached_cycle"]
    assert m["strides_to_cycle"] == 4
    assert m["steady_period_s"] == pytest.approx(1.08395, abs=2e-5)
    assert m["t_first_toe_off"] == pytest.approx(1.0455, abs=1e-3)
    assert m["t_cycle_from_toe_off"] == pytest.approx(4.787, abs=2e-3)
    assert [st["speed_mps"] for st in m["steps"]] == pytest.approx(
        [0.2813, 0.6938, 0.7178, 0.7684, 0.7244], abs=5e-3)
    assert m["apa"]["cop_back_mm"] == pytest.approx(93.81, abs=0.5)


@pytest.mark.slow
def test_the_initiation_on_mujoco_s_own_contact_reaches_its_cycle():
    """`taga-mj experiment initiation-mujoco` (from the rest over the feet on MuJoCo's own
    contact; found by `taga-mj tune initiation --setting mujoco-contact --rest ...`, its
    header; 20 of 20 spreads reach the cycle at 0.25 and 0.125 ms with either timing
    spread, docs/data/initiation/rest-mujoco/check-*.json): golden values of `taga-mj
    experiment initiation-mujoco`: first toe-off 1.2795 s, the mujoco configuration's cycle
    (1.1183 s) 5 strides after it, the COP 49.3 mm back before the toe-off."""
    from taga_mj.studies import experiment as E

    m = E.run(E.load("initiation-mujoco")).summary["initiation"]
    assert m["reached_cycle"] and m["strides_to_cycle"] == 5
    assert m["steady_period_s"] == pytest.approx(1.1183, abs=1e-4)
    assert m["t_first_toe_off"] == pytest.approx(1.2795, abs=1e-3)
    assert m["apa"]["cop_back_mm"] == pytest.approx(49.3, abs=0.5)
