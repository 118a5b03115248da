"""taga-mj experiment convergence (taga_mj/studies/convergence.py): outcomes read from a sweep's
rows, agreement with the finest step, the table, and a tiny real run."""

from __future__ import annotations

import json

import pytest

from taga_mj.studies import convergence as CV
from taga_mj.errors import ConfigError


def _row(v, dt, fell, status="ok"):
    return {CV.PARAM: v, "sim.dt": dt, "status": status,
            "result.t_fall": 1.2 if fell else None}


def test_outcomes_and_agreement():
    rows = [_row(2.5, 0.00025, True), _row(2.5, 0.0000625, True),
            _row(2.6, 0.00025, False), _row(2.6, 0.0000625, True),
            _row(2.7, 0.00025, False), _row(2.7, 0.0000625, False),
            _row(2.8, 0.00025, False, status="error")]
    res = CV.outcomes(rows)
    assert res[2.6] == {0.00025: True, 0.0000625: False}
    assert 2.8 not in res                       # errors are left out
    assert CV.agreement(res, 0.00025, 0.0000625) == (2, 3)


def test_values_are_the_stated_grid():
    v = CV.values()
    assert len(v) == CV.N_POINTS >= 80
    assert v[0] == CV.RANGE[0] and v[-1] == CV.RANGE[1]


def test_bad_choices_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="schemes"):
        CV.run(tmp_path, schemes=["euler"])
    with pytest.raises(ConfigError, match="modes"):
        CV.run(tmp_path, modes=["sampled"])
    assert not any(tmp_path.iterdir())


def test_a_tiny_campaign(tmp_path):
    t = CV.run(tmp_path, jobs=1, schemes=["reference"], modes=["held", "located"],
               n_points=2, duration=0.3, dts=(0.0005, 0.00025))
    assert [(r["scheme"], r["switching"]) for r in t["rows"]] == [
        ("reference", "held"), ("reference", "located")]
    for r in t["rows"]:
        assert r["n_0.5ms"] == 2 and 0.0 <= r["agree_0.5ms"] <= 1.0
        assert r["walkers_0.25ms"] == 2          # 0.3 s: nobody falls yet
    md = CV.markdown(t)
    assert "| reference | located |" in md
    summary = json.loads((tmp_path / "reference-located" / "summary.json").read_text())
    assert summary["n_done"] == 4
