"""``taga-mj tune initiation`` and ``taga-mj tune stop``: the one search machinery
searching a protocol of descending commands (taga_mj/studies/tune/protocol.py): its
space, its tasks' scores against the protocol modules', the files it writes (best.toml
an experiment file), reproducibility, resume, a check over spreads, and bad options
refused naming them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from taga_mj.errors import ConfigError
from taga_mj.studies import experiment as E
from taga_mj.studies import initiation as I
from taga_mj.studies.pool import Point
from taga_mj.studies.tune import command, tune
from taga_mj.studies.tune.protocol import InitiationTask, box_of


def _shipped() -> dict:
    from pathlib import Path
    doc = Path(__file__).resolve().parents[1] / "docs" / "data" / "initiation" / "initiation-robust-check.json"
    return json.loads(doc.read_text())["protocol"]


def test_the_protocol_space_is_the_unit_cube_of_the_protocol_s_box():
    sp = box_of("initiation", wide=True)
    assert sp.keys == I.NAMES and sp.n == len(I.NAMES)
    x = sp.coordinates(_shipped())
    assert np.all((x >= sp.lower) & (x <= sp.upper))
    assert sp.values(x) == pytest.approx(_shipped())
    with pytest.raises(ConfigError, match="no lean"):
        sp.coordinates({"t_lean": 0.1})


def test_the_task_scores_a_protocol_as_the_protocol_module_does():
    """One evaluation = the protocol's runs over the spreads, scored by initiation.judge;
    the objective is 3 - their mean score."""
    task = InitiationTask(spreads=2, duration=3.0)
    rec = task(Point("eval-00000", 0, _shipped()))
    sp = I.Spreads(2, 2026)
    ref = task.reference()
    want = [I.run_one(I.standing_start(I.SETTINGS["coupled"][1], c), sp.apply(i, _shipped()),
                      3.0, ref, record_dt=0.05)[1]["score"] for i, c in enumerate(sp.cog)]
    assert rec["objective"] == pytest.approx(3.0 - np.mean(want), abs=0, rel=0)
    assert rec["n_spreads"] == 2 and rec["reached"] == 0 and not rec["walks"]
    assert [r["score"] for r in rec["runs"]] == want


def test_resampled_spreads_change_by_generation_not_within_one():
    t = InitiationTask(spreads=3, resample=True, popsize=4)
    a, b, c = t.spreads_of(0), t.spreads_of(3), t.spreads_of(4)
    assert np.array_equal(a.cog, b.cog) and not np.array_equal(a.cog, c.cog)
    assert a.cog[0] != 0.0                      # no nominal among resampled spreads


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune-initiation")
    start = tmp_path_factory.mktemp("start") / "protocol.json"
    start.write_text(json.dumps(_shipped()))
    kw = dict(popsize=2, seed=3, jobs=1, progress=False, duration=3.0, start=str(start),
              protocol={"spreads": 1, "wide": True})
    return out, tune("initiation", out, evaluations=4, **kw), kw


def test_a_protocol_search_writes_its_files_and_an_experiment_file(small):
    out, s, _ = small
    for f in ("history.csv", "history.json", "tune.json", "checkpoint.pkl", "best.toml",
              "convergence.png"):
        assert (out / f).is_file(), f
    assert s["n_evaluations"] == 4 and s["best"]["n_spreads"] == 1
    assert s["command"].startswith("taga-mj tune initiation") and "--wide" in s["command"]
    exp = E.load(str(out / "best.toml"))          # the best protocol, as an experiment
    assert exp.start == "standing" and exp.u0[-1][1] == I.U0
    best = s["best"]["params"]
    want = I.experiment_toml(best, I.set_angle("default", 0.0), "x")
    body = [ln for ln in want.splitlines() if ln.startswith(("t =", "value =", "amplitude"))]
    got = [ln for ln in (out / "best.toml").read_text().splitlines()
           if ln.startswith(("t =", "value =", "amplitude"))]
    assert got == body


def test_the_same_seed_gives_the_same_search_and_resume_extends_it(small, tmp_path):
    out, _, kw = small
    tune("initiation", tmp_path, evaluations=2, **kw)
    s = tune("initiation", tmp_path, evaluations=4, resume=True, **kw)
    a = json.loads((out / "history.json").read_text())["evaluations"]
    b = json.loads((tmp_path / "history.json").read_text())["evaluations"]
    assert [e["objective"] for e in a] == [e["objective"] for e in b]
    assert [e["params"] for e in a] == [e["params"] for e in b]
    assert s["n_evaluations"] == 4
    with pytest.raises(ConfigError, match="spreads"):
        tune("initiation", tmp_path, evaluations=4, resume=True,
             **{**kw, "protocol": {"spreads": 2, "wide": True}})


@pytest.mark.parametrize("argv, named", [
    (["--spreads", "0"], "--spreads"),
    (["--cog-spread", "0.5"], "cog_spread"),
    (["--duration", "1"], "--duration"),
    (["--start", "/nonexistent.json"], "--start"),
    (["--sigma0", "2"], "--sigma0"),
    (["--stride-goal", "-1"], "--stride-goal"),
])
def test_a_bad_protocol_option_exits_2_naming_it(tmp_path, capsys, argv, named):
    rc = command.main(["initiation", "--out", str(tmp_path / "o"), "--quiet", "--jobs", "1",
                       *argv])
    assert rc == 2 and named in capsys.readouterr().err


def test_protocol_options_are_refused_for_a_search_of_the_parameters(tmp_path):
    with pytest.raises(ConfigError, match="protocol options"):
        tune("paper", tmp_path, protocol={"spreads": 2}, progress=False)


# -- the stop (taga_mj/studies/stopping.py) through the same machinery ------------------

def _stop_shipped() -> dict:
    from pathlib import Path
    doc = Path(__file__).resolve().parents[1] / "docs" / "data" / "stop" / "stop-check.json"
    return json.loads(doc.read_text())["protocol"]


def test_the_stop_task_scores_a_protocol_as_the_stop_module_does():
    """One evaluation = the stop over the spreads, scored by stopping.judge; the
    objective is 3 (3.1 with the tie-break) minus their mean score."""
    from taga_mj.studies import stopping as St
    from taga_mj.studies.tune.protocol import StopTask
    task = StopTask(spreads=2, duration=3.0, tiebreak=True)
    rec = task(Point("eval-00000", 0, _stop_shipped()))
    ref = task.reference()
    sp = St.Spreads(2, 2026)
    want = [St.run_one(ref, sp.apply(i, _stop_shipped()), 3.0, tiebreak=True)[1]["score"]
            for i in range(2)]
    assert rec["objective"] == pytest.approx(3.1 - np.mean(want), abs=0, rel=0)
    assert [r["score"] for r in rec["runs"]] == want
    assert rec["n_spreads"] == 2 and rec["t_hs"] == ref.t_hs
    assert rec["reached"] == sum(r["stands"] for r in rec["runs"])


def test_the_shipped_stop_file_is_the_stop_module_s_rendering_of_its_checked_protocol(tmp_path):
    """`taga-mj tune stop --toml docs/data/stop/stop-check.json` writes stop.toml: the
    file, its check and the search share one definition of the protocol (and one
    reference cycle: the onset's time depends on it to the last bit)."""
    from pathlib import Path
    import taga_mj
    rc = command.main(["stop", "--toml", str(Path(__file__).resolve().parents[1] / "docs"
                                             / "data" / "stop" / "stop-check.json"),
                       "--out", str(tmp_path)])
    assert rc == 0
    shipped = (Path(taga_mj.__file__).parent / "config" / "experiments" / "stop.toml")
    body = [ln for ln in shipped.read_text().splitlines() if not ln.startswith("#")]
    assert [ln for ln in (tmp_path / "stop.toml").read_text().splitlines()
            if not ln.startswith("#")] == body


def test_a_stop_search_writes_an_experiment_file_and_a_check_counts_what_stands(tmp_path,
                                                                                 capsys):
    from taga_mj.studies import stopping as St
    kw = dict(popsize=2, seed=3, jobs=1, progress=False, duration=3.0,
              protocol={"spreads": 1})
    s = tune("stop", tmp_path / "s", evaluations=2, **kw)
    assert s["command"].startswith("taga-mj tune stop") and "--phase-spread" in s["command"]
    exp = E.load(str(tmp_path / "s" / "best.toml"))
    assert exp.start == "limit_cycle" and exp.measure == "stop"
    rc = command.main(["stop", "--check", str(tmp_path / "s" / "tune.json"), "--spreads", "1",
                       "--settings", "coupled", "--without", "inputs", "--quiet",
                       "--out", str(tmp_path / "c")])
    assert rc == 0
    res = json.loads((tmp_path / "c" / "check.json").read_text())
    assert res["protocol"]["amp_r"] == 0.0 == res["protocol"]["amp_l"]   # --without inputs
    row = res["settings"][0]
    assert row["stood"] == sum(r["stands"] for r in row["runs"]) and len(row["runs"]) == 1
    assert row["t_hs"] == St.limit_cycle_start(St.SETTINGS["coupled"][1]).t_hs
    assert "mujoco coupled" in capsys.readouterr().out


@pytest.mark.parametrize("argv, named", [
    (["stop", "--cog-spread", "0.001"], "--cog-spread"),
    (["initiation", "--phase-spread", "0.1"], "--phase-spread"),
    (["stop", "--wide"], "--wide"),
    (["stop", "--stride-goal", "3"], "--stride-goal"),
    (["stop", "--phase-spread", "0.9"], "phase_spread"),
    (["stop", "--setting", "adaptive"], "--setting"),
    (["stop", "--check", '{"phase": 0.1}'], "no u_len"),
    (["initiation", "--check", "{}", "--settings", "coupled,nowhere"], "nowhere"),
    (["stop", "--timing", "relative"], "--timing"),
    (["initiation", "--check", "{}", "--timing", "both"], "--timing"),
    (["initiation", "--check", "{}", "--stride-tolerance", "0.005"], "--stride-tolerance"),
    (["initiation", "--toml", "{}", "--stride-tolerance", "0.005"], "--stride-tolerance"),
    (["paper", "--check", "{}"], "--check"),
])
def test_a_bad_protocol_or_check_option_exits_2_naming_it(tmp_path, capsys, argv, named):
    rc = command.main([*argv, "--out", str(tmp_path / "o"), "--quiet", "--jobs", "1"])
    assert rc == 2 and named in capsys.readouterr().err


def test_a_stride_goal_scores_reaching_the_cycle_within_it_above_reaching_it_later():
    assert [I.cycle_score(k) for k in (2, 3, 4)] == [2.0 + 1 - 2 / 15, 2.0 + 1 - 3 / 15,
                                                     2.0 + 1 - 4 / 15]
    goal = [I.cycle_score(k, stride_goal=3) for k in (1, 3, 4, 5, 30)]
    assert goal[:2] == [3.0, 3.0]
    assert goal[2] == 2.0 + I.GOAL_MISSED * (1 - 1 / 15) and goal[3] < goal[2]
    assert goal[4] == 2.0                      # reached, however late, beats every fall


def _walk(periods: list[float]):
    """A run's contact record (what initiation.judge reads) walking with these right
    strides from t = 1 s: each foot's heel strikes, its toe lands 0.1 s later and lifts
    0.65 s after the strike; the left half a stride after the right; both heels down at
    t = 0, so that the first toe-off is the right's, 0.65 s after its first strike."""
    from types import SimpleNamespace
    strikes = 1.0 + np.concatenate([[0.0], np.cumsum(periods)])
    ev = []
    for site_h, site_t, shift in ((0, 2, 0.0), (1, 3, 0.5)):
        for a, b in zip(strikes[:-1], strikes[1:]):
            s = a + shift * (b - a)
            ev += [(s, site_h, 1), (s + 0.1, site_t, 1), (s + 0.5, site_h, 0),
                   (s + 0.65, site_t, 0)]
    ev = np.array(sorted(ev), dtype=float)
    t = np.round(np.arange(0.0, strikes[-1] + 0.01, 0.01), 10)
    return SimpleNamespace(t=t, q=np.zeros((len(t), 24)), dt=0.01, status="completed",
                           t_fall=None, contact_events=ev,
                           contact_initial=np.array([True, True, False, False]))


def test_a_tighter_stride_tolerance_counts_the_strides_until_the_periods_are_nearer():
    """--stride-tolerance: a search may count the cycle reached at a tighter tolerance
    than the check's 1 % (a margin); the check's judge is the same function at 1 %."""
    periods = [1.06, 0.95, 1.008, 1.003, 1.0, 1.0, 1.0, 1.0, 1.0]
    r = _walk(periods)
    at_1 = I.judge(r, float(r.t[-1]), 1.0, stride_goal=3)
    at_half = I.judge(r, float(r.t[-1]), 1.0, stride_goal=3, tol=0.005)
    assert at_1["strides_to_cycle"] + 1 == at_half["strides_to_cycle"]
    assert at_1["score"] == 3.0 == I.judge(r, float(r.t[-1]), 1.0, stride_goal=2)["score"]
    assert I.judge(r, float(r.t[-1]), 1.0, stride_goal=2, tol=0.002)["score"] < 3.0
    task = InitiationTask(stride_goal=3, stride_tolerance=0.005)
    assert "--stride-tolerance 0.005" in task.options()
    assert "--stride-tolerance" not in InitiationTask(stride_goal=3).options()
    for bad in (0.0, 0.2, True, float("nan")):
        with pytest.raises(ConfigError, match="--stride-tolerance"):
            InitiationTask(stride_tolerance=bad)


def test_a_search_s_spreads_under_both_timings_alternate_and_are_spread_as_the_check_does():
    """--timing both: the odd spreads spread the relative family's numbers (the release
    and inputs from the rhythm's onset), the even ones the absolute ones, each run as
    initiation.check runs that timing."""
    task = InitiationTask(spreads=2, duration=3.0, timing="both", time_spread=0.05)
    assert [task.timing_of(i) for i in range(4)] == ["absolute", "relative"] * 2
    rec = task(Point("eval-00000", 0, _shipped()))
    sp, ref = I.Spreads(2, 2026, spreading=task.spreading), task.reference()
    q = I.relative(_shipped())
    rel = I.run_one(task.start(sp.cog[1]), I.absolute(sp.apply(1, q), "relative"), 3.0, ref,
                    record_dt=0.05)[1]
    assert rec["runs"][1]["score"] == rel["score"]
    assert InitiationTask(spreads=2).timing_of(1) == "absolute"
    # the spread numbers differ: the relative family's times are intervals from t_u
    assert I.absolute(sp.apply(1, q), "relative") != sp.apply(1, _shipped())


def test_a_feet_search_adds_the_trailing_step_and_reaches_with_the_feet_together(tmp_path):
    """``tune stop --feet``: the box gains the trailing step (a start without it starts
    with it off), a spread reaches when it ends with the feet together, and the command
    names --feet (not --wide, though the box's ends differ from BOX's)."""
    from taga_mj.studies import stopping as St
    from pathlib import Path
    from taga_mj.studies.tune.protocol import StopTask, protocol_start
    start = str(Path(__file__).resolve().parents[1] / "docs" / "data" / "stop"
                / "stop-check.json")
    x0 = protocol_start(box_of("stop", feet=True), start)
    assert St.BOX_TRAIL.values(x0) == pytest.approx({**_stop_shipped(), **St.TRAIL_OFF})
    s = tune("stop", tmp_path / "s", evaluations=2, popsize=2, seed=3, jobs=1,
             progress=False, duration=3.0, start=start, protocol={"spreads": 1, "feet": True})
    assert "--feet" in s["command"] and "--wide" not in s["command"]
    rec = json.loads((tmp_path / "s" / "runs" / "eval-00000.json").read_text())
    assert set(St.TRAIL) <= set(rec["params"])
    res = rec["result"]
    assert res["reached"] == sum(r["together"] for r in res["runs"])
    assert StopTask(feet=True)._reaches({"stands": True, "together": False}) is False
    assert StopTask()._reaches({"stands": True, "together": False}) is True
    with pytest.raises(ConfigError, match="one of them"):
        StopTask(feet=True, tiebreak=True)


def test_the_shipped_mujoco_initiation_file_is_the_task_s_rendering_of_its_protocol(tmp_path):
    """`taga-mj tune initiation --toml docs/data/initiation/rest-mujoco/protocol.json
    --setting mujoco-contact --rest ...` writes initiation-mujoco.toml: the configuration,
    measure, MuJoCo's contact as its engine and the standing lean come from the setting."""
    from pathlib import Path
    import taga_mj
    shipped = (Path(taga_mj.__file__).parent / "config" / "experiments"
               / "initiation-mujoco.toml").read_text()
    note = "\n".join(ln[2:] for ln in shipped.splitlines() if ln.startswith("# "))
    rc = command.main(["initiation", "--toml", str(Path(__file__).resolve().parents[1] / "docs"
                       / "data" / "initiation" / "rest-mujoco" / "protocol.json"),
                       "--setting", "mujoco-contact", "--rest", "--lean-from", "nominal",
                       "--name", "initiation-mujoco", "--note", note, "--out", str(tmp_path)])
    assert rc == 0
    assert (tmp_path / "initiation-mujoco.toml").read_text() == shipped
    exp = E.load(str(tmp_path / "initiation-mujoco.toml"))
    assert exp.config == "mujoco" and exp.measure == "initiation"
    assert exp.scheme.contact == "mujoco" and exp.scheme.mode == "native"
