"""Tuning (taga_mj.studies.tune): the search space and its refusals, the walking constraint and
the two objectives, evaluation on the sweep's machinery, a tiny search's files, resume
after Ctrl-C giving the uninterrupted history, and (slow) the shipped tuned gaits."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from taga_mj.analysis import human
from taga_mj.studies.pool import Point
from taga_mj.studies import tune as T
from taga_mj.sim.engines.factory import Scheme
from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config
from taga_mj.config.params import paper_config

DATA = Path(__file__).parent / "data"
#: A tiny search: 3 generations of 3 candidates, 2 s walks, in this process.
#: A tiny search. Held switching: with located switching (the default) every candidate of
#: a 2 s walk scores alike and CMA-ES stops on flat fitness before the resume tests'
#: later generations.
TINY = dict(groups="d,e", popsize=3, duration=2.0, jobs=1, progress=False, switching="held")


# -- the search space -----------------------------------------------------------------

@pytest.mark.parametrize("groups, n", [("d,e", 26), ("d", 18), ("e", 8), ("b", 7), ("c,f", 13),
                                       ("impedance", 7), ("sensory.q6", 1),
                                       ("e,sensory.q6", 8)])
def test_search_space_maps_factors_to_values_and_back(groups, n):
    space = T.SearchSpace.parse(groups)
    assert space.n == n
    x = np.random.default_rng(3).uniform(-space.bound, space.bound, n)
    values = space.values(x)
    paper = paper_config()
    for k, xi in zip(space.keys, x):
        g, name = k.split(".")
        assert values[k] == pytest.approx(getattr(getattr(paper, g), name) * math.exp(xi),
                                          rel=1e-15)
    assert np.allclose(space.coordinates(values), x, rtol=0, atol=1e-14)
    cfg = space.config(x)
    for k in space.keys:
        g, name = k.split(".")
        assert getattr(getattr(cfg, g), name) == values[k]
    assert cfg.body == paper.body and cfg.initial == paper.initial


def test_the_extensions_are_searched_linearly_over_their_stated_ranges():
    """A published 0 (an extension off) is searched by linear steps over the
    range of space.RANGES, x = 0 at the published value, the range spanning 2 BOUND."""
    from taga_mj.studies.tune.space import RANGES
    space = T.SearchSpace.parse("extensions,impedance.pi1")
    assert space.linear == tuple(k for k in space.keys if k.startswith("extensions."))
    assert len(space.linear) == 10 and set(space.linear) == set(RANGES)
    values = space.values(np.zeros(space.n))
    assert values["extensions.k_stance_knee"] == 0.0 and values["impedance.pi1"] == 500.0
    assert values["extensions.swing_ankle_angle"] == paper_config().extensions.swing_ankle_angle
    lo, hi = space.values(space.lower), space.values(space.upper)
    for k in space.linear:
        assert lo[k] == pytest.approx(RANGES[k][0], abs=1e-12)
        assert hi[k] == pytest.approx(RANGES[k][1], abs=1e-12)
    width = space.upper - space.lower
    assert np.allclose(width[:-1], 2 * T.BOUND) and width[-1] == pytest.approx(2 * T.BOUND)
    x = np.random.default_rng(5).uniform(space.lower, space.upper)
    assert np.allclose(space.coordinates(space.values(x)), x, rtol=0, atol=1e-12)
    assert T.coordinates({"extensions.k_swing_ankle": 50.0})[0] == pytest.approx(T.BOUND)
    with pytest.raises(ConfigError, match="posture.k_ankle"):
        T.coordinates({"posture.k_ankle": 10.0})          # a 0 without a range
    with pytest.raises(ConfigError, match="no search range"):
        T.SearchSpace.parse("posture.k_ankle")            # a 0 without a range


def test_the_paper_lists_and_groups_hold_what_they_say():
    e = T.SearchSpace.parse("e").keys
    assert e == tuple(f"sensory.q{i}" for i in range(1, 9))
    sensory = T.SearchSpace.parse("sensory").keys
    assert "sensory.theta_f0" in sensory and "sensory.cop_x" not in sensory   # a choice
    ground = T.SearchSpace.parse("ground").keys
    assert "ground.k_g" in ground and "ground.height" not in ground           # published 0
    assert T.SearchSpace.parse("d").keys == tuple(f"rhythmic.p{i}" for i in range(1, 19))


@pytest.mark.parametrize("groups, named", [
    ("d,zz", "'zz'"), ("sensory.q99", "sensory.q99"), ("rhythmc.p1", "'rhythmc.p1'"),
    ("sensory.cop_x", "sensory.cop_x"), ("ground.height", "ground.height"), (" , ", "at least one"),
])
def test_a_bad_group_is_refused_naming_it(groups, named):
    with pytest.raises(ConfigError, match=named.replace(".", r"\.")):
        T.SearchSpace.parse(groups)


def test_a_bad_group_on_the_command_line_exits_2_naming_it(tmp_path, capsys):
    assert T.main(["paper", "--out", str(tmp_path / "o"), "--groups", "d,qq"]) == 2
    assert "'qq'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# -- the walking constraint and the objectives -----------------------------------------

WALKING = {"status": "walking", "t_end": 20.0, "cycle_period_cv": 0.001, "heel_first": True,
           "state_sequence_ok": True}


def _fell(t):
    return {"status": "fell", "t_end": t, "cycle_period_cv": None, "heel_first": False,
            "state_sequence_ok": False}


def test_the_paper_objective_ranks_a_walking_candidate_below_a_falling_one():
    far = np.full(26, T.BOUND)                   # the farthest walker the space holds
    assert T.paper_objective(WALKING, far, 20.0) < T.paper_objective(_fell(19.99), np.zeros(26), 20.0)
    not_converged = {**WALKING, "cycle_period_cv": 0.02}
    assert T.paper_objective(WALKING, far, 20.0) < T.paper_objective(not_converged, np.zeros(26), 20.0)


def test_the_paper_objective_grows_with_the_distance():
    x = np.random.default_rng(0).normal(0, 0.05, 26)
    f = [T.paper_objective(WALKING, s * x, 20.0) for s in (0.0, 0.5, 1.0, 2.0)]
    assert f[0] == 0.0 and f == sorted(f) and len(set(f)) == 4
    assert f[2] == pytest.approx(float(x @ x), rel=1e-14)
    q6 = T.coordinates({"sensory.q6": 2.7})        # the default configuration's one change
    assert T.distance(q6) == pytest.approx(0.0111, abs=5e-5)


def test_failing_candidates_are_graded_a_longer_survival_first():
    walking = T.paper_objective(WALKING, np.zeros(3), 20.0)
    survived = [T.penalty({**WALKING, **miss}, 20.0) for miss in
                ({"heel_first": False}, {"heel_first": False, "cycle_period_cv": 0.1},
                 {"status": "stalled", "heel_first": False, "cycle_period_cv": None})]
    fell = [T.penalty(_fell(t), 20.0) for t in (15.0, 5.0, 1.2)]
    order = [walking] + survived + fell + [T.ERROR_OBJECTIVE]
    assert order == sorted(order) and len(set(order)) == len(order)
    assert all(T.FAIL < p for p in survived + fell)


def test_the_human_objective_is_the_weighted_sum_for_walkers_only():
    terms = {k: 0.5 + i for i, k in enumerate(T.HUMAN_WEIGHTS)}
    want = sum(w * terms[k] for k, w in T.HUMAN_WEIGHTS.items())
    assert T.human_objective(WALKING, terms, 20.0) == pytest.approx(want, rel=1e-14)
    assert T.human_objective(_fell(19.0), None, 20.0) == T.penalty(_fell(19.0), 20.0)
    huge = {k: 1e9 for k in T.HUMAN_WEIGHTS}
    assert T.human_objective(WALKING, huge, 20.0) < T.penalty({**WALKING, "heel_first": False}, 20.0)


def _analysis_of(shift_sd: float):
    """A stand-in GaitAnalysis whose curves are the human means shifted by shift_sd SDs
    (GRF by shift_sd x GRF_SCALE_BW), whose scalars are the normative values shifted by
    shift_sd half-ranges and whose GRF peaks lie shift_sd GRF scales outside people's."""
    H, N = human.curves(), human.normative()
    prof = {f"{j}_r": SimpleNamespace(mean=H[j].mean + shift_sd * (H[j].hi - H[j].mean))
            for j in ("hip", "knee", "ankle")}
    prof["grf_vertical"] = SimpleNamespace(mean=H["grf_vertical"].mean + shift_sd * T.GRF_SCALE_BW)
    scalars = {k: N[k].value + shift_sd * 0.5 * (N[k].high - N[k].low) for k in T.SCALAR_TERMS}
    # the first peak shift_sd scales above the band, the collision spike as much above it
    first = T.FIRST_PEAK_BAND_BW[1] + shift_sd * T.GRF_SCALE_BW
    peaks = {"first_peak": first, "collision_vertical": first + shift_sd * T.GRF_SCALE_BW}
    return SimpleNamespace(profiles=prof, scalars=scalars, peaks=peaks)


