"""The one factory from names to engines (:func:`make_engine`): the CLI, the analyses,
the studies and the tests build engines here; the rule for the default scheme
(:func:`default_mode`); and the one description of how a run is simulated
(:class:`Scheme`: engine, mode, integrator, contact, switching, Runge-Kutta method),
which every command, study and record uses."""

from __future__ import annotations

import dataclasses
from dataclasses import InitVar, dataclass
from typing import Any, Mapping

from ...config.params import RK_METHODS, STEPS, SWITCHING, Config
from ...errors import ConfigError
from .mujoco import CONTACT_MODELS, INTEGRATORS, MODES, MujocoEngine
from .reference import ReferenceEngine

#: (engine, mode, integrator) names the factory accepts.
ENGINES = ("mujoco", "reference")
#: The MuJoCo engine's default scheme: ``coupled``, one RK4 over body and controller with
#: every force (eq. 11, eq. 12, the muscle torques) evaluated at each stage. With located
#: switching (params.SimParams) it is the default because its walk/fall outcomes agree
#: at every step and its limit cycle is periodic to 3e-8 (docs/numerics.md,
#: "Does the outcome converge?"; docs/claims.md, the ranked claims table). On MuJoCo's own
#: contact too, it is the scheme whose outcome converges with the step (MuJoCo's
#: constraint solver at every stage; docs/contact.md). An integrator other than RK4 needs
#: MuJoCo's own step, ``native``.
DEFAULT_MODE = "coupled"


def default_mode(integrator: str = "rk4", contact: str = "paper",
                 engine: str = "mujoco") -> str:
    """The scheme when none is named: :data:`DEFAULT_MODE` on either contact, or ``native``
    where ``integrator`` needs mj_step, and for the reference engine (which has no modes;
    ``native`` is what its records say)."""
    if engine == "reference" or integrator != "rk4":
        return "native"
    return DEFAULT_MODE


def make_engine(cfg: Config, engine: str = "mujoco", *, mode: str | None = None,
                integrator: str = "rk4", contact: str = "paper", joints: str | None = None,
                **switches: bool):
    """The one factory: an engine from its names (the CLI, analysis, cross-validation
    and tests build engines here). ``mode`` None: :func:`default_mode`. ``switches``:
    gravity, ground, passive."""
    if mode is None:
        mode = default_mode(integrator, contact)
    if engine == "reference":
        if contact != "paper" or joints not in (None, "paper"):
            raise ValueError("the reference engine has the paper's contact only (eq. 11, "
                             "eq. 12)")
        return ReferenceEngine(cfg, **switches)
    if engine == "mujoco":
        return MujocoEngine(cfg, mode=mode, integrator=integrator, contact=contact,
                            joints=joints, **switches)
    raise ValueError(f"engine {engine!r}: choose one of {', '.join(ENGINES)}")


# -- the scheme: how a run is simulated ----------------------------------------------------

#: The keys of a :class:`Scheme`, as a TOML table or a JSON record gives them.
SCHEME_KEYS = ("engine", "mode", "integrator", "contact", "switching", "rk", "step")
#: The allowed values of each key (None: the key may be left out).
_CHOICES: dict[str, tuple[str, ...]] = {
    "engine": ENGINES, "mode": MODES, "integrator": tuple(INTEGRATORS),
    "contact": CONTACT_MODELS, "switching": SWITCHING, "rk": RK_METHODS, "step": STEPS}
_OPTIONAL = ("mode", "switching", "rk", "step")
#: The scheme's fields that are ``cfg.sim`` settings.
_SIM_FIELDS = ("switching", "rk", "step")


