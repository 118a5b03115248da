"""Experiments as files (taga_mj.studies.experiment): every key checked, the shipped examples
valid, the runs deterministic up to the perturbation, pushes timed by phase, loads
split the run, and the README's worked example runs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from taga_mj.analysis import resim
from taga_mj.analysis.run import RUN_FILES, load_run
from taga_mj.studies import experiment as E
from taga_mj.errors import ConfigError
from taga_mj.config.load import load_config

README = Path(__file__).resolve().parent.parent / "README.md"
BASE = {"name": "t", "duration": 6.0}


@pytest.mark.parametrize("name", E.shipped())
def test_shipped_experiments_are_valid(name):
    exp = E.load(name)
    assert exp.name == name and (exp.perturbed or exp.sweep) and exp.description


@pytest.mark.parametrize("data, key", [
    ({"durration": 5.0}, "durration"),
    ({"push": [{"segment": "hat", "impulse": [1, 0], "at": 1.0, "when": 2}]}, "when"),
    ({"push": [{"segment": "arm", "impulse": [1, 0], "at": 1.0}]}, "segment"),
    ({"push": [{"segment": "hat", "impulse": [1, 0], "phase": 120.0}]}, "phase"),
    ({"push": [{"segment": "hat", "impulse": [1, 0], "at": 9.0}]}, "push[1]"),
    ({"push": [{"segment": "hat", "impulse": "big", "at": 1.0}]}, "impulse"),
    ({"push": [{"segment": "hat", "impulse": [1, 0], "force": [1, 0], "at": 1.0}]}, "push[1]"),
    ({"load": [{"segment": "thigh_r", "mass": 5.0, "t": 1.0}]}, "load[1].segment"),
    ({"load": [{"segment": "hat", "mass": -5.0, "t": 1.0}]}, "load[1].mass"),
    ({"terrain": {"kind": "lava"}}, "ground.terrain"),
    ({"terrain": {"kind": "slope", "slope": 2.0}}, "ground.slope"),
    ({"set": {"body.m_H": -1.0}}, "body.m_H"),
    ({"set": {"oscillator.u00": 1.0}}, "oscillator.u00"),
    ({"periodic": [{"neurons": ["hip_r"], "amplitude": 1.0, "period": 1.0}]}, "neurons"),
    ({"u0": {"course": [[1.0, 6.0], [0.5, 7.0]]}}, "u0.course"),
    ({"start": {"from": "sitting"}}, "start.from"),
    ({"change": [{"key": "posture.k_ankle", "value": 0.0, "t": 1.0, "when": 2}]}, "when"),
    ({"input": [{"neurons": ["hip_r"], "amplitude": 1.0, "t_on": 0.0, "t_off": 1.0}]},
     "input[1].neurons"),
    ({"input": [{"neurons": ["hip_ext_r"], "amplitude": 1.0, "t_on": 1.0, "t_off": 0.5}]},
     "input[1]: t_on"),
    ({"input": [{"neurons": ["hip_ext_r"], "amplitude": 1.0, "t_on": 1.0}]},
     "input[1]: missing key 't_off'"),
    ({"change": [{"key": "posture.k_ankle", "value": 0.0}]}, "change[1]: missing key 't'"),
    ({"change": [{"key": "posture.k_ankle", "value": -1.0, "t": 1.0}]}, "posture.k_ankle"),
    ({"change": [{"key": "body.m_H", "value": 40.0, "t": 1.0}]}, "change[1]: body.m_H"),
    ({"change": [{"key": "oscillator.u0", "value": 6.0, "t": 9.0}]}, "change[1].t"),
    ({"change": [{"key": "oscillator.u0", "value": "six", "t": 1.0}]}, "change[1].value"),
    ({"engine": {"engine": "reference", "mode": "coupled"}}, "engine"),
    ({"duration": "long"}, "duration"),
])
def test_bad_experiment_refused_naming_the_key(data, key):
    with pytest.raises(ConfigError, match=re.escape(key)):
        E.from_dict({**BASE, **data})


def test_a_push_is_a_schedule_pulse_timed_from_its_start():
    """A push holds its sim.schedule.Pulse (from 0 to its length; an impulse made a force
    by schedule.impulse_pulse), started at its time by applied; the pulse's own checks
    name the push."""
    from taga_mj.sim.schedule import Pulse
    exp = E.from_dict({**BASE, "push": [
        {"segment": "hat", "impulse": [4.0, -1.0], "length": 0.2, "torque": 1.5, "at": 3.0},
        {"segment": "pelvis", "force": [30.0, 0.0], "phase": 20.0, "after": 2.0}]})
    a, b = exp.pushes
    assert a.pulse == Pulse("hat", 0.0, 0.2, 20.0, -5.0, 1.5) and a.pulse.impulse == (4.0, -1.0)
    assert (a.at, a.phase, a.after) == (3.0, None, 0.0)
    assert b.pulse == Pulse("pelvis", 0.0, 0.1, 30.0, 0.0, 0.0) and b.phase == 20.0
    assert a.applied(3.0) == Pulse("hat", 3.0, 3.2, 20.0, -5.0, 1.5)
    assert E.schedule_of(exp, [3.0, 4.5]).pulses == (a.applied(3.0), b.applied(4.5))
    with pytest.raises(ConfigError, match=re.escape("push[1]: segment 'arm'; choose one of hat")):
        E.from_dict({**BASE, "push": [{"segment": "arm", "force": [1, 0], "at": 1.0}]})


def test_unknown_experiment_and_bad_toml(tmp_path):
    with pytest.raises(ConfigError, match="unknown experiment"):
        E.load("no-such-experiment")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        E.load(str(bad))


@pytest.fixture(scope="module")
def push_run():
    exp = E.from_dict({**BASE, "duration": 8.0,
                       "push": [{"segment": "hat", "impulse": [4.0, 0.0], "phase": 50.0,
                                 "after": 3.0}]})
    return exp, E.run(exp)


def test_push_is_timed_by_phase_and_changes_nothing_before(push_run):
    exp, r = push_run
    strikes = E.right_heel_strikes(r.baseline)
    first = strikes[strikes >= 3.0][0]
    period = float(np.mean(np.diff(strikes)[-5:]))
    t_on = r.summary["applied"]["pushes"][0]["t_on"]
    assert t_on == pytest.approx(first + 0.5 * period)
    before = r.baseline.t < t_on
    assert np.array_equal(r.baseline.q[before], r.perturbed.q[before])
    after = (r.baseline.t > t_on + 0.1) & (r.baseline.t <= r.perturbed.t[-1])
    assert not np.allclose(r.baseline.q[after], r.perturbed.q[after][: after.sum()])
    p = r.summary["perturbed"]
    assert p["status"] == "walking" and p["first_perturbation_s"] == pytest.approx(t_on)


def test_load_splits_the_run_and_weighs(tmp_path):
    exp = E.from_dict({**BASE, "duration": 2.0, "load": [{"segment": "hat", "mass": 8.0, "t": 1.0}]})
    r = E.run(exp)
    t = r.perturbed.t
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(2.0)
    assert r.perturbed.message == "ran 2 s"
    before = t < 1.0
    assert np.array_equal(r.baseline.q[before], r.perturbed.q[before])
    # heavier: the vertical ground force exceeds the unloaded one by about the load's
    # weight while the gait has not yet answered (measured +75 N of 78 N in 1.05-1.3 s)
    late = (t > 1.05) & (t <= 1.3)
    Fy = lambda res: res.F_g[:, :, 1].sum(1)  # noqa: E731
    assert Fy(r.perturbed)[late].mean() > Fy(r.baseline)[late].mean() + 0.5 * 8.0 * 9.8
    out = tmp_path / "out"
    paths = E.write(r, out)
    assert all(p.is_file() for p in paths)
    assert sorted(p.relative_to(out).as_posix() for p in paths) == sorted(
        [*RUN_FILES, *(f"unperturbed/{f}" for f in RUN_FILES), "experiment.json"])
    summary = json.loads((out / "experiment.json").read_text())
    assert summary["experiment"] == "t" and summary["duration_s"] == 2.0
    assert summary["applied"]["loads"] == [{"segment": "hat", "mass": 8.0, "t": 1.0}]
    assert summary["applied"]["pushes"] == []
    assert summary["unperturbed"]["status"] == r.summary["unperturbed"]["status"]
    for folder, res in ((out, r.perturbed), (out / "unperturbed", r.baseline)):
        stored = load_run(folder)                  # as `taga-mj walk` writes a run
        assert np.array_equal(stored.q, res.q) and np.array_equal(stored.F_g, res.F_g)
        assert stored.metrics["experiment"] == "t" and stored.metrics["t_end"] == res.t[-1]
        assert stored.metrics["controller"] == "neural"
        # a folder the command line rebuilds the engine of (the result carries its scheme)
        assert resim.make_engine(stored).name == stored.metrics["engine"]


def test_readme_worked_example_runs(tmp_path):
    """The README's "Perturbation experiments" Python example, as printed."""
    text = README.read_text()
    m = re.search(r"<!-- experiment-example -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md has no experiment example block"
    code = m.group(1).replace('"duration": 30.0', '"duration": 8.0')
    code = code.replace('"renders/experiments/my-push"', repr(str(tmp_path / "my-push")))
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    assert ns["result"].summary["perturbed"]["status"] == "walking"
    assert (tmp_path / "my-push" / "experiment.json").is_file()
    written = json.loads((tmp_path / "my-push" / "experiment.json").read_text())
    assert written["experiment"] == "my-push" and written["duration_s"] == 8.0
    (push,) = written["applied"]["pushes"]
    assert push["segment"] == "hat" and push["impulse_Ns"] == [8.0, 0.0]
    assert push["phase_pct"] == 30.0 and push["t_on"] > 5.0
    assert push["t_off"] == pytest.approx(push["t_on"] + 0.1)
    assert written["perturbed"]["status"] == "walking"


def test_experiment_with_a_sweep_runs_every_point(tmp_path):
    """An experiment file's [sweep] runs the experiment at each point (added to [set]),
    through the sweep runner; a bad sweep key is refused naming it, before anything runs."""
    import json
    f = tmp_path / "sw.toml"
    f.write_text('name = "sw"\nduration = 1.0\n[[push]]\nsegment = "hat"\nimpulse = [1.0, 0.0]\n'
                 'at = 0.5\n[sweep.grid]\n"oscillator.u0" = [6.0, 6.1]\n')
    exp = E.load(str(f))
    s = E.run_sweep(exp, str(f), tmp_path / "out", jobs=1, progress=False)
    assert s["n_done"] == 2 and s["n_ok"] == 2
    rows = json.loads((tmp_path / "out" / "summary.json").read_text())["rows"]
    assert [r["oscillator.u0"] for r in rows] == [6.0, 6.1]
    assert all(r["result.recovered"] is not None for r in rows)
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "b"\nduration = 1.0\n[sweep.grid]\n"oscillator.u00" = [6.0]\n')
    with pytest.raises(ConfigError, match="oscillator.u00"):
        E.load(str(bad))


def test_start_from_a_named_run(tmp_path):
    """start.from = "run": the end state of a run folder; the experiment then continues
    that run exactly (its first record is the saved state)."""
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.engines.factory import make_engine
    from taga_mj.config.load import load_config
    from taga_mj.sim.simulate import save_state, simulate
    cfg = load_config("default")
    r = simulate(make_engine(cfg), NeuralController(cfg), 2.0)
    (tmp_path / "run").mkdir()
    save_state(tmp_path / "run" / "state.npz", r.final)
    exp = E.from_dict({**BASE, "duration": 1.0, "start": {"from": "run", "run": str(tmp_path / "run")},
                       "push": [{"segment": "hat", "impulse": [1.0, 0.0], "at": 0.5}]})
    res = E.run(exp)
    assert np.array_equal(res.baseline.q[0], r.final.q)
    with pytest.raises(ConfigError, match="start.run"):
        E.from_dict({**BASE, "start": {"from": "run", "run": str(tmp_path / "nothing")}})


def test_a_limit_cycle_start_is_walked_once_per_process_and_handed_out_as_copies():
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim.simulate import settled_state
    from taga_mj.sim.engines.factory import make_engine
    exp = E.from_dict({"name": "a", "duration": 1.0,
                       "start": {"from": "limit_cycle", "settle": 1.5}})
    E._settled.cache_clear()
    cfg = load_config("default")
    ctl = NeuralController(cfg)
    a = E.start_state(exp, ctl)
    b = E.start_state(E.from_dict({"name": "b", "duration": 3.0, "start": {
        "from": "limit_cycle", "settle": 1.5}}), ctl)
    info = E._settled.cache_info()
    assert (info.misses, info.hits) == (1, 1)
    fresh = settled_state(make_engine(cfg), NeuralController(cfg), 1.5)
    for st in (a, b):
        assert np.array_equal(st.q, fresh.q) and np.array_equal(st.c, fresh.c)
        assert st.t == 0.0 and st.n_steps == 0
    a.q[:] = 0.0                                   # a caller's change stays its own
    assert np.array_equal(E.start_state(exp, ctl).q, fresh.q)


def test_a_standing_start_and_a_change(tmp_path):
    """start.from = "standing": the configuration with [set] stands ``settle`` s from its
    standing start (studies/standing.py), the posture term's set angles the posture's;
    a [[change]] sets a packed parameter at its time in the perturbed run only."""
    exp = E.from_dict({**BASE, "duration": 1.0,
                       "set": {"oscillator.u0": 0.0, "posture.k_ankle": 1000.0,
                               "posture.b_ankle": 50.0},
                       "start": {"from": "standing", "settle": 1.0},
                       "change": [{"key": "posture.k_ankle", "value": 0.0, "t": 0.5}]})
    assert exp.changes[0].t == 0.5 and exp.perturbed and exp.first_perturbation([]) == 0.5
    cfg = exp.configuration()
    from taga_mj.studies.standing import standing_posture
    q, _ = standing_posture(cfg)
    assert cfg.posture.ankle_angle == pytest.approx(q[2 * 8 + 4] - q[2 * 8 + 6])
    assert E.schedule_of(exp, []).changes == exp.changes
    res = E.run(exp)
    assert res.baseline.success                          # stands on
    assert res.baseline.q[0, 1] == res.perturbed.q[0, 1]  # the same start
    # the release at 0.5 s: the same run before it, another after
    before = res.baseline.t <= 0.5
    assert np.array_equal(res.baseline.q[before], res.perturbed.q[before])
    assert not np.array_equal(res.baseline.q[-1], res.perturbed.q[-1])


def test_an_input_is_constant_over_its_window():
    """[[input]]: a constant added to the chosen neurons over [t_on, t_off) (a periodic
    input of frequency 0 and phase pi/2), in the schedule beside the periodic ones and
    recorded apart from them."""
    import math
    exp = E.from_dict({**BASE, "input": [{"neurons": ["hip_ext_r", "knee_flex_l"],
                                          "amplitude": 1.25, "t_on": 0.5, "t_off": 1.0}]})
    (p,) = exp.inputs
    assert exp.periodic == () and exp.perturbed and exp.first_perturbation([]) == 0.5
    assert (p.frequency, p.phase, p.amplitude) == (0.0, math.pi / 2, 1.25)
    assert p.amplitude * math.sin(2 * math.pi * p.frequency * 0.7 + p.phase) == 1.25
    assert E.schedule_of(exp, []).periodic == (p,)