@pytest.mark.parametrize("shift", [0.0, 0.5, 2.0])
def test_the_human_terms_count_in_sds_of_the_human_data(shift):
    terms = T.human_terms(_analysis_of(shift))
    for k in T.HUMAN_WEIGHTS:
        assert terms[k] == pytest.approx(shift, abs=1e-12), k
    for j in ("hip", "knee", "ankle"):
        assert terms[f"{j}_within_1sd"] == (1.0 if shift <= 1.0 else 0.0)


# -- evaluating points on the sweep's machinery -----------------------------------------

def cube(point):
    """A tiny task (module level: it travels to pool workers)."""
    return {"y": point.params["sensory.q6"] ** 3}


def test_evaluate_returns_records_in_order_and_writes_each(tmp_path):
    points = [Point(f"eval-{i:05d}", i, {"sensory.q6": 1.0 + 0.1 * i}) for i in range(5)]
    recs = T.evaluate(cube, points, tmp_path, jobs=2)
    assert [r["id"] for r in recs] == [p.id for p in points]
    assert [r["result"]["y"] for r in recs] == [p.params["sensory.q6"] ** 3 for p in points]
    assert sorted(f.name for f in tmp_path.glob("*.json")) == [f"{p.id}.json" for p in points]
    seen = []
    again = T.evaluate(cube, points, tmp_path, jobs=1, on_result=seen.append)
    assert again == recs and len(seen) == 5            # read back, not run again


