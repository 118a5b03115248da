"""The push-recovery map's search (taga_mj.studies.pushmap): the bisection against a synthetic
survival threshold, and one real push evaluated as the map does."""

from __future__ import annotations

import pytest

from taga_mj.studies import pushmap as P


@pytest.mark.parametrize("threshold", [0.0, 3.3, 17.77, 500.0])
def test_search_finds_the_largest_survived_push(monkeypatch, threshold):
    def fake(setup, state, t_strike, period, phase, impulse):
        return {"impulse_Ns": impulse, "survives": abs(impulse) <= threshold}
    monkeypatch.setattr(P, "survives", fake)
    r = P.search((P.Setup(), None, 0.0, 1.0, 30.0, -1))
    if threshold >= P.EXPAND_NS[-1]:
        assert r["first_fail_Ns"] is None and r["max_Ns"] == P.EXPAND_NS[-1]
    else:
        assert r["max_Ns"] <= threshold < r["first_fail_Ns"]
        assert r["first_fail_Ns"] - r["max_Ns"] <= P.TOLERANCE_NS
    assert all(t["impulse_Ns"] < 0 for t in r["tried"])            # backward


def test_a_small_push_is_survived_and_a_huge_one_is_not():
    setup = P.Setup(settle=6.0, after=6.0)
    state, t_strike, period = P.reference(setup)
    assert 1.0 < period < 1.3 and t_strike > state.t
    assert P.survives(setup, state, t_strike, period, 30.0, 2.0)["survives"]
    big = P.survives(setup, state, t_strike, period, 30.0, 80.0)
    assert not big["survives"] and big.get("fell_at") is not None
