"""The robustness analysis (taga_mj.studies.robustness): scaling a group, the bisection, and
(slow) the measured ranges against the ones in the README."""

from __future__ import annotations

import pytest

from taga_mj.studies import robustness as R
from taga_mj.config.load import load_config


def test_scaled_changes_only_the_group():
    cfg = load_config("default")
    s = R.scaled(cfg, "sensory inputs (e)", 1.2)
    assert s.sensory.q3 == pytest.approx(1.2 * cfg.sensory.q3)
    assert s.sensory.theta_f0 == cfg.sensory.theta_f0          # not one of the q's
    assert s.rhythmic == cfg.rhythmic and s.connections == cfg.connections
    t = R.scaled(cfg, "time constants (b)", 0.9)
    assert t.oscillator.tau_prime_limb == pytest.approx(0.9 * cfg.oscillator.tau_prime_limb)
    assert t.oscillator.u0 == cfg.oscillator.u0


@pytest.mark.parametrize("side, threshold", [("high", 1.4567), ("low", 0.6234),
                                             ("high", 9.0), ("low", -1.0)])
def test_bisection_brackets_a_threshold(monkeypatch, side, threshold):
    """Against a synthetic model that walks below (above) a threshold factor, the
    bisection returns the threshold to TOLERANCE, or the limit when every factor walks."""
    q1 = load_config("default").sensory.q1

    def fake(cfg, setup, state=None):
        f = cfg.sensory.q1 / q1
        ok = f <= threshold if side == "high" else f >= threshold
        return {"walks": ok}

    monkeypatch.setattr(R, "walks", fake)
    r = R.bisect_side(("sensory inputs (e)", side, "limit_cycle", R.Setup(), None))
    if threshold > R.FACTOR_MAX or threshold < R.FACTOR_MIN:
        assert r["first_fail"] is None
        assert r["bound"] == (R.FACTOR_MAX if side == "high" else R.FACTOR_MIN)
    else:
        assert abs(r["first_fail"] - r["bound"]) <= R.TOLERANCE
        assert min(r["bound"], r["first_fail"]) <= threshold <= max(r["bound"], r["first_fail"])


@pytest.mark.slow
def test_robustness_from_the_limit_cycle_as_in_the_readme():
    """`taga-mj experiment robustness` on the default scheme and configuration (coupled,
    located; the default configuration, p_i3 = 8000, p_12 = 0.30; mujoco 4.2.0): from the
    limit cycle the sensory inputs walk from x0.226 to x1.703; the rhythmic force
    coefficients from x0.837 to x1.160 (to the bisection's 1 %; q6-tuned, located:
    x0.558 .. x1.328 and x0.84 .. x1.10)."""
    res = R.run(R.Setup(), progress=False, ic_sigmas=(), ic_seeds=0,
                groups=("sensory inputs (e)", "rhythmic force (d)"))
    rows = {(r["group"], r["start"]): r for r in res["groups"]}
    e = rows[("sensory inputs (e)", "limit_cycle")]
    d = rows[("rhythmic force (d)", "limit_cycle")]
    assert e["low"] == pytest.approx(0.226, abs=0.02) and e["high"] == pytest.approx(1.703, abs=0.02)
    assert d["low"] == pytest.approx(0.837, abs=0.02) and d["high"] == pytest.approx(1.160, abs=0.02)


def test_the_setup_chooses_the_scheme():
    from taga_mj.studies import robustness as Rb
    from taga_mj.config.load import load_config as _load
    cfg = _load("default")
    from taga_mj.sim.engines.factory import DEFAULT_MODE, Scheme
    assert Rb.Setup(scheme=Scheme(mode="native")).engine(cfg).mode == "native"
    assert Rb.Setup().engine(cfg).mode == DEFAULT_MODE == "coupled"
