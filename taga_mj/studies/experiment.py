"""Experiments as files: a configuration, a start, a duration and perturbations,
run on the one loop and summarised (``taga-mj experiment NAME|FILE.toml``).

An experiment file (TOML; shipped examples in ``taga_mj/config/experiments/``)::

    name = "push"
    description = "what it shows"
    config = "default"            # a named configuration or a TOML file
    # measure = "initiation"      # optional: the measures of a start from standing
                                  # (studies/initiation.py) or of a stop
                                  # (studies/stopping.py), added to the summary; or
                                  # "initiation+stop", both, with the stop's protocol
    # stop_at = 10.0              # starting at stop_at [s] (a stop: its first
                                  # perturbation by default)
    duration = 30.0               # [s] after the start
    [set]                         # --set-style overrides, "group.name" = value
    "oscillator.u0" = 6.0
    [start]
    from = "list_K"               # or "limit_cycle": `config` walks `settle` s from list K
    settle = 20.0                 # first; [set], a sweep's values, the terrain apply after;
    # run = "renders/walk"        # or from = "run": the end state (state.npz) of a run;
                                  # or from = "standing": quiet standing (studies/standing.py)
                                  # of the configuration with [set], stood `settle` s;
    # cog_ahead = 0.0             # with the COG this far [m] ahead of the feet's middle
    # rest = false                # true: at the closed loop's rest there (the posture
                                  # term's set angle offset by standing.rest_offset)
    [engine]                      # as the walk command's options (the run's Scheme)
    engine = "mujoco"             # mujoco | reference
    mode = "coupled"              # coupled | native (default: native with implicitfast or
                                  # MuJoCo's contact)
    integrator = "rk4"            # rk4 | implicitfast
    contact = "paper"             # paper | mujoco
    # switching = "held"          # held | located (default: the configuration's)
    # rk = "gill"                 # classic | gill (default: the configuration's)
    [[push]]                      # a force pulse on a segment's centre of mass
    segment = "hat"
    impulse = [20.0, 0.0]         # (J_x, J_y) [N s] over `length`; or force = [F_x, F_y] [N]
    length = 0.1                  # [s]
    at = 12.0                     # [s] after the start; or phase = 30.0 (percent of the
    # phase = 30.0                # cycle after the first right heel strike at or after
    # after = 10.0                # `after` s, timed on the unperturbed run)
    torque = 0.0                  # [N m], clockwise
    [[load]]                      # added mass at a segment's centre of mass, from t on
    segment = "hat"               # hat | pelvis (one thigh/shank/foot mass serves both legs)
    mass = 10.0
    t = 10.0
    [terrain]                     # the ground profile (ground.* of the configuration)
    kind = "slope"                # flat | slope | step | sine | bumps
    slope = 0.05                  # [rad]; step/sine/bumps: amplitude, wavelength; bumps: seed
    x0 = 15.0                     # where the profile departs from flat [m]
    [u0]
    course = [[0.0, 6.0], [10.0, 6.0], [12.0, 7.0]]   # (t, u0), piecewise linear
    [[input]]                     # a constant input added to chosen neurons (eq. 8) over
    neurons = ["hip_ext_r"]       # [t_on, t_off): a brief command to start the rhythm
    amplitude = 1.3
    t_on = 0.8
    t_off = 1.3
    [[change]]                    # a packed parameter set to a value at t (a descending
    key = "posture.k_ankle"       # command: e.g. the posture term released)
    value = 0.0
    t = 1.0
    [[periodic]]                  # a rhythmic input added to chosen neurons (eq. 8)
    neurons = ["hip_flex_r", "hip_ext_l"]
    amplitude = 0.5
    period = 1.05                 # [s] (or frequency [Hz])
    t_on = 10.0
    [sweep.grid]                  # optional: run the experiment at every point (added to
    "oscillator.u0" = [5.5, 6.0]  # [set]); or [sweep.random] (see taga_mj.studies.sweep)

Every key is checked before anything runs: an unknown key, a wrong type or an
impossible value is a :class:`~taga_mj.errors.ConfigError` naming it.

Everything a file says is a few lines of Python (README, "Perturbation
experiments")::

    exp = experiment.load("push")                     # or experiment.Experiment(...)
    result = experiment.run(exp)                      # baseline and perturbed runs
    result.summary["recovered"], result.summary["strides_to_recover"]

What is run: the experiment twice from the same start, without and with its
perturbations (the unperturbed run times the phase of phase-timed pushes and gives
the reference cycle period); a load splits the perturbed run at its time into a
run on the unloaded and a run on the loaded body, continued from the same state.
Recovery (the summary): the right-heel-strike cycle periods after the first
perturbation; *recovered* when the periods come back within 1 % of the unperturbed
run's and stay there, after ``strides_to_recover`` strides; *settled* when they come
within 1 % of their own final value (for a lasting change: a load, a slope, a new
u0), after ``strides_to_settle`` strides.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from contextlib import ExitStack
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import sweep
from ..analysis import run as stored_run
from ..analysis.gait import (cycle_period, heel_strikes, recovery, right_heel_strikes,
                             run_metrics)
from ..config.load import load_config, read_toml
from ..config.params import Config, apply_overrides
from ..errors import ConfigError
from ..files import output_dir, save_json
from ..model.body import segments as B
from ..model.neural.controller import NeuralController
from ..model.neural.rhythm import NEURONS
from ..sim.engines.factory import Scheme
from ..sim.schedule import (ParameterChange, PeriodicInput, Pulse, Schedule, compile_schedule,
                            impulse_pulse)
from ..sim.simulate import (check_record_size, concatenate, read_state, settled_state,
                            simulate)
from . import initiation, stopping
from .standing import (offset_set_angle, quiet_standing_state, rest_offset, standing_config,
                       standing_posture)
from .sweep import Sweep

#: Segments that can carry a load (the body has one mass per limb segment kind, for
#: both legs, so a load on one leg cannot be represented).
LOAD_SEGMENTS = {"hat": "m_H", "pelvis": "m_p"}
TERRAIN_KEYS = ("kind", "slope", "amplitude", "wavelength", "x0", "seed", "height")


# -- the experiment as data ------------------------------------------------------------

@dataclass(frozen=True)
class Push:
    """A force pulse (a :class:`taga_mj.sim.schedule.Pulse`: force (F_x, F_y) [N] and
    clockwise torque [N m] on a segment, its times counted from the push's start: t_on 0,
    t_off its length) at time ``at`` or at ``phase`` percent of the cycle after the first
    right heel strike at or after ``after``."""

    pulse: Pulse
    at: float | None = None
    phase: float | None = None
    after: float = 0.0

    def applied(self, t: float) -> Pulse:
        """The pulse of the push started at time ``t``."""
        return dataclasses.replace(self.pulse, t_on=t + self.pulse.t_on,
                                   t_off=t + self.pulse.t_off)


@dataclass(frozen=True)
class Load:
    """``mass`` [kg] added at the centre of mass of ``segment`` from time ``t`` on."""

    segment: str
    mass: float
    t: float


@dataclass(frozen=True)
class Experiment:
    """Everything an experiment file says (see the module docstring)."""

    name: str
    duration: float
    config: str = "default"
    description: str = ""
    sets: dict[str, Any] = field(default_factory=dict)
    start: str = "list_K"
    settle: float = 20.0
    start_run: str | None = None
    cog_ahead: float = 0.0                      # [m], a standing start's lean
    rest: bool = False                          # a standing start at the loop's rest
    scheme: Scheme = Scheme()
    pushes: tuple[Push, ...] = ()
    loads: tuple[Load, ...] = ()
    terrain: dict[str, Any] = field(default_factory=dict)
    u0: tuple[tuple[float, float], ...] = ()
    periodic: tuple[PeriodicInput, ...] = ()
    changes: tuple[ParameterChange, ...] = ()
    inputs: tuple[PeriodicInput, ...] = ()      # constant: frequency 0, phase pi/2
    sweep: dict[str, Any] | None = None
    measure: str | None = None
    stop_at: float | None = None

    def configuration(self, terrain: bool = True, rest: bool = True) -> Config:
        """The configuration: ``config``, then ``sets``, then (with ``terrain``) the
        terrain, then the scheme's switching, rk and step; the unperturbed run walks on the
        configuration's own ground. A standing start's set angles are its posture's,
        lowered to the loop's rest with ``start.rest`` (a root-find of 40 s settles;
        ``rest=False`` leaves it out, for checking a file)."""
        cfg = load_config(self.config, default="default")
        if self.sets:
            cfg = apply_overrides(cfg, self.sets, source=f"experiment {self.name}: [set]")
        if self.terrain and terrain:
            over = {f"ground.{'terrain' if k == 'kind' else k}": v for k, v in self.terrain.items()}
            cfg = apply_overrides(cfg, over, source=f"experiment {self.name}: [terrain]")
        if self.start == "standing":           # the posture term's set angles: the posture's
            base = cfg
            cfg = standing_config(cfg, standing_posture(cfg, self.cog_ahead)[0],
                                  cfg.oscillator.u0)
            if self.rest and rest:             # ... lowered to the loop's rest over the feet
                cfg = offset_set_angle(cfg, rest_offset(base, self.scheme, self.cog_ahead,
                                                        self.settle))
        return self.scheme.configure(cfg)

    def terrain_reached(self, t: np.ndarray, q: np.ndarray) -> float:
        """The first of the record times ``t`` at which the leading toe (the feet's
        centres of mass ``q`` and 0.2 m) is at the terrain's x0, inf when none is; of a
        run's records chunk by chunk, the first chunk's that is finite."""
        x_toe = np.max(q[:, B.X][:, [B.FOOT_R, B.FOOT_L]], axis=1) + 0.2
        reach = np.flatnonzero(x_toe >= self.terrain.get("x0", 0.0))
        return float(t[reach[0]]) if len(reach) else math.inf

    @property
    def perturbed(self) -> bool:
        return bool(self.pushes or self.loads or self.u0 or self.periodic or self.terrain
                    or self.changes or self.inputs)

    def first_perturbation(self, push_times: list[float], base=None, *,
                           reached: float | None = None) -> float | None:
        """The time of the first perturbation (pushes at their resolved times; the
        terrain when the unperturbed run ``base`` (its records) reaches it: at
        ``reached`` where given, :meth:`terrain_reached` of its records otherwise)."""
        ts = list(push_times) + [ld.t for ld in self.loads]
        if self.terrain and reached is None and base is not None:
            reached = self.terrain_reached(base.t, base.q)
        if self.terrain and reached is not None:
            ts.append(reached)
        ts += [p.t_on for p in self.periodic + self.inputs] + [c.t for c in self.changes]
        if self.u0:
            u = np.asarray(self.u0)
            changed = np.flatnonzero(np.abs(np.diff(u[:, 1])) > 0)
            if len(changed):
                ts.append(float(u[changed[0], 0]))
        return min(ts) if ts else None


# -- reading a file ------------------------------------------------------------------------

_TOP = {"name": str, "description": str, "config": str, "duration": float, "measure": str,
        "stop_at": float,
        "set": dict,
        "start": dict, "engine": dict, "push": list, "load": list, "terrain": dict, "u0": dict,
        "periodic": list, "input": list, "change": list, "sweep": dict}
_START = {"from": str, "settle": float, "run": str, "cog_ahead": float, "rest": bool}
#: The largest lean of a standing start [m] (|start.cog_ahead|): the feet are 0.2 m long.
MAX_COG_AHEAD = 0.05
_CHANGE = {"key": str, "value": float, "t": float}
_INPUT = {"neurons": list, "amplitude": float, "t_on": float, "t_off": float}
_PUSH = {"segment": str, "impulse": list, "force": list, "length": float, "torque": float,
         "at": float, "phase": float, "after": float}
_LOAD = {"segment": str, "mass": float, "t": float}
_TERRAIN = {"kind": str, "slope": float, "amplitude": float, "wavelength": float, "x0": float,
            "seed": float, "height": float}
_U0 = {"course": list}
_PERIODIC = {"neurons": list, "amplitude": float, "period": float, "frequency": float,
             "phase": float, "t_on": float, "t_off": float}
_STARTS = ("list_K", "limit_cycle", "run", "standing")
#: The measures an experiment file can ask for (``measure``), by the module that makes
#: them: a start from quiet standing, a stop from walking.
MEASURES = ("initiation", "stop", "initiation+stop")


def _choices() -> dict[str, tuple[str, ...]]:
    """The allowed values of the choice keys: the starts (the [engine] table's are the
    Scheme's, :meth:`taga_mj.sim.engines.factory.Scheme.from_dict`)."""
    return {"start.from": _STARTS}


def _check_table(where: str, table: dict, schema: dict[str, type]) -> dict:
    """Every key of ``table`` known and of its type (ints count as floats)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table, got {type(table).__name__} {table!r}")
    for k, v in table.items():
        if k not in schema:
            raise ConfigError(f"{where}: unknown key {k!r}; allowed: {', '.join(schema)}")
        want = schema[k]
        ok = (isinstance(v, (int, float)) and not isinstance(v, bool)) if want is float else (
            isinstance(v, want))
        if not ok:
            raise ConfigError(f"{where}.{k}: expected {want.__name__}, got "
                              f"{type(v).__name__} {v!r}")
        if want is float and not math.isfinite(float(v)) and k != "t_off":
            raise ConfigError(f"{where}.{k}: {v} is not finite")
        choice = _choices().get(f"{where.split('.')[-1]}.{k}")
        if choice and v not in choice:
            raise ConfigError(f"{where}.{k}: {v!r} is not allowed; choose one of "
                              f"{', '.join(choice)}")
    return table


def _rows(data: dict, key: str, schema: dict[str, type],
          required: tuple[str, ...] = ()) -> list[tuple[str, dict]]:
    """(where, row) of each ``[[key]]`` row of ``data``, checked against ``schema``, with
    the ``required`` keys present."""
    out = []
    for i, row in enumerate(data.get(key, [])):
        where = f"{key}[{i + 1}]"
        _check_table(where, row, schema)
        for k in required:
            if k not in row:
                raise ConfigError(f"{where}: missing key {k!r}")
        out.append((where, row))
    return out


def _neurons(where: str, names: list) -> tuple[str, ...]:
    """The neurons a row names (eq. 8, :data:`NEURONS`), at least one, each known."""
    bad = [n for n in names if n not in NEURONS]
    if not names or bad:
        raise ConfigError(f"{where}.neurons: {bad or names!r}; choose from {', '.join(NEURONS)}")
    return tuple(names)


def _pair(where: str, v: list) -> tuple[float, float]:
    if len(v) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                              and math.isfinite(x) for x in v):
        raise ConfigError(f"{where}: expected two finite numbers [x, y], got {v!r}")
    return float(v[0]), float(v[1])


def _positive(where: str, v: float) -> float:
    if not v > 0:
        raise ConfigError(f"{where}: {v:g} must be > 0")
    return float(v)


def from_dict(data: dict, source: str = "experiment") -> Experiment:
    """An :class:`Experiment` from the parsed TOML of an experiment file; every key is
    checked (ConfigError naming it) and the configuration is built once, so a bad
    ``[set]`` value or terrain is refused here too."""
    _check_table(source, data, _TOP)
    for k in ("name", "duration"):
        if k not in data:
            raise ConfigError(f"{source}: missing key {k!r}")
    duration = _positive(f"{source}: duration", data["duration"])
    if data.get("measure", MEASURES[0]) not in MEASURES:
        raise ConfigError(f"{source}: measure = {data['measure']!r}; allowed: "
                          f"{', '.join(MEASURES)}")
    start = _check_table("start", data.get("start", {}), _START)
    scheme = Scheme.from_dict(data.get("engine", {}), "engine")
    pushes = []
    for where, p in _rows(data, "push", _PUSH):
        length = _positive(f"{where}.length", p.get("length", 0.1))
        if ("impulse" in p) == ("force" in p):
            raise ConfigError(f"{where}: give exactly one of impulse [N s] or force [N]")
        segment = p.get("segment")
        if "impulse" in p:
            pulse = impulse_pulse(segment, 0.0, _pair(f"{where}.impulse", p["impulse"]), length)
        else:
            pulse = Pulse(segment, 0.0, length, *_pair(f"{where}.force", p["force"]))
        pulse = dataclasses.replace(pulse, torque=float(p.get("torque", 0.0)))
        try:
            compile_schedule(Schedule(pulses=(pulse,)))       # the pulse's own checks
        except ConfigError as e:
            raise ConfigError(f"{where}: {str(e).removeprefix('pulse 1: ')}") from None
        if ("at" in p) == ("phase" in p):
            raise ConfigError(f"{where}: give exactly one of at [s] or phase [% of the cycle]")
        if "phase" in p and not 0.0 <= p["phase"] < 100.0:
            raise ConfigError(f"{where}.phase: {p['phase']:g} must be in [0, 100) percent")
        t = p.get("at", p.get("after", 0.0))
        if not 0.0 <= t < duration:
            raise ConfigError(f"{where}: time {t:g} s must be within the duration [0, "
                              f"{duration:g}) s")
        pushes.append(Push(pulse, None if "at" not in p else float(p["at"]),
                           None if "phase" not in p else float(p["phase"]),
                           float(p.get("after", 0.0))))
    loads = []
    for where, ld in _rows(data, "load", _LOAD):
        if ld.get("segment") not in LOAD_SEGMENTS:
            raise ConfigError(f"{where}.segment: {ld.get('segment')!r}; a load can be carried "
                              f"by {', '.join(LOAD_SEGMENTS)}")
        for k in ("mass", "t"):
            if k not in ld:
                raise ConfigError(f"{where}: missing key {k!r}")
        mass = _positive(f"{where}.mass", ld["mass"])
        if not 0.0 < ld["t"] < duration:
            raise ConfigError(f"{where}.t: {ld['t']:g} s must be within (0, {duration:g}) s")
        loads.append(Load(ld["segment"], mass, float(ld["t"])))
    terrain = _check_table("terrain", data.get("terrain", {}), _TERRAIN)
    u0 = ()
    if "u0" in data:
        _check_table("u0", data["u0"], _U0)
        rows = data["u0"].get("course", [])
        u0 = tuple(_pair(f"u0.course[{i + 1}]", r) for i, r in enumerate(rows))
        if any(b[0] <= a[0] for a, b in zip(u0, u0[1:])):
            raise ConfigError("u0.course: times must increase strictly")
    if "sweep" in data:         # checked as the sweep runner reads it, before anything runs
        Sweep.from_spec(data["sweep"], base=load_config(data.get("config", "default"),
                                                        default="default"))
    periodic = []
    for where, p in _rows(data, "periodic", _PERIODIC):
        neurons = _neurons(where, p.get("neurons", []))
        if ("period" in p) == ("frequency" in p):
            raise ConfigError(f"{where}: give exactly one of period [s] or frequency [Hz]")
        period = (_positive(f"{where}.period", p["period"]) if "period" in p else
                  1.0 / _positive(f"{where}.frequency", p["frequency"]))
        periodic.append(PeriodicInput(neurons, float(p.get("amplitude", 0.0)),
                                      1.0 / period, float(p.get("phase", 0.0)),
                                      float(p.get("t_on", 0.0)), float(p.get("t_off", math.inf))))
    inputs = []
    for where, p in _rows(data, "input", _INPUT, tuple(_INPUT)):
        neurons = _neurons(where, p["neurons"])
        if not 0.0 <= p["t_on"] < p["t_off"]:
            raise ConfigError(f"{where}: t_on ({p['t_on']:g}) must be >= 0 and before t_off "
                              f"({p['t_off']:g})")
        # a constant: amplitude sin(2 pi 0 t + pi/2) over [t_on, t_off)
        inputs.append(PeriodicInput(neurons, float(p["amplitude"]), 0.0, math.pi / 2,
                                    float(p["t_on"]), float(p["t_off"])))
    changes = []
    for where, c in _rows(data, "change", _CHANGE, tuple(_CHANGE)):
        if not 0.0 <= c["t"] < duration:
            raise ConfigError(f"{where}.t: {c['t']:g} s must be within [0, {duration:g}) s")
        change = ParameterChange(float(c["t"]), c["key"], float(c["value"]))
        try:
            compile_schedule(Schedule(changes=(change,)))      # the key and value's checks
        except ConfigError as e:
            raise ConfigError(f"{where}: {e}") from None
        changes.append(change)
    exp = Experiment(
        name=data["name"], duration=duration, config=data.get("config", "default"),
        description=data.get("description", ""), sets=dict(data.get("set", {})),
        start=start.get("from", "list_K"),
        settle=_positive("start.settle", start.get("settle", 20.0)),
        start_run=_start_run(start), cog_ahead=_cog_ahead(start), rest=_rest(start),
        scheme=scheme, pushes=tuple(pushes), loads=tuple(loads), terrain=dict(terrain), u0=u0,
        periodic=tuple(periodic), changes=tuple(changes), inputs=tuple(inputs),
        sweep=data.get("sweep"), measure=data.get("measure"),
        stop_at=None if "stop_at" not in data else float(data["stop_at"]))
    if exp.measure and "initiation" in exp.measure and exp.start != "standing":
        raise ConfigError(f'{source}: measure = "{exp.measure}" needs start.from = "standing"')
    if exp.stop_at is not None and not (exp.measure and "stop" in exp.measure
                                        and 0.0 <= exp.stop_at < duration):
        raise ConfigError(f"{source}: stop_at = {exp.stop_at:g} s needs a measure with a stop "
                          f"and a time within the duration [0, {duration:g}) s")
    exp.configuration(rest=False)               # refuses a bad [set] or [terrain] now
    return exp


def _cog_ahead(start: dict) -> float:
    """``start.cog_ahead``: a standing start's lean [m] (``from = "standing"`` only)."""
    if "cog_ahead" not in start:
        return 0.0
    if start.get("from") != "standing":
        raise ConfigError('start.cog_ahead: given without from = "standing"')
    v = float(start["cog_ahead"])
    if not abs(v) <= MAX_COG_AHEAD:
        raise ConfigError(f"start.cog_ahead: {v:g} m must be within +-{MAX_COG_AHEAD:g} m")
    return v


def _rest(start: dict) -> bool:
    """``start.rest``: a standing start at the closed loop's rest (``from = "standing"``)."""
    if "rest" not in start:
        return False
    if start.get("from") != "standing":
        raise ConfigError('start.rest: given without from = "standing"')
    return bool(start["rest"])


def _start_run(start: dict) -> str | None:
    """``start.run``: a run folder whose ``state.npz`` is the start (``from = "run"``)."""
    if start.get("from") != "run":
        if "run" in start:
            raise ConfigError('start.run: given without from = "run"')
        return None
    if "run" not in start:
        raise ConfigError('start: from = "run" needs run = "DIR" (a folder written by '
                          "taga-mj walk or experiment)")
    if not (Path(start["run"]) / "state.npz").is_file():
        raise ConfigError(f"start.run: {start['run']} has no state.npz")
    return start["run"]


def shipped() -> tuple[str, ...]:
    """Names of the experiments shipped in ``taga_mj/config/experiments/``."""
    d = resources.files("taga_mj.config") / "experiments"
    return tuple(sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml")))


def load(name_or_path: str) -> Experiment:
    """An experiment from a shipped name or a TOML file."""
    data, src = read_toml(name_or_path, "experiments", "experiment", shipped)
    return from_dict(data, source=src)


# -- running -------------------------------------------------------------------------------

@dataclass
class ExperimentResult:
    """The runs of an experiment and its summary; ``written``: the files of a run given
    a folder (``run(exp, out=...)``), whose results then hold no records (they went to
    the files as the runs went)."""

    experiment: Experiment
    baseline: Any            # SimResult without perturbations
    perturbed: Any           # SimResult with them (None when there are none)
    summary: dict[str, Any]
    written: tuple[Path, ...] = ()


def _engine(exp: Experiment, cfg: Config):
    return exp.scheme.make_engine(cfg)


def start_state(exp: Experiment, controller, say=None):
    """The start: None (list K), the end state of a named run (``start.run``), or the end
    state of ``settle`` s walked from list K by the experiment's base configuration
    ``config`` (without its ``[set]`` values, a sweep's values and its terrain, which
    apply from the start on, as a change made on the limit cycle; a terrain's x0 is in
    world metres, and the settled walker starts about 1.1 m/s x settle along). The clock
    of a given start is set to 0."""
    if exp.start == "list_K":
        return None
    if exp.start == "run":
        st = read_state(Path(exp.start_run) / "state.npz", controller.n_state, "start.run")
    elif exp.start == "standing":
        if say:
            say(f"standing: the standing start, then {exp.settle:g} s of standing")
        st = _stood(exp.configuration(terrain=False), exp.settle, exp.scheme,
                    exp.cog_ahead).copy()
    else:
        if say:
            say(f"settling: {exp.settle:g} s from list K to the limit cycle")
        base = exp.scheme.configure(load_config(exp.config, default="default"))
        st = _settled(base, exp.settle, exp.scheme, exp.config).copy()
    st.t, st.n_steps = 0.0, 0
    return st


@functools.lru_cache(maxsize=8)
def _stood(cfg: Config, settle: float, scheme: Scheme, cog_ahead: float = 0.0):
    """The standing start of :func:`start_state` (:func:`taga_mj.studies.standing.
    quiet_standing_state` of ``cfg``), then ``settle`` s of standing without the
    experiment's schedule; ConfigError (the start the file asks for cannot be made) when
    it falls. Callers copy it."""
    q, qd = standing_posture(cfg, cog_ahead)
    eng, ctl = scheme.make_engine(cfg), NeuralController(cfg)
    st, _ = quiet_standing_state(cfg, eng, ctl, q, qd)
    res = simulate(eng, ctl, settle, state=st)
    if not res.success:
        raise ConfigError(f'start.from = "standing": the configuration does not stand '
                          f"{settle:g} s (start.settle) from its standing start ("
                          f"{', '.join(f'{k} {v}' for k, v in scheme.as_dict().items())}): "
                          f"{res.message} (give it a posture term, posture.k_ankle; "
                          "taga-mj experiment standing measures which stand)")
    return res.final


@functools.lru_cache(maxsize=8)
def _settled(base: Config, settle: float, scheme: Scheme, name: str):
    """The limit-cycle start of :func:`start_state`, walked once per process for each
    (configuration, settle, scheme): the walk is deterministic, so the points of a sweep
    or a curve that share it (each a whole experiment) do not walk it again. Callers
    copy it. ``name`` only labels the error of a configuration that falls."""
    return settled_state(scheme.make_engine(base), NeuralController(base), settle,
                         f"configuration {name!r}")


def push_times(exp: Experiment, strikes: np.ndarray, period: float) -> list[float]:
    """The start time of each push: ``at``, or ``phase`` percent of ``period`` after the
    first right heel strike at or after ``after`` (on the unperturbed run)."""
    out = []
    for i, p in enumerate(exp.pushes):
        if p.at is not None:
            out.append(p.at)
            continue
        later = strikes[strikes >= p.after]
        if not len(later) or not math.isfinite(period):
            raise RuntimeError(f"push[{i + 1}]: no right heel strike after {p.after:g} s on the "
                               "unperturbed run to time its phase from")
        out.append(float(later[0] + p.phase / 100.0 * period))
    return out


def schedule_of(exp: Experiment, times: list[float]):
    pulses = tuple(p.applied(t) for p, t in zip(exp.pushes, times))
    return Schedule(pulses=pulses, u0=exp.u0, periodic=exp.periodic + exp.inputs,
                    changes=exp.changes)


def _applied_push(push: Push, t: float) -> dict[str, Any]:
    """The summary's record of ``push`` started at ``t``."""
    pulse, on = push.pulse, push.applied(t)
    return {"segment": pulse.segment, "t_on": on.t_on, "t_off": on.t_off,
            "force_N": [pulse.fx, pulse.fy], "impulse_Ns": list(pulse.impulse),
            "torque_Nm": pulse.torque, "phase_pct": push.phase}


def loaded_config(cfg: Config, loads: tuple[Load, ...]) -> Config:
    """``cfg`` with each load's mass added to its segment (at its centre of mass)."""
    body = cfg.body
    add: dict[str, float] = {}
    for ld in loads:
        key = LOAD_SEGMENTS[ld.segment]
        add[key] = add.get(key, getattr(body, key)) + ld.mass
    return dataclasses.replace(cfg, body=dataclasses.replace(body, **add))


#: What a measure (``measure``: studies/initiation.py, studies/stopping.py) reads of the
#: perturbed run's records beside its events: kept in memory where the run goes to disk.
MEASURED = ("t", "q", "qd")
MEASURED_EXTRA = ("cog", "cop")


@dataclass(frozen=True)
class Ran:
    """What the summary reads of one run: the result (``res``; without records where
    they went to disk as it went), its gait metrics (:func:`run_metrics`), its right
    heel strikes, the record time its leading toe reached the terrain's x0 (None
    without a terrain; :meth:`Experiment.terrain_reached`), and what a measure reads
    (the run, or its records of :data:`MEASURED`; None when nothing is measured)."""

    res: Any
    metrics: dict[str, Any]
    strikes: np.ndarray
    reached: float | None
    measured: Any = None


class _InMemory:
    """A run kept whole (:func:`run` without a folder): the records are the result's."""

    sink = None

    def seam(self) -> None:
        """The next part continues the run (:func:`concatenate` drops the repeated record)."""

    def join(self, parts: list) -> Any:
        return concatenate(parts)

    def done(self, exp: Experiment, res, cfg: Config, measure: bool) -> Ran:
        return Ran(res, run_metrics(res), right_heel_strikes(res),
                   exp.terrain_reached(res.t, res.q) if exp.terrain else None,
                   res if measure else None)


class _Streamed:
    """A run written to its folder as it goes (the sink of :func:`simulate`, as
    ``taga-mj walk`` writes one, :class:`taga_mj.analysis.run.RunWriter`): each chunk's
    records to disk, the record repeated where a part continues the run (a load's seam)
    dropped as :func:`concatenate` drops it, the terrain watched as the records go; the
    summary then reads the writer's gait metrics and span, and a measure the records of
    :data:`MEASURED` read back. The files appear when the enclosing block ends."""

    def __init__(self, writer: stored_run.RunWriter, exp: Experiment):
        self.writer, self.exp = writer, exp
        self.first_t: float | None = None
        self.last_t: float | None = None
        self.reached = math.inf if exp.terrain else None
        self._seam = False

    def seam(self) -> None:
        self._seam = True

    def sink(self, arrays: dict[str, np.ndarray]) -> None:
        t = arrays["t"]
        if self._seam:
            self._seam = False
            if self.last_t is not None and abs(t[0] - self.last_t) < 1e-12:
                arrays = {k: v[1:] for k, v in arrays.items()}
                t = arrays["t"]
        if not len(t):
            return
        if self.first_t is None:
            self.first_t = t[0]
        if self.reached == math.inf:
            self.reached = self.exp.terrain_reached(t, arrays["q"])
        self.last_t = t[-1]
        self.writer(arrays)

    def join(self, parts: list) -> Any:
        """:func:`concatenate` of parts whose records came here (they hold none)."""
        return concatenate(parts, t0=self.first_t)

    def done(self, exp: Experiment, res, cfg: Config, measure: bool) -> Ran:
        w = self.writer
        measured = None
        if measure:        # what the measures read, as initiation.as_result gives it
            measured = SimpleNamespace(
                **{k: w.read(k) for k in MEASURED}, extra={k: w.read(k) for k in MEASURED_EXTRA},
                dt=res.dt, contact_initial=res.contact_initial,
                contact_events=res.contact_events, status=res.status, success=res.success,
                t_fall=res.t_fall)
        w.finish(res, cfg, controller="neural", experiment=exp.name)   # the scheme: res.scheme
        return Ran(res, w.gait, heel_strikes(*w.span, res.dt, res.contact_initial,
                                             res.contact_events), self.reached, measured)


def _simulate_with_loads(exp, cfg, controller_of, state, schedule, say, arm):
    """The perturbed run, split at each load's time into runs of the body as loaded so
    far, each continuing the one before (``arm``: kept or streamed)."""
    times = sorted({ld.t for ld in exp.loads})
    edges = [0.0] + times + [exp.duration]
    parts, st = [], state
    for k in range(len(edges) - 1):
        c = loaded_config(cfg, tuple(ld for ld in exp.loads if ld.t <= edges[k]))
        ctrl = controller_of(c)
        if k:
            arm.seam()
        res = simulate(_engine(exp, c), ctrl, edges[k + 1] - edges[k], state=st,
                       record_dt=cfg.sim.record_dt, schedule=schedule, progress=say or False,
                       sink=arm.sink)
        parts.append(res)
        if not res.success:
            break
        st = res.final
    return parts[0] if len(parts) == 1 else arm.join(parts)


def check_size(exp: Experiment, out: str | Path, n_c: int, record_dt: float) -> None:
    """Refuse up front (ConfigError naming the sizes) an experiment whose runs, written
    to ``out`` as they go, would not fit on its disk, or (a ``measure``) whose perturbed
    run's records would not fit in memory: a measure reads some of them whole (at most
    all of them, the bound checked)."""
    runs = 2 if exp.perturbed else 1
    try:
        check_record_size(runs * exp.duration, record_dt, n_c, memory=False, disk=out,
                          what="duration")
        if exp.measure:
            check_record_size(exp.duration, record_dt, n_c, what="duration")
    except ConfigError as e:
        raise ConfigError(f"experiment {exp.name} ({runs} run{'s' * (runs > 1)} of "
                          f"{exp.duration:g} s): {e}") from None


def run(exp: Experiment, *, progress: bool = False,
        out: str | Path | None = None) -> ExperimentResult:
    """Run ``exp``: the unperturbed run, then the perturbed one from the same start.

    Without ``out`` the runs are kept whole (the result's SimResults hold their
    records). With ``out`` (a folder) they are written as they go, in memory that does
    not grow with the duration, as :func:`write` would write them: the perturbed run
    (or the unperturbed one, when there is nothing to perturb) in ``out``, the
    unperturbed one in ``out/unperturbed``, and ``out/experiment.json``; the files
    appear together when the runs are done (an exception, a Ctrl-C, leaves none of
    them, nor a folder made for them), the summary computed from what was kept as the
    records went. The result's runs then hold no records; ``written`` names the files."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else None
    cfg, flat = exp.configuration(), exp.configuration(terrain=False)
    ctrl = NeuralController(flat)
    if out is not None:
        out = Path(out)
        check_size(exp, out, ctrl.n_state, cfg.sim.record_dt)
    state = start_state(exp, ctrl, say)
    with ExitStack() as stack:
        if out is None:
            base_arm = pert_arm = _InMemory()
        else:                    # the main folder's files (experiment.json too) appear last
            main = stack.enter_context(output_dir(out, what="out"))
            pert_arm = (_Streamed(stack.enter_context(stored_run.RunWriter(main)), exp)
                        if exp.perturbed else None)
            base_dir = main / "unperturbed" if exp.perturbed else main
            stack.enter_context(output_dir(base_dir, what="out"))
            base_arm = _Streamed(stack.enter_context(stored_run.RunWriter(base_dir)), exp)
        if say:
            say(f"experiment {exp.name}: unperturbed run, {exp.duration:g} s")
        res0 = simulate(_engine(exp, flat), ctrl, exp.duration, state=state,
                        record_dt=cfg.sim.record_dt, progress=say or False, sink=base_arm.sink)
        base = base_arm.done(exp, res0, cfg, False)
        times = push_times(exp, base.strikes, _period_before(base.strikes, math.inf))
        pert = None
        if exp.perturbed:
            if say:
                say(f"experiment {exp.name}: perturbed run")
            res1 = _simulate_with_loads(exp, cfg, NeuralController, state,
                                        schedule_of(exp, times), say, pert_arm)
            pert = pert_arm.done(exp, res1, cfg, exp.measure is not None)
        summary = summarise(exp, base, pert, times)
        written: tuple[Path, ...] = ()
        if out is not None:
            main_arm = pert_arm if exp.perturbed else base_arm
            save_json(main_arm.writer.folder / "experiment.json", _json_safe(summary))
            written = _files(out, exp.perturbed)
    return ExperimentResult(exp, base.res, None if pert is None else pert.res, summary,
                            written)


def _files(out: Path, perturbed: bool) -> tuple[Path, ...]:
    """The files of an experiment written to ``out`` (:func:`write`, :func:`run`)."""
    runs = [out] + ([out / "unperturbed"] if perturbed else [])
    return (*(d / f for d in runs for f in stored_run.RUN_FILES), out / "experiment.json")


def _period_before(strikes: np.ndarray, t: float, n: int = 5) -> float:
    """Mean of the last ``n`` complete cycle periods that end before ``t``."""
    return cycle_period(strikes[strikes <= t], n)


def summarise(exp: Experiment, base: Ran, pert: Ran | None,
              times: list[float]) -> dict[str, Any]:
    """What was applied; whether and when the gait recovered (see the module docstring),
    from what was kept of each run (:class:`Ran`)."""
    m0, s0 = base.metrics, base.strikes
    out: dict[str, Any] = {
        "experiment": exp.name, "description": exp.description, "config": exp.config,
        "set": exp.sets, "start": exp.start, "duration_s": exp.duration,
        "engine": exp.scheme.as_dict(),
        "applied": {
            "pushes": [_applied_push(p, t) for p, t in zip(exp.pushes, times)],
            "loads": [dataclasses.asdict(ld) for ld in exp.loads],
            "terrain": exp.terrain, "u0": [list(r) for r in exp.u0],
            "periodic": [{**dataclasses.asdict(p), "neurons": list(p.neurons),
                          "period_s": 1.0 / p.frequency} for p in exp.periodic],
            "inputs": [{"neurons": list(p.neurons), "amplitude": p.amplitude, "t_on": p.t_on,
                        "t_off": p.t_off} for p in exp.inputs],
            "changes": [dataclasses.asdict(c) for c in exp.changes]},
        "unperturbed": {"status": m0["status"], "message": base.res.message,
                        "t_fall": base.res.t_fall, "speed_mps": m0.get("speed_mps"),
                        "cycle_period_s": m0.get("cycle_period_s"),
                        "cycle_period_cv": m0.get("cycle_period_cv"),
                        "stride_length_m": m0.get("stride_length_m")},
    }
    if pert is None:
        return out
    m1, res = pert.metrics, pert.res
    t_p = exp.first_perturbation(times, reached=base.reached)
    t_from = 0.0 if t_p is None else t_p      # nothing changes (a u0 course held constant)
    ref = _period_before(s0, math.inf)
    s1 = pert.strikes
    periods = np.diff(s1)
    k_rec = recovery(s1[:-1], periods, t_from, ref) if res.success else None
    final = float(np.mean(periods[-5:])) if len(periods) >= 5 and res.success else math.nan
    k_set = recovery(s1[:-1], periods, t_from, final) if res.success else None
    after = periods[s1[:-1] >= t_from]
    out["perturbed"] = {
        "status": m1["status"], "message": res.message, "t_fall": res.t_fall,
        "first_perturbation_s": t_p,
        "reference_period_s": ref,
        "recovered": k_rec is not None, "strides_to_recover": k_rec,
        "settled": k_set is not None, "strides_to_settle": k_set,
        "final_period_s": final,
        "final_period_change": (final - ref) / ref if math.isfinite(final) else None,
        "final_speed_mps": m1.get("late_speed_mps"),
        "speed_mps": m1.get("speed_mps"), "cycle_period_s": m1.get("cycle_period_s"),
        "cycle_period_cv": m1.get("cycle_period_cv"),
        "stride_length_m": m1.get("stride_length_m"),
        "cycle_periods_after_s": [float(x) for x in after],
    }
    if exp.measure in ("initiation", "initiation+stop"):   # studies/initiation.py
        out["initiation"] = initiation.measure(
            pert.measured,
            initiation.steady_period(exp.config, exp.scheme, exp.configuration().sim.dt),
            until=math.inf if exp.stop_at is None else exp.stop_at)
    if exp.measure in ("stop", "initiation+stop"):         # studies/stopping.py
        out["stop"] = stopping.measure(pert.measured,
                                       t_from if exp.stop_at is None else exp.stop_at)
    if exp.periodic:        # entrainment: the step cycle locked to the input's period
        T_in = 1.0 / exp.periodic[0].frequency
        out["perturbed"]["input_period_s"] = T_in
        out["perturbed"]["locked"] = bool(
            res.success and recovery(s1[:-1], periods, t_from, T_in) is not None)
    return out


def write(result: ExperimentResult, out: str | Path) -> list[Path]:
    """The usual run outputs of the perturbed run (or the unperturbed one, when there is
    nothing to perturb) in ``out``, the unperturbed run in ``out/unperturbed``, and
    ``out/experiment.json``, of an experiment run in memory (``run(exp, out=DIR)``
    writes them as the runs go)."""
    if result.written:
        raise ValueError(f"experiment {result.experiment.name}: its runs were written as "
                         f"they went ({result.written[-1].parent}); they hold no records")
    out = Path(out)
    main = result.perturbed if result.perturbed is not None else result.baseline
    write_run(main, result.experiment, out)
    if result.perturbed is not None:
        write_run(result.baseline, result.experiment, out / "unperturbed")
    save_json(out / "experiment.json", _json_safe(result.summary))
    return list(_files(out, result.perturbed is not None))


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_run(res, exp: Experiment, out: Path) -> list[Path]:
    """metrics.json, trajectory.npz and state.npz of one run (as ``taga-mj walk``,
    :func:`taga_mj.analysis.run.write_run`)."""
    stored_run.write_run(out, res, exp.configuration(), controller="neural",
                         experiment=exp.name)          # the scheme: res.scheme
    return [Path(out) / f for f in stored_run.RUN_FILES]


# -- sweeps over an experiment ---------------------------------------------------------------

@dataclass(frozen=True)
class ExperimentTask:
    """One experiment run per sweep point (:mod:`taga_mj.studies.sweep`): the experiment
    ``source`` (a shipped name or a file) with the point's values added to its
    ``[set]``; returns the summary's scalars (unperturbed and perturbed status, cycle
    periods, recovered and after how many strides, settled, locked). Picklable; its
    fields are recorded in the sweep's ``sweep.json``."""

    source: str

    def experiment(self, params: dict[str, Any] | None = None) -> Experiment:
        exp = load(self.source)
        return dataclasses.replace(exp, sets={**exp.sets, **(params or {})})

    def check(self, points) -> None:
        for p in points:
            self.experiment(p.params).configuration()

    def __call__(self, point) -> dict[str, Any]:
        s = run(self.experiment(point.params)).summary
        out = {f"unperturbed_{k}": v for k, v in s["unperturbed"].items() if k != "message"}
        for k, v in s.get("perturbed", {}).items():
            if k not in ("message", "cycle_periods_after_s"):
                out[k] = v
        return _json_safe(out)


def run_sweep(exp: Experiment, source: str, out: str | Path, **kw) -> dict[str, Any]:
    """Run the experiment at every point of its ``[sweep]`` table
    (:func:`taga_mj.studies.sweep.run_sweep`; ``kw``: jobs, dask, resume, progress)."""
    if not exp.sweep:
        raise ConfigError(f"experiment {exp.name} has no [sweep] table")
    spec = sweep.Sweep.from_spec(exp.sweep, base=exp.configuration())
    return sweep.run_sweep(ExperimentTask(source), spec, out, **kw)