@dataclass(frozen=True)
class Scheme:
    """How a run is simulated: the one record that the command line (``--engine``,
    ``--mode``, ``--integrator``, ``--contact``, ``--switching``, ``--rk``), an
    experiment's ``[engine]`` table, a sweep's ``[task]``, the tuning, the analyses and
    the records of runs share.

    Fields:
      engine: ``"mujoco"`` or ``"reference"`` (the Newton-Euler engine of the Appendix).
      mode: the MuJoCo scheme, ``"coupled"`` or ``"native"``; None: :func:`default_mode`,
        resolved when the record is made (``dataclasses.replace`` keeps the resolved
        mode). The reference engine has no modes: its mode is ``"native"`` (what its
        records say).
      integrator: mj_step's integrator of the native mode, ``"rk4"`` or ``"implicitfast"``.
      contact: ``"paper"`` (eq. 11 and eq. 12 as applied forces) or ``"mujoco"`` (the
        MJCF's own soft contact, limits and damping).
      switching: ``sim.switching`` of the runs, ``"held"`` or ``"located"``; None: the
        configuration's.
      rk: ``sim.rk`` of the coupled and reference schemes, ``"classic"`` or ``"gill"``;
        None: the configuration's.
      step: ``sim.step``, ``"fixed"`` (the paper's) or ``"adaptive"`` (error-controlled,
        :mod:`taga_mj.sim.adaptive`); None: the configuration's.
      where: how a refusal names a field: ``""`` (``mode coupled``), a table's name and
        a dot (``"engine."``: ``engine.mode = 'coupled'``) or a command line's dashes
        (``"--"``: ``--mode coupled``). Not a field: not recorded or compared.

    A bad value or a combination that means nothing is refused here
    (:class:`~taga_mj.errors.ConfigError` naming the field and what is allowed); what
    depends on the configuration too (Gill's method or located switching on MuJoCo's own
    step, a terrain under MuJoCo's contact) is refused when the engine is built
    (:meth:`make_engine`).
    """

    engine: str = "mujoco"
    mode: str | None = None
    integrator: str = "rk4"
    contact: str = "paper"
    switching: str | None = None
    rk: str | None = None
    step: str | None = None
    where: InitVar[str] = ""

    def __post_init__(self, where: str) -> None:
        key = lambda f: f"{where}{f}"  # noqa: E731

        def say(f: str, v: Any = None) -> str:
            v = getattr(self, f) if v is None else v
            return f"{where}{f} = {v!r}" if where.endswith(".") else f"{where}{f} {v}"

        for f, choices in _CHOICES.items():
            v = getattr(self, f)
            if v is None and f in _OPTIONAL:
                continue
            if v not in choices:
                raise ConfigError(f"{key(f)}: {v!r} is not allowed; choose one of "
                                  f"{', '.join(choices)}")
        if self.engine == "reference":
            extra = [say(f) for f, ok in (("mode", (None, "native")), ("integrator", ("rk4",)),
                                          ("contact", ("paper",)))
                     if getattr(self, f) not in ok]
            if extra:
                raise ConfigError(f"{(' ' if where.endswith('--') else ', ').join(extra)}: "
                                  f"means nothing for {say('engine')} (the "
                                  "reference engine takes no mode, integrator or contact: it is "
                                  "RK4 over eq. 10-19 with the paper's contact)")
        if self.mode is None:
            object.__setattr__(self, "mode", default_mode(self.integrator, self.contact,
                                                          self.engine))
        if self.engine == "mujoco" and self.mode == "coupled":
            if self.integrator != "rk4":
                raise ConfigError(f"{say('integrator')}: means nothing for {say('mode')} (one "
                                  "RK4 over body and neurons)")

    # -- the configuration and the engine --------------------------------------------------

    def sets(self) -> tuple[str, ...]:
        """The ``group.name=value`` overrides the scheme implies (``sim.switching``,
        ``sim.rk``, ``sim.step``; none for what it leaves to the configuration), for
        :func:`taga_mj.config.load.load_config` after any others."""
        return tuple(f"sim.{f}={getattr(self, f)}" for f in _SIM_FIELDS
                     if getattr(self, f) is not None)

    def configure(self, cfg: Config) -> Config:
        """``cfg`` with the scheme's switching, Runge-Kutta method and step (``cfg`` itself
        when the scheme leaves them to it)."""
        changes = {f: getattr(self, f) for f in _SIM_FIELDS if getattr(self, f) is not None}
        if not changes:
            return cfg
        return cfg.with_sim(**changes)

    def make_engine(self, cfg: Config, **extra):
        """The engine of this scheme for ``cfg`` with the scheme's switching and
        Runge-Kutta method (:meth:`configure`; :func:`make_engine`, ``extra``: its
        ``joints`` and switches). (``engine`` is the field: the engine's name.)"""
        return make_engine(self.configure(cfg), self.engine, mode=self.mode,
                           integrator=self.integrator, contact=self.contact, **extra)

    # -- records -------------------------------------------------------------------------

    def as_dict(self) -> dict[str, str]:
        """The JSON record: engine, mode (resolved), integrator, contact, and switching and
        rk where the scheme sets them (left out: the configuration's)."""
        return {f: getattr(self, f) for f in SCHEME_KEYS if getattr(self, f) is not None}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "scheme") -> "Scheme":
        """A scheme from a table (an experiment's ``[engine]``, a sweep's ``[task]`` keys,
        :meth:`as_dict`'s record); an unknown key, a value that is not a string or not
        allowed is refused naming ``where.key``."""
        if not isinstance(d, Mapping):
            raise ConfigError(f"{where}: expected a table of {', '.join(SCHEME_KEYS)}, got "
                              f"{d!r}")
        for k, v in d.items():
            if k not in SCHEME_KEYS:
                raise ConfigError(f"{where}: unknown key {k!r}; allowed: {', '.join(SCHEME_KEYS)}")
            if not isinstance(v, str) and not (v is None and k in _OPTIONAL):
                raise ConfigError(f"{where}.{k}: expected str, got {type(v).__name__} {v!r}")
        return cls(**d, where=f"{where}.")

    def words(self) -> str:
        """A short description: ``MuJoCo coupled RK4``, ``MuJoCo native implicitfast,
        MuJoCo's contact``, ``reference engine, switches held, gill RK``."""
        if self.engine == "reference":
            out = "reference engine"
        else:
            integ = "RK4" if self.integrator == "rk4" else self.integrator
            out = f"MuJoCo {self.mode} {integ}" + (
                ", MuJoCo's contact" if self.contact == "mujoco" else "")
        if self.switching is not None:
            out += f", switches {self.switching}"
        if self.rk is not None:
            out += f", {self.rk} RK"
        if self.step is not None:
            out += f", {self.step} step"
        return out



def record_fields(obj) -> dict[str, Any]:
    """A dataclass's fields as a JSON record (:func:`dataclasses.asdict`), a
    :class:`Scheme` field by its own keys (:meth:`Scheme.as_dict`), as the table that
    gives them (a sweep's ``[task]``): a task's record (``sweep.json``, a search's
    settings) reads as it did before the scheme was one record. The fields the class
    names in ``RECORD_WHEN_SET`` are left out at their default value, so that a record
    made before such an option existed is still the task's (a resume reads it)."""
    d = dataclasses.asdict(obj)
    out: dict[str, Any] = {}
    when_set = getattr(type(obj), "RECORD_WHEN_SET", ())
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if f.name in when_set and v == f.default:
            continue            # an option recorded only when set (records without it read)
        out.update(v.as_dict() if isinstance(v, Scheme) else {f.name: d[f.name]})
    return out
