"""The one description of how a run is simulated (taga_mj.sim.engines.factory.Scheme):
every bad field refused naming it and what is allowed, the combinations that mean
nothing refused, the default mode, the overrides it implies, its records, and every
command and study reading the same record."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from taga_mj import bench, cli
from taga_mj.analysis import floquet, resim
from taga_mj.analysis.gait import TRANSIENT_S
from taga_mj.analysis.run import Run
from taga_mj.config.load import load_config
from taga_mj.errors import ConfigError
from taga_mj.sim.engines.factory import (DEFAULT_MODE, SCHEME_KEYS, Scheme, record_fields)
from taga_mj.studies import common, convergence, experiment as E, pushmap as P
from taga_mj.studies import robustness as R, scorecard as SC, sweep as S, tune as T

DATA = Path(__file__).resolve().parent / "data"


# -- validation ----------------------------------------------------------------------------

@pytest.mark.parametrize("field, allowed", [
    ("engine", "mujoco, reference"), ("mode", "native, coupled"),
    ("integrator", "rk4, implicitfast"), ("contact", "paper, mujoco"),
    ("switching", "held, located"), ("rk", "classic, gill")])
@pytest.mark.parametrize("where, name", [("", "{f}"), ("engine.", "engine.{f}"),
                                         ("--", "--{f}")])
def test_a_bad_value_is_refused_naming_the_field_and_the_allowed_values(field, allowed,
                                                                        where, name):
    with pytest.raises(ConfigError) as e:
        Scheme(**{field: "euler"}, where=where)
    assert str(e.value) == (f"{name.format(f=field)}: 'euler' is not allowed; choose one "
                            f"of {allowed}")


@pytest.mark.parametrize("kw, flags, table", [
    (dict(engine="reference", mode="coupled"),
     "--mode coupled: means nothing for --engine reference",
     "engine.mode = 'coupled': means nothing for engine.engine = 'reference'"),
    (dict(engine="reference", integrator="implicitfast", contact="mujoco"),
     "--integrator implicitfast --contact mujoco: means nothing for --engine reference",
     "engine.integrator = 'implicitfast', engine.contact = 'mujoco': means nothing for "
     "engine.engine = 'reference'"),
    (dict(mode="coupled", integrator="implicitfast"),
     "--integrator implicitfast: means nothing for --mode coupled",
     "engine.integrator = 'implicitfast': means nothing for engine.mode = 'coupled'"),
])
def test_combinations_that_mean_nothing_are_refused_naming_the_options(kw, flags, table):
    with pytest.raises(ConfigError, match=re.escape(flags)):
        Scheme(**kw, where="--")
    with pytest.raises(ConfigError, match=re.escape(table)):
        Scheme.from_dict(kw, "engine")


def test_the_reference_engine_takes_its_own_defaults_and_either_rk():
    assert Scheme(engine="reference", mode="native", integrator="rk4", contact="paper",
                  rk="gill", switching="held").mode == "native"


def test_what_depends_on_the_configuration_is_refused_when_the_engine_is_built():
    cfg = load_config("default")
    with pytest.raises(ConfigError, match="sim.rk = 'gill'"):         # native has no Gill
        Scheme(mode="native", rk="gill").make_engine(cfg)
    with pytest.raises(ConfigError, match="--switching held"):        # located + mj_step
        Scheme(mode="native", contact="mujoco").make_engine(cfg)
    assert Scheme(contact="mujoco").make_engine(cfg).contact == "mujoco"   # coupled, located


# -- the default mode -----------------------------------------------------------------------

@pytest.mark.parametrize("kw, mode", [
    ({}, DEFAULT_MODE), (dict(integrator="implicitfast"), "native"),
    (dict(contact="mujoco"), "coupled"), (dict(engine="reference"), "native"),
    (dict(mode="native"), "native"), (dict(switching="held", rk="gill"), "coupled")])
def test_the_mode_is_resolved_when_the_record_is_made(kw, mode):
    s = Scheme(**kw)
    assert s.mode == mode and DEFAULT_MODE == "coupled"
    assert s.make_engine(load_config("default", ["sim.switching=held"])).name.startswith(
        "reference" if s.engine == "reference" else f"mujoco_{mode}")


def test_replace_keeps_the_resolved_mode():
    """The record holds the resolved mode: another integrator on the default's record is
    coupled with implicitfast, refused, not re-resolved to native."""
    with pytest.raises(ConfigError, match="means nothing for mode coupled"):
        dataclasses.replace(Scheme(), integrator="implicitfast")
    assert dataclasses.replace(Scheme(mode="native"), integrator="implicitfast").mode == "native"


# -- the overrides it implies --------------------------------------------------------------

def test_sets_and_configure_apply_switching_and_rk_and_nothing_else():
    cfg = load_config("default")
    assert Scheme().sets() == () and Scheme().configure(cfg) is cfg
    s = Scheme(switching="held", rk="gill")
    assert s.sets() == ("sim.switching=held", "sim.rk=gill")
    c = s.configure(cfg)
    assert (c.sim.switching, c.sim.rk) == ("held", "gill")
    assert (cfg.sim.switching, cfg.sim.rk) == ("located", "classic")    # cfg unchanged
    assert c == load_config("default", list(s.sets()))                    # as --set does
    assert dataclasses.replace(c, sim=cfg.sim) == cfg                      # only sim changed
    assert c.sim.dt == cfg.sim.dt and c.name == cfg.name
    only = Scheme(rk="gill").configure(cfg)
    assert (only.sim.switching, only.sim.rk) == ("located", "gill")


def test_the_engine_runs_the_configured_configuration():
    cfg = load_config("default")
    eng = Scheme(switching="held", rk="gill").make_engine(cfg)
    assert (eng.cfg.sim.switching, eng.cfg.sim.rk) == ("held", "gill")
    assert Scheme().make_engine(cfg).cfg.sim.switching == "located"


# -- records --------------------------------------------------------------------------------

@pytest.mark.parametrize("s", [
    Scheme(), Scheme(engine="reference", rk="gill"),
    Scheme(mode="native", integrator="implicitfast", contact="mujoco", switching="held"),
    Scheme(switching="located", rk="classic")])
def test_as_dict_and_from_dict_round_trip_through_json(s):
    d = json.loads(json.dumps(s.as_dict()))
    assert Scheme.from_dict(d) == s
    assert list(d) == [k for k in SCHEME_KEYS if getattr(s, k) is not None]


def test_as_dict_leaves_the_configurations_settings_out():
    assert Scheme().as_dict() == {"engine": "mujoco", "mode": "coupled", "integrator": "rk4",
                                  "contact": "paper"}
    assert Scheme(engine="reference", switching="held").as_dict() == {
        "engine": "reference", "mode": "native", "integrator": "rk4", "contact": "paper",
        "switching": "held"}


def test_from_dict_refuses_unknown_keys_and_other_types():
    with pytest.raises(ConfigError, match=r"engine: unknown key 'solver'; allowed: engine, "
                                          r"mode, integrator, contact, switching, rk"):
        Scheme.from_dict({"solver": "rk4"}, "engine")
    with pytest.raises(ConfigError, match=r"engine\.rk: expected str, got int 4"):
        Scheme.from_dict({"rk": 4}, "engine")
    with pytest.raises(ConfigError, match=r"task: expected a table"):
        Scheme.from_dict(["mujoco"], "task")


def test_words():
    assert Scheme().words() == "MuJoCo coupled RK4"
    assert Scheme(integrator="implicitfast", contact="mujoco", switching="held").words() == (
        "MuJoCo native implicitfast, MuJoCo's contact, switches held")
    assert Scheme(engine="reference", rk="gill").words() == "reference engine, gill RK"


def test_task_records_read_as_before_the_scheme():
    """sweep.json and a search's settings hold a task's scheme by its keys, as the
    [task] table gives them and as the records of before did (a resume reads them)."""
    rec = S._task_record(S.WalkTask(duration=5.0, sets=("sim.dt=0.000125",)))
    assert rec["fields"] == {"config": "default", "duration": 5.0, "engine": "mujoco",
                             "mode": "coupled", "integrator": "rk4", "contact": "paper",
                             "sets": ("sim.dt=0.000125",), "transient": S.TRANSIENT_S}
    fields = record_fields(T.TuneTask("paper", scheme=Scheme(integrator="implicitfast",
                                                             switching="located")))
    assert fields == {"objective": "paper", "duration": T.DEFAULT_DURATION, "engine": "mujoco",
                      "mode": "native", "integrator": "implicitfast", "contact": "paper",
                      "switching": "located", "transient": TRANSIENT_S}
    # an option added since is recorded only when set, so the records above still read
    robust = record_fields(T.TuneTask("human", robust=True))
    assert robust["robust"] is True and "robust" not in record_fields(T.TuneTask("human"))


def test_a_sweep_folder_of_before_the_scheme_resumes(tmp_path):
    """A sweep.json written before the scheme was one record (its task's fields flat,
    as WalkTask had them) is this sweep's: _claim takes it."""
    task = S.WalkTask(duration=5.0)
    sweep = S.Sweep.from_spec({"grid": {"oscillator.u0": [6.0]}})
    old = {"spec": sweep.spec, "task": {"type": "taga_mj.studies.sweep.WalkTask", "fields": {
        "config": "default", "duration": 5.0, "engine": "mujoco", "mode": "coupled",
        "integrator": "rk4", "contact": "paper", "sets": [], "transient": S.TRANSIENT_S}},
        "points": [{"id": "run-0000", "params": {"oscillator.u0": 6.0}}]}
    (tmp_path / "sweep.json").write_text(json.dumps(old))
    S._claim(tmp_path, S._record_of(sweep, task), resume=True)        # no SweepError
    other = S._record_of(sweep, dataclasses.replace(task, scheme=Scheme(mode="native")))
    with pytest.raises(S.SweepError, match="task.fields.mode: 'coupled' in sweep.json, "
                                           "'native' now"):
        S._claim(tmp_path, other, resume=True)


