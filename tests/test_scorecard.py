"""The ranked claims table (taga_mj.studies.scorecard): the candidates, the scoring rules and
the tables, on synthetic results (the campaign itself: README, `taga-mj experiment
scorecard`)."""

from __future__ import annotations

import json

import pytest

from taga_mj.studies import robustness as R
from taga_mj.studies import scorecard as S


def _walk(status="walking", cv=1e-6, heel=True, order=True):
    return {"status": status, "speed_mps": 1.1, "cycle_period_s": 1.13, "cycle_period_cv": cv,
            "n_strides": 40, "heel_first": heel, "state_sequence_ok": order,
            "t_fall": None if status == "walking" else 1.2}


def _ranges(met_groups=()):
    rows = []
    for g, (_, _, (lo, hi)) in R.GROUPS.items():
        for start in R.STARTS:
            ok = g in met_groups
            rows.append({"group": g, "start": start, "measured": True,
                         "low": lo if ok else 0.95, "high": hi if ok else 1.05,
                         "paper_low": lo, "paper_high": hi, "runs": 10})
    return rows


def test_every_candidate_of_the_shipped_list_is_a_valid_configuration():
    cands = S.NAMED + S.walkers()
    assert len(cands) > len(S.NAMED)
    for c in cands:
        for s in S.SETTINGS:
            S.setup_of(c, s[0]).load()          # raises ConfigError on a bad override
    located = S.setup_of(S.NAMED[0], "located")
    assert located.scheme.mode == "coupled" and located.load().sim.switching == "located"
    held = S.setup_of(S.NAMED[0], "held")
    assert held.scheme.mode == "native" and held.load().sim.switching == "held"


def test_a_fall_meets_no_claim_and_a_perfect_walker_meets_all():
    fall = S.score({"walk": _walk("fell")})
    assert fall["met"] == 0 and fall["claims"]["perturbed"] is False
    best = S.score({"walk": _walk(), "perturbed": 1.0, "perturbed_n": 20,
                    "ranges": _ranges(tuple(R.GROUPS))})
    assert best["met"] == best["of"] == 15
    assert best["coverage"] == pytest.approx(10.0)


def test_each_claim_is_scored_by_its_stated_bound():
    e = {"walk": _walk(cv=2 * S.CV_MAX, heel=False), "perturbed": 0.85, "perturbed_n": 20,
         "ranges": _ranges(("impedance (f)",))}
    s = S.score(e)["claims"]
    assert s["walks_60s"] and s["state_order"]
    assert not s["heel_first"] and not s["limit_cycle"] and not s["perturbed"]
    assert s["list_K: impedance (f)"] and s["limit_cycle: impedance (f)"]
    assert not s["list_K: connections (c)"]
    assert S.score({"walk": _walk(), "perturbed": 0.9, "perturbed_n": 20})["claims"]["perturbed"]
    # a range one step short of the paper's bound is not met
    row = {"low": 0.51, "high": 2.0, "paper_low": 0.5, "paper_high": 2.0}
    assert not S._range_met(row) and S._coverage(row) == pytest.approx(1.49 / 1.5)


def test_the_ranking_puts_more_claims_first_then_the_perturbed_fraction():
    a = {"walk": _walk(), "perturbed": 0.5, "perturbed_n": 20}
    b = {"walk": _walk(), "perturbed": 0.6, "perturbed_n": 20}
    c = {"walk": _walk("fell")}
    for e in (a, b, c):
        e["score"] = S.score(e)
    assert sorted([c, a, b], key=S.rank_key) == [b, a, c]


def test_walkers_are_read_from_the_campaigns_once_each_with_who_found_them(tmp_path):
    m = {"symbol": "u_7", "printed": "1.0", "misread": "-1.0", "keys": ["initial.u7"],
         "value": -1.0, "stage2": {"status": "walking"}}
    other = dict(m, misread="2.0", value=2.0, stage2={"status": "fell"})
    pair = {"a": m, "b": dict(m, symbol="y_2", keys=["initial.y2"], printed="0.984",
                              misread="0.9884", value=0.9884),
            "outcome": {"status": "walking"}}
    for name in ("held", "located"):
        (tmp_path / f"{name}.json").write_text(json.dumps(
            {"misreadings": [m, other], "pairs": [pair] if name == "held" else []}))
    held = S.walkers_from({"held": tmp_path / "held.json"})
    assert [w["sets"] for w in held] == [["initial.u7=-1.0"],
                                          ["initial.u7=-1.0", "initial.y2=0.9884"]]
    both = S.walkers_from({"held": tmp_path / "held.json", "located": tmp_path / "located.json"})
    assert both[0]["found_by"] == ["held", "located"] and both[1]["found_by"] == ["held"]


def test_the_tables_show_every_row():
    e = {"walk": _walk(), "perturbed": 0.25, "perturbed_n": 20, "ranges": _ranges()}
    e["score"] = S.score(e)
    f = {"walk": _walk("fell")}
    f["score"] = S.score(f)
    res = {"table": [dict(e, label="x", config="paper", sets=["initial.u7=-1.0"],
                          origin="printed", found_by=[], setting="located"),
                     dict(f, label="y", config="paper", sets=[], origin="printed",
                          found_by=[], setting="held")]}
    md = S.markdown(res).splitlines()
    assert len(md) == 4 and "5 of 20" in md[2] and "fell at 1.200 s" in md[3]
    assert "c- e- f- d- b-" in md[2]
    assert len(S.csv_text(res).strip().splitlines()) == 3


def test_a_tiny_campaign_runs_and_resumes_to_the_same_table(tmp_path, monkeypatch):
    """scorecard.run end to end on two candidates, one setting, short walks and no
    group ranges; a resume reads every job back and gives the same table."""
    monkeypatch.setattr(S, "WALK_S", 3.0)
    monkeypatch.setattr(S, "IC_SEEDS", 2)
    monkeypatch.setattr(S, "IC_ROUND", 2)
    monkeypatch.setattr(R, "GROUPS", {})
    cands = (S.NAMED[0], S.NAMED[1])            # q6-tuned walks, the printed values fall
    kw = dict(jobs=1, candidates=cands, n_ranged=0, settings=["located"], ranged=(),
              progress=False)
    a = S.run(tmp_path, **kw)
    runs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    b = S.run(tmp_path, resume=True, **kw)
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == runs
    assert json.dumps(a["table"], default=str) == json.dumps(b["table"], default=str)
    rows = {e["label"]: e for e in a["table"]}
    assert rows[S.NAMED[0].label]["walk"]["status"] != "fell"
    assert rows[S.NAMED[1].label]["walk"]["status"] == "fell"
    assert rows[S.NAMED[1].label]["score"]["met"] == 0
    assert a["table"][0]["label"] == S.NAMED[0].label
