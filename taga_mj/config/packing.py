"""The packed parameter vector of the compiled loop.

The equations of the closed loop (:mod:`taga_mj.sim.loop`) read their parameters from
one float64 vector P built once from the configuration, each group a contiguous span in
the order below and each field at its place in its dataclass; a choice field is stored
as its index among the choices. A parameter change at a given time
(:mod:`taga_mj.sim.schedule`) is a write P[index] = value. The body (list J(a)'s masses
and lengths) is not in P: it is compiled into the MuJoCo model.

The spans (``PASSIVE0``, ``PASSIVE1``, ...) are compile-time constants of the kernels:
:mod:`taga_mj.jit` hashes this file and params.py into the cache key.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import Any

import numpy as np

from ..errors import ConfigError
from .params import (Config, ConnectionParams, ExtensionParams, GroundParams, ImpedanceParams,
                     MuscleParams, OscillatorParams, PassiveParams, PostureParams, RhythmicParams,
                     SensoryParams, check_value)

#: Groups in P, in order.
PACKED_GROUPS: tuple[str, ...] = ("passive", "muscle", "ground", "oscillator", "connections",
                                  "rhythmic", "sensory", "impedance", "posture", "extensions")
_GROUP_CLASS = {"passive": PassiveParams, "muscle": MuscleParams, "ground": GroundParams,
                "oscillator": OscillatorParams, "connections": ConnectionParams,
                "rhythmic": RhythmicParams, "sensory": SensoryParams,
                "impedance": ImpedanceParams, "posture": PostureParams,
                "extensions": ExtensionParams}


def _spans() -> dict[str, tuple[int, int]]:
    out, k = {}, 0
    for g in PACKED_GROUPS:
        n = len(dataclasses.fields(_GROUP_CLASS[g]))
        out[g] = (k, k + n)
        k += n
    return out


#: (start, stop) of each group in P.
SPANS: dict[str, tuple[int, int]] = _spans()
N_PACKED = max(b for _, b in SPANS.values())
PASSIVE0, PASSIVE1 = SPANS["passive"]
MUSCLE0, MUSCLE1 = SPANS["muscle"]
GROUND0, GROUND1 = SPANS["ground"]
OSC0, OSC1 = SPANS["oscillator"]
CONN0, CONN1 = SPANS["connections"]
RHY0, RHY1 = SPANS["rhythmic"]
SENS0, SENS1 = SPANS["sensory"]
IMP0, IMP1 = SPANS["impedance"]
POST0, POST1 = SPANS["posture"]
EXT0, EXT1 = SPANS["extensions"]


def field_index(cls: type) -> Any:
    """Each field's place in its group's span, by name: a named tuple of ints generated
    from the dataclass ``cls`` (``GROUND_AT.k_g`` is 0). The kernels read a span ``g``
    as ``g[GROUND_AT.k_g]``; the index is a compile-time constant, and reordering or
    adding a field in params.py moves it with the field instead of rewiring a kernel."""
    names = [f.name for f in dataclasses.fields(cls)]
    return collections.namedtuple(cls.__name__.replace("Params", "At"), names)(
        *range(len(names)))


#: The index records of the packed groups (``P[SENS0 + SENS_AT.cop_x]``, or
#: ``sp[SENS_AT.cop_x]`` within the span ``sp = P[SENS0:SENS1]``).
PASSIVE_AT = field_index(PassiveParams)
MUSCLE_AT = field_index(MuscleParams)
GROUND_AT = field_index(GroundParams)
OSC_AT = field_index(OscillatorParams)
CONN_AT = field_index(ConnectionParams)
RHY_AT = field_index(RhythmicParams)
SENS_AT = field_index(SensoryParams)
IMP_AT = field_index(ImpedanceParams)
POSTURE_AT = field_index(PostureParams)
EXT_AT = field_index(ExtensionParams)


def packed_index(key: str) -> int:
    """Index in P of ``"group.name"`` (e.g. ``"oscillator.u0"``); ConfigError names the
    groups and fields that can be changed."""
    group, _, name = key.partition(".")
    if group not in SPANS:
        raise ConfigError(f"{key}: only the groups {', '.join(PACKED_GROUPS)} can change "
                          "during a run")
    names = [f.name for f in dataclasses.fields(_GROUP_CLASS[group])]
    if name not in names:
        raise ConfigError(f"{key}: unknown field of '{group}' (fields: {', '.join(names)})")
    return SPANS[group][0] + getattr(field_index(_GROUP_CLASS[group]), name)


def packed_value(key: str, value: Any) -> float:
    """``value`` of ``"group.name"`` as stored in P, checked against the field's range."""
    group, _, name = key.partition(".")
    fld = {f.name: f for f in dataclasses.fields(_GROUP_CLASS[group])}[name]
    v = check_value(key, fld, value)
    if fld.metadata["kind"] == "choice":
        return float(fld.metadata["choices"].index(v))
    return float(v)


def pack(cfg: Config) -> np.ndarray:
    """P, (N_PACKED,): every field of :data:`PACKED_GROUPS` of ``cfg``, in order."""
    return np.concatenate([pack_group(getattr(cfg, g)) for g in PACKED_GROUPS])


def pack_group(grp: Any) -> np.ndarray:
    """One group's span of P (e.g. ``pack_group(cfg.ground)``)."""
    out = np.empty(len(dataclasses.fields(grp)))
    for k, fld in enumerate(dataclasses.fields(grp)):
        v = getattr(grp, fld.name)
        out[k] = fld.metadata["choices"].index(v) if fld.metadata["kind"] == "choice" else float(v)
    return out