def test_a_task_table_gives_the_scheme_by_its_keys():
    t = S.WalkTask.from_table({"duration": 3.0, "integrator": "implicitfast",
                               "switching": "held"})
    assert t.scheme == Scheme(mode="native", integrator="implicitfast", switching="held")
    assert t.base().sim.switching == "held"
    with pytest.raises(ConfigError, match="task: unknown solver"):
        S.WalkTask.from_table({"solver": "rk4"})
    with pytest.raises(ConfigError, match=r"task\.mode: 'euler' is not allowed"):
        S.WalkTask.from_table({"mode": "euler"})


def test_a_sweep_cannot_sweep_what_the_scheme_fixes():
    task = S.WalkTask(duration=1.0, scheme=Scheme(switching="held"))
    pts = S.Sweep.from_spec({"grid": {"sim.switching": ["located"]}}).points
    with pytest.raises(ConfigError, match="sim.switching is the task's scheme's"):
        task.check(pts)
    S.WalkTask(duration=1.0).check(pts)             # left to the configuration: swept


def test_a_stored_run_gives_its_scheme():
    m = json.loads((DATA / "short_walk_metrics.json").read_text())
    cfg = load_config("default")
    assert resim.scheme_of(Run({}, m, cfg)) == Scheme(mode="native")
    assert resim.scheme_of(Run({}, {"engine": "mujoco_native_rk4"}, cfg)) == Scheme(mode="native")
    assert resim.scheme_of(Run({}, {"engine": "reference", "mode": None}, cfg)) == Scheme(
        engine="reference")


