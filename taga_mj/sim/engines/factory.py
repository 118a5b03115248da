"""The one factory from names to engines (:func:`make_engine`): the CLI, the analyses,
the studies and the tests build engines here, and the rule for the default scheme
(:func:`default_mode`)."""

from __future__ import annotations

from ...config.params import Config
from .mujoco import MujocoEngine
from .reference import ReferenceEngine

#: (engine, mode, integrator) names the factory accepts.
ENGINES = ("mujoco", "reference")
#: The MuJoCo engine's default scheme: ``coupled``, one RK4 over body and controller with
#: every force (eq. 11, eq. 12, the muscle torques) evaluated at each stage. With located
#: switching (params.SimParams) it is the default because its walk/fall outcomes agree
#: at every step and its limit cycle is periodic to 3e-8 (issue 17; README, "Does the
#: outcome converge?", the ranked claims table). Options that need MuJoCo's own step
#: (an integrator other than RK4, MuJoCo's own contact) take ``native``.
DEFAULT_MODE = "coupled"


def default_mode(integrator: str = "rk4", contact: str = "paper",
                 engine: str = "mujoco") -> str:
    """The scheme when none is named: :data:`DEFAULT_MODE`, or ``native`` where
    ``integrator`` or ``contact`` needs mj_step, and for the reference engine (which has
    no modes; ``native`` is what its records say)."""
    if engine == "reference" or integrator != "rk4" or contact != "paper":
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
