"""The search run to its answer (taga_mj/studies/tune/search.py): the stall rule, the
IPOP and BIPOP restarts on the one CMA-ES driver (a toy objective: a bowl whose floor
is 1, so that the stall rule ends each run), their reproducibility and resume, and the
human objective's robustness terms (taga_mj/studies/tune/robust.py)."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

from taga_mj.config.load import load_config
from taga_mj.errors import ConfigError
from taga_mj.studies import tune as T
from taga_mj.studies.protocols import Box


def test_a_run_stalls_when_its_best_falls_by_at_most_1_percent_over_10_generations():
    flat = [5.0, 4.0, 3.0] + [2.0] * 11
    assert T.stalled(flat)
    assert not T.stalled(flat[:-1])                   # only 9 generations since 2.0
    falling = [2.0 * 0.998 ** g for g in range(20)]    # 2 % over 10 generations
    assert not T.stalled(falling)
    assert T.stalled([2.0 * 0.9995 ** g for g in range(20)])
    assert not T.stalled([T.FAIL + 1.5] * 20)          # a run among the penalties goes on
    assert T.stalled([0.0] * 11)                       # a protocol's objective at its floor


def test_ipop_doubles_the_population_and_bipop_alternates_with_small_runs():
    first = {"regime": "first", "popsize": 8, "evaluations": 120}
    ipop = T.next_restart([first], "ipop", 8, 0.1, 1)
    assert (ipop["regime"], ipop["popsize"], ipop["sigma0"]) == ("large", 16, 0.1)
    ipop2 = T.next_restart([first, {**ipop, "evaluations": 320}], "ipop", 8, 0.1, 1)
    assert ipop2["popsize"] == 32
    small = T.next_restart([first], "bipop", 8, 0.1, 1)
    assert small["regime"] == "small" and 2 <= small["popsize"] <= 8
    assert 0.001 < small["sigma0"] <= 0.1 and small["budget"] == 60
    assert small == T.next_restart([first], "bipop", 8, 0.1, 1)           # seeded
    spent = [first, {**small, "evaluations": 130}]                      # small spent more
    large = T.next_restart(spent, "bipop", 8, 0.1, 1)
    assert (large["regime"], large["popsize"], large["sigma0"]) == ("large", 16, 0.1)
    with pytest.raises(ConfigError, match="--restart-regime"):
        T.next_restart([first], "lpop", 8, 0.1, 1)


@dataclass(frozen=True)
class Bowl:
    """A toy task: 1 + |x - c|^2 on the unit cube (every candidate 'walks')."""

    def __call__(self, point):
        x = np.array([point.params[k] for k in ("a", "b", "c")])
        f = 1.0 + float(np.sum((x - np.array([0.3, 0.6, 0.45])) ** 2))
        return {"objective": f, "walks": True, "misses": [], "reached": 1, "n_spreads": 1,
                "mean_score": 0.0}


def _problem() -> T.Problem:
    space = Box(("a", "b", "c"), np.zeros(3), np.ones(3))
    x0 = np.full(3, 0.8)
    return T.Problem(space, x0, Bowl(), {"objective": "bowl", "x0": x0.tolist()}, "bowl",
                     ("reached", "n_spreads", "mean_score"), lambda path, best, command, n: None, with_distance=False,
                     best_keys=("reached", "n_spreads", "mean_score"), fail_line=False)


def _bowl(out, evaluations=600, **kw):
    return T.search(_problem(), out, evaluations=evaluations, popsize=6, sigma0=0.2, seed=4,
                    jobs=1, progress=False, converge=True, **kw)


def test_restarted_runs_stall_restart_and_end_converged(tmp_path):
    s = _bowl(tmp_path / "ipop", restarts=3)
    runs = s["restarts"]
    assert [r["popsize"] for r in runs] == [6, 12]
    assert "stalled" in runs[0]["stopped"]
    assert "converged" in s["stopped"]                # the restart did not lower the best 1 %
    assert s["best"]["objective"] == pytest.approx(1.0, abs=1e-3)
    h = json.loads((tmp_path / "ipop" / "history.json").read_text())["evaluations"]
    assert {e["restart"] for e in h} == {0, 1}
    assert sum(e["restart"] == 1 for e in h) == runs[1]["evaluations"]
    assert min(e["eval"] for e in h if e["restart"] == 1) == runs[1]["first_eval"]
    again = _bowl(tmp_path / "again", restarts=3)
    assert again["best"] == s["best"] and again["n_evaluations"] == s["n_evaluations"]


def test_a_restart_from_the_best_samples_around_the_best_not_the_start(tmp_path):
    """--restart-from best: the restart's first generation lies around the best so far
    (the bowl's floor), not around the start (0.8, 0.8, 0.8)."""
    floor = np.array([0.3, 0.6, 0.45])

    def first_generation(s, out):
        h = json.loads((out / "history.json").read_text())["evaluations"]
        first = s["restarts"][1]["first_eval"]
        return np.array([e["x"] for e in h[first:first + 12]])

    best = _bowl(tmp_path / "best", restarts=1, restart_from="best")
    start = _bowl(tmp_path / "start", restarts=1)
    near = np.linalg.norm(first_generation(best, tmp_path / "best") - floor, axis=1).mean()
    far = np.linalg.norm(first_generation(start, tmp_path / "start") - floor, axis=1).mean()
    assert near < far


def test_bipop_runs_a_small_regime_within_its_budget(tmp_path):
    s = _bowl(tmp_path / "bipop", restarts=2, regime="bipop")
    runs = s["restarts"]
    assert runs[1]["regime"] == "small" and runs[1]["evaluations"] <= (
        runs[1]["budget"] + runs[1]["popsize"])
    assert runs[1]["popsize"] <= 6 and runs[1]["sigma0"] <= 0.2


def test_a_restarted_search_resumes_to_the_same_history(tmp_path):
    whole = _bowl(tmp_path / "whole", restarts=3)
    part = _bowl(tmp_path / "part", evaluations=whole["restarts"][1]["first_eval"] + 12,
                 restarts=3)
    assert len(part["restarts"]) == 2
    resumed = _bowl(tmp_path / "part", restarts=3, resume=True)
    a, b = (json.loads((tmp_path / d / "history.json").read_text())["evaluations"]
            for d in ("whole", "part"))
    assert [e["objective"] for e in a] == [e["objective"] for e in b]
    assert resumed["best"] == whole["best"]


@pytest.mark.parametrize("kw, named", [({"restarts": -1}, "--restarts"),
                                      ({"regime": "lpop"}, "--restart-regime"),
                                      ({"restart_from": "here"}, "--restart-from"),
                                      ({"robust": True, "objective": "paper"}, "--robust")])
def test_bad_restart_or_robust_options_are_refused_naming_them(tmp_path, kw, named):
    kw = {"objective": "human", **kw}
    with pytest.raises(ConfigError, match=named):
        T.tune(kw.pop("objective"), tmp_path, progress=False, evaluations=20, **kw)


@pytest.mark.slow
def test_the_default_survives_the_robustness_terms_and_human_extended_does_not():
    """The terms read the studies' outcomes: the default (forward pushes of 12.7 N s
    and more survived at every phase, every list-K spread reaching its cycle) scores 0;
    human-extended (4.1-12.8 N s) fails pushes of 10 N s; human, fitted with the terms
    (9.4-20.5 N s), survives them and its spreads reach its cycle."""
    from taga_mj.analysis.gait import run_metrics
    from taga_mj.studies.tune.robust import robustness_terms
    task = T.TuneTask("human", 30.0, robust=True)
    out = {}
    for name in ("default", "human-extended", "human"):
        cfg = task.scheme.configure(load_config(name))
        res = task.walk(cfg)
        period = float(run_metrics(res, transient=task.transient)["cycle_period_s"])
        out[name] = robustness_terms(cfg, task.scheme, res, period)
    assert out["default"]["push_failed"] == 0.0 and out["default"]["spread_failed"] == 0.0
    assert out["human-extended"]["push_failed"] > 0.0
    assert out["human"]["push_failed"] == 0.0 and out["human"]["spread_failed"] == 0.0


def test_sigterm_stops_a_search_as_ctrl_c_does_keeping_its_checkpoint(tmp_path):
    """``kill`` (SIGTERM) of ``taga-mj tune``: exit 130, the finished generations in the
    checkpoint, a resume message (a batch system's end of a job loses no generation)."""
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "taga_mj.studies.tune", "paper", "--out",
                             str(out), "--evaluations", "60", "--popsize", "3", "--duration",
                             "1", "--jobs", "1", "--quiet", "--switching", "held"],
                            stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (out / T.CHECKPOINT).exists() and time.time() - t0 < 120:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == T.EXIT_INTERRUPTED, err
    assert "--resume" in err
    assert len(T.load_checkpoint(out / T.CHECKPOINT)["history"]) % 3 == 0