# -- every command and study on the one record ----------------------------------------------

def test_pushmap_and_robustness_share_one_setup():
    for study in (P, R):
        assert issubclass(study.Setup, common.Setup) and study.Setup is not common.Setup
        assert not hasattr(study, "_engine")                 # the duplicate is gone
        assert study.Setup().scheme == Scheme()
    assert {f.name for f in dataclasses.fields(P.Setup)} - {
        f.name for f in dataclasses.fields(common.Setup)} == {"after"}
    assert {f.name for f in dataclasses.fields(R.Setup)} - {
        f.name for f in dataclasses.fields(common.Setup)} == {"horizon"}
    s = R.Setup(scheme=Scheme(mode="native", switching="held"), sets=("sensory.q6=2.7",))
    cfg = s.load()
    assert (cfg.sim.switching, cfg.sensory.q6) == ("held", 2.7)
    assert s.engine(cfg).mode == "native"
    assert P.Setup(scheme=Scheme(integrator="implicitfast")).engine(cfg).mode == "native"


def test_the_scorecards_settings_are_schemes_handed_to_the_setup():
    for name, words, scheme in SC.SETTINGS:
        setup = SC.setup_of(SC.NAMED[1], name)
        assert setup.scheme is scheme and words.startswith(scheme.words())
        assert setup.load().sim.switching == scheme.switching
    assert [s.mode for _, _, s in SC.SETTINGS] == ["native", "coupled"]