def test_a_search_on_a_dask_cluster_gives_the_history_of_one_in_this_process(tmp_path):
    distributed = pytest.importorskip("distributed")
    kw = {**TINY, "jobs": None}
    here = T.tune("paper", tmp_path / "here", evaluations=6, **TINY)
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=2,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        there = T.tune("paper", tmp_path / "there", evaluations=6, dask=client, **kw)
    a, b = (json.loads((tmp_path / d / "history.json").read_text())["evaluations"]
            for d in ("here", "there"))
    assert _same(a) == _same(b) and here["best"] == there["best"]


# -- a tiny search ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    summary = T.tune("paper", out, evaluations=6, **TINY)
    return out, summary


def test_a_tiny_search_writes_all_its_files(tiny):
    out, summary = tiny
    for f in ("checkpoint.pkl", "history.csv", "history.json", "best.toml", "convergence.png",
              "tune.json"):
        assert (out / f).is_file(), f
    assert sorted(p.name for p in (out / "runs").glob("*.json")) == [
        f"eval-{i:05d}.json" for i in range(6)]
    assert summary["n_evaluations"] == 6 and summary["n_generations"] == 2
    hist = json.loads((out / "history.json").read_text())["evaluations"]
    rows = list(csv.DictReader((out / "history.csv").open()))
    assert [int(r["eval"]) for r in rows] == list(range(6))
    assert [float(r["objective"]) for r in rows] == [e["objective"] for e in hist]
    assert [r["generation"] for r in rows] == ["0"] * 3 + ["1"] * 3
    assert all(float(r["rhythmic.p5"]) == e["params"]["rhythmic.p5"] for r, e in zip(rows, hist))
    # tune.json is the summary returned; the checkpoint holds the whole history
    assert json.loads((out / "tune.json").read_text()) == json.loads(json.dumps(summary))
    assert summary["settings"]["popsize"] == 3 and summary["settings"]["objective"] == "paper"
    assert summary["settings"]["keys"] == list(T.SearchSpace.parse("d,e").keys)
    assert summary["evaluations"] == 6 and summary["stopped"]
    assert summary["command"].startswith(f"taga-mj tune paper --out {out} --evaluations 6")
    ck = T.load_checkpoint(out / T.CHECKPOINT)
    assert ck["version"] == T.CHECKPOINT_VERSION and ck["generation"] == 2
    assert ck["history"] == hist and ck["settings"] == summary["settings"]
    run = json.loads((out / "runs" / "eval-00004.json").read_text())
    assert run["id"] == "eval-00004" and run["params"] == hist[4]["params"]
    assert (out / "best.toml").read_text().startswith(f"# {summary['command']}\n")
    assert (out / "convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_best_configuration_loads_with_load_config(tiny):
    out, summary = tiny
    hist = json.loads((out / "history.json").read_text())["evaluations"]
    best = min(hist, key=lambda e: e["objective"])
    assert summary["best"]["id"] == best["id"]
    cfg = load_config(str(out / "best.toml"))
    for k, v in best["params"].items():
        g, name = k.split(".")
        assert getattr(getattr(cfg, g), name) == v, k
    assert cfg.impedance == paper_config().impedance


def test_the_convergence_plot_shows_the_generations_best_and_median(tiny):
    out, _ = tiny
    hist = json.loads((out / "history.json").read_text())["evaluations"]
    s = T.generation_stats(hist)
    f = np.array([e["objective"] for e in hist]).reshape(2, 3)
    assert np.array_equal(s["best"], f.min(axis=1))
    assert np.array_equal(s["median"], np.median(f, axis=1))
    assert np.array_equal(s["best_so_far"], np.minimum.accumulate(f.min(axis=1)))


def test_a_folder_holding_a_search_is_refused_without_resume(tiny):
    out, _ = tiny
    with pytest.raises(ConfigError, match="--resume"):
        T.tune("paper", out, evaluations=6, **TINY)
    with pytest.raises(ConfigError, match="seed: 1 in the checkpoint, 2 now"):
        T.tune("paper", out, evaluations=6, resume=True, **{**TINY, "seed": 2})


def test_the_integrator_is_the_candidates_and_part_of_the_search(tiny, tmp_path):
    out, summary = tiny
    assert "--integrator" not in summary["command"]             # rk4, the default
    with pytest.raises(ConfigError, match="integrator"):        # not this search's integrator
        T.tune("paper", out, evaluations=6, resume=True, integrator="implicitfast", **TINY)
    with pytest.raises(ConfigError, match="--integrator: 'euler'"):
        T.tune("paper", tmp_path / "bad", evaluations=6, integrator="euler", **TINY)
    assert not (tmp_path / "bad").exists()
    fast = T.tune("paper", tmp_path / "fast", evaluations=3, integrator="implicitfast",
                  final=False, **TINY)
    assert fast["command"].endswith("--integrator implicitfast")
    rec = json.loads((tmp_path / "fast" / "runs" / "eval-00000.json").read_text())
    params = rec["params"]
    # the record is the implicitfast walk of that candidate, not the rk4 one
    task = T.TuneTask("paper", TINY["duration"],
                      scheme=Scheme(integrator="implicitfast", switching="held"))
    again = task(Point("eval-00000", 0, params))
    assert rec["result"]["t_end"] == again["t_end"]
    assert rec["result"]["objective"] == again["objective"]
    rk4 = T.TuneTask("paper", TINY["duration"], scheme=Scheme(switching="held"))(
        Point("eval-00000", 0, params))
    assert (rk4["t_end"], rk4["objective"]) != (again["t_end"], again["objective"])


def _same(history):
    keep = ("generation", "eval", "id", "objective", "walks", "status", "params", "x", "t_end")
    return [{k: e[k] for k in keep} for e in history]


def test_resume_after_an_interruption_gives_the_uninterrupted_history(tmp_path, monkeypatch):
    whole = T.tune("paper", tmp_path / "whole", evaluations=9, **TINY)
    calls, armed = [], [True]
    real = T.TuneTask.__call__

    def interrupted(self, point):
        calls.append(point.id)
        if armed[0] and len(calls) == 5:         # Ctrl-C in the second generation
            armed[0] = False
            raise KeyboardInterrupt
        return real(self, point)

    monkeypatch.setattr(T.TuneTask, "__call__", interrupted)
    with pytest.raises(KeyboardInterrupt):
        T.tune("paper", tmp_path / "cut", evaluations=9, **TINY)
    ck = T.load_checkpoint(tmp_path / "cut" / T.CHECKPOINT)
    assert ck["generation"] == 1 and len(ck["history"]) == 3
    assert (tmp_path / "cut" / "runs" / "eval-00003.json").is_file()   # kept, reused below
    calls.clear()
    resumed = T.tune("paper", tmp_path / "cut", evaluations=9, resume=True, **TINY)
    assert calls == [f"eval-{i:05d}" for i in range(4, 9)]
    a, b = (json.loads((tmp_path / d / "history.json").read_text())["evaluations"]
            for d in ("whole", "cut"))
    assert _same(a) == _same(b)
    assert resumed["best"] == whole["best"]


def test_ctrl_c_exits_130_with_the_checkpoint_written(tmp_path, monkeypatch, capsys):
    real = T.TuneTask.__call__
    calls = []

    def interrupted(self, point):
        calls.append(point.id)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(self, point)

    monkeypatch.setattr(T.TuneTask, "__call__", interrupted)
    out = tmp_path / "o"
    rc = T.main(["paper", "--out", str(out), "--evaluations", "9", "--popsize", "3",
                 "--duration", "1", "--jobs", "1", "--quiet"])
    assert rc == T.EXIT_INTERRUPTED
    assert "--resume" in capsys.readouterr().err
    assert len(T.load_checkpoint(out / T.CHECKPOINT)["history"]) == 3
    assert len(list(csv.DictReader((out / "history.csv").open()))) == 3
    assert (out / "best.toml").is_file()
    best = min(T.load_checkpoint(out / T.CHECKPOINT)["history"], key=lambda e: e["objective"])
    cfg = load_config(str(out / "best.toml"))              # the best of the kept generation
    assert all(getattr(getattr(cfg, k.split(".")[0]), k.split(".")[1]) == v
               for k, v in best["params"].items())
    assert json.loads((out / "tune.json").read_text())["stopped"] == {"interrupted": "True"}


# -- the shipped tuned configurations (slow) ----------------------------------------------

def _distance(config):
    return T.distance(T.coordinates(T.changed_values(load_config(config))))


def test_tuned_paper_is_nearer_the_published_values_than_the_default():
    """The search's answer to the paper's procedure: 26 small changes of (d) and (e)
    nearer than the default's single one (q6 x 0.9, 0.0111), everything else as
    published."""
    cfg = load_config("tuned-paper")
    assert set(T.changed_values(cfg)) == set(T.SearchSpace.parse("d,e").keys)
    assert _distance("tuned-paper") < 0.5 * _distance("default")


@pytest.mark.parametrize("name", ["human-extended", "human"])
def test_the_human_fits_searched_d_e_f_and_every_extension(name):
    """human-extended and human: the values of their searches, d, e, f and the
    extensions (not in Taga 1995), changed and nothing else; each extension on; each
    file's header says so."""
    from pathlib import Path
    import taga_mj
    cfg = load_config(name)
    head = (Path(taga_mj.__file__).parent / "config" / "configs" / f"{name}.toml").read_text()
    assert "NOT IN TAGA (1995)" in head.splitlines()[0]
    assert set(T.changed_values(cfg)) == set(T.SearchSpace.parse("d,e,f,extensions").keys)
    ext = cfg.extensions
    assert min(ext.k_swing_ankle, ext.k_swing_hip, ext.k_stance_knee, ext.heel_pad_depth) > 0
    assert ext.stance_knee_angle < 0                      # a flexed stance knee set point


def _golden():
    return json.loads((DATA / "golden_tuned.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("config", ["tuned-paper", "tuned-human", "human-extended", "human"])
@pytest.mark.parametrize("engine", ["mujoco", "reference"])
def test_a_tuned_configuration_walks_like_its_golden_run(config, engine):
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.factory import make_engine
    from taga_mj.analysis.gait import run_metrics
    from taga_mj.sim.simulate import simulate
    g = _golden()
    ref = g["configs"][config][engine]
    cfg = load_config(config)
    res = simulate(make_engine(cfg, engine), NeuralController(cfg), g["duration_s"],
                   record_dt=cfg.sim.record_dt)
    m = run_metrics(res)
    assert T.misses(m) == [], res.message
    for key, tol in g["tolerances"].items():
        assert m[key] == pytest.approx(ref[key], rel=tol), key


def test_a_first_peak_inside_people_s_band_and_no_spike_above_it_cost_nothing():
    ga = _analysis_of(0.0)
    ga.peaks = {"first_peak": 1.1, "collision_vertical": 0.9}
    terms = T.human_terms(ga)
    assert terms["grf_first_peak"] == 0.0 and terms["grf_collision"] == 0.0
    ga.peaks = {"first_peak": 1.64, "collision_vertical": 1.45}      # too high, no spike
    assert T.human_terms(ga)["grf_first_peak"] == pytest.approx((1.64 - 1.25) / 0.1)
    ga.peaks = {"first_peak": 0.9, "collision_vertical": 1.3}        # too low, a spike
    terms = T.human_terms(ga)
    assert terms["grf_first_peak"] == pytest.approx(1.0)
    assert terms["grf_collision"] == pytest.approx(4.0)
    ga.peaks = {}
    terms = T.human_terms(ga)
    assert math.isnan(terms["grf_first_peak"]) and math.isnan(terms["grf_collision"])


def test_the_robustness_terms_add_to_the_human_objective_with_their_weights():
    terms = T.human_terms(_analysis_of(0.0))
    m = {"status": "walking", "cycle_period_cv": 1e-4, "heel_first": True,
         "state_sequence_ok": True}
    base = T.human_objective(m, terms, 60.0)
    more = T.human_objective(m, {**terms, "push_failed": 0.5, "spread_failed": 0.25}, 60.0)
    assert more - base == pytest.approx(T.ROBUST_WEIGHTS["push_failed"] * 0.5 + T.ROBUST_WEIGHTS["spread_failed"] * 0.25)


def test_the_held_out_comparison_reads_wbds01_s_own_angles():
    """held_out compares with WBDS01's overground angles (both sides' mean), which no
    objective term reads: its own curve scores 0 deg, r 1, all the cycle within one SD;
    the group's mean scores what the two data sets differ by."""
    from taga_mj.studies.tune.summary import held_out
    w, H = human.wbds01(), human.curves()
    own = {f"{j}_r": SimpleNamespace(mean=0.5 * (w[f"{c}_R_deg"] + w[f"{c}_L_deg"]))
           for j, c in (("hip", "hip_flex"), ("knee", "knee_flex"), ("ankle", "ankle_dorsi"))}
    got = held_out(SimpleNamespace(profiles=own))
    assert all(v["rms_deg"] == 0.0 and v["r"] == pytest.approx(1.0) and v["within_1sd"] == 1.0
               for v in got.values())
    group = held_out(SimpleNamespace(profiles={f"{j}_r": SimpleNamespace(mean=H[j].mean)
                                               for j in ("hip", "knee", "ankle")}))
    assert all(v["rms_deg"] > 0.5 and v["within_1sd"] < 1.0 for v in group.values()), group


@pytest.mark.slow
def test_human_s_gait_against_the_group_the_held_out_walk_and_people_s_grf():
    """Golden values of the robust fit, `python -c "from taga_mj.studies.tune.summary
    import config_summary as s; print(s('human'))"` (60 s, MuJoCo native RK4, the 0.25 ms
    GRF): within one SD of the group mean over 75 / 48 / 54 % of the cycle (hip, knee,
    ankle), of WBDS01's overground walk 93 / 53 / 31 %; the first vertical GRF peak 1.266
    BW and the collision 1.188 BW below it."""
    s = T.config_summary("human")
    assert s["walks"]
    t, h, g = s["terms"], s["held_out"], s["grf_peaks_bw"]
    for joint, group, held in (("hip", 0.752, 0.931), ("knee", 0.475, 0.535),
                               ("ankle", 0.545, 0.307)):
        assert t[f"{joint}_within_1sd"] == pytest.approx(group, abs=0.02), joint
        assert h[joint]["within_1sd"] == pytest.approx(held, abs=0.02), joint
    assert g["first_peak"] == pytest.approx(1.266, abs=0.005)
    assert g["collision_vertical"] == pytest.approx(1.188, abs=0.005)
    assert g["collision_vertical"] < g["first_peak"]