def test_every_study_declares_its_scheme_as_a_scheme():
    assert all(isinstance(s, Scheme) for _, s in convergence.SCHEMES)
    assert all(isinstance(s, Scheme) for _, s, _ in bench.SCHEMES)
    assert isinstance(bench.Q6_NATIVE_HELD_RUN[2], Scheme)
    assert all(isinstance(s, Scheme) for _, s in floquet.LOOP_MAPS)
    assert floquet.SCHEME == Scheme(mode="native")
    assert not hasattr(floquet, "engine_options")
    for cls in (S.WalkTask, T.TuneTask, E.Experiment, common.Setup):
        f = {f.name: f for f in dataclasses.fields(cls)}
        assert isinstance(f["scheme"].default, Scheme), cls
        assert not {"engine", "mode", "integrator", "contact", "switching"} & set(f), cls
    assert T.TuneTask("paper").scheme == Scheme(switching="located")


def test_the_experiment_engine_table_is_the_scheme():
    exp = E.from_dict({"name": "t", "duration": 6.0,
                       "engine": {"integrator": "implicitfast", "switching": "held"}})
    assert exp.scheme == Scheme(mode="native", integrator="implicitfast", switching="held")
    assert exp.configuration().sim.switching == "held"
    assert E.from_dict({"name": "t", "duration": 6.0}).scheme == Scheme()
    with pytest.raises(ConfigError, match=re.escape("engine.mode: 'euler' is not allowed; "
                                                    "choose one of native, coupled")):
        E.from_dict({"name": "t", "duration": 6.0, "engine": {"mode": "euler"}})


def test_the_command_line_options_make_one_scheme():
    args = cli.build_parser().parse_args(["walk", "--integrator", "implicitfast",
                                          "--switching", "held", "--rk", "classic"])
    s = cli._scheme(args)
    assert s == Scheme(mode="native", integrator="implicitfast", switching="held",
                       rk="classic")
    cfg = cli._config(args, s)
    assert (cfg.sim.switching, cfg.sim.rk) == ("held", "classic")
    assert cli._scheme(cli.build_parser().parse_args(["walk"])) == Scheme()
    bad = cli.build_parser().parse_args(["walk", "--engine", "reference", "--integrator",
                                         "implicitfast"])
    with pytest.raises(ConfigError, match="--integrator implicitfast: means nothing for "
                                          "--engine reference"):
        cli._scheme(bad)
