"""The model's mean gait cycle and its gait events as CSV, in the column layout of the
human data shipped with the package (:mod:`taga_mj.analysis.human`), so that a lab can
set a run beside its own data (``taga-mj report`` writes both files into the run
folder).

``mean_cycle.csv``: one row per percent of the cycle (``pct`` 0..100, the 101 rows of
the human files); for each quantity and side the mean and the SD over the steady
cycles, named as the human files name them (the side as in the WBDS01 file, ``_R`` /
``_L``; mean and SD as in the treadmill group's file, ``_mean`` / ``_sd``; then the
unit): ``hip_flex_R_mean_deg``, ``hip_flex_R_sd_deg``, ..., ``grf_vert_L_sd_BW``. The
signs are those of clinical gait analysis (:mod:`taga_mj.analysis.clinical`): hip and
knee flexion and ankle dorsiflexion positive; internal moments with hip flexor, knee
extensor and ankle plantarflexor positive [N m/kg]; joint powers [W/kg]; GRF in body
weights, fore-aft positive forward. Each side is normalised over its own cycles, heel
strike to the next heel strike of that foot (the human files' convention), the steady
cycles only (those from the first steady right cycle on, :mod:`taga_mj.analysis.gait`).
The GRF columns come from the fine cycles (the integration step) when the report has
them, as its GRF figures do, otherwise from the record.

``gait_events.csv``: every heel strike and toe-off of the run (``time_s``, ``side`` R/L,
``event`` heel_strike/toe_off, ``steady`` 1 for the events of the steady part).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..files import write_text
from .clinical import foot_grf
from .cycles import N_PCT, Events, profile
from .gait_analysis import GaitAnalysis, cycle_profiles

MEAN_CYCLE_FILE = "mean_cycle.csv"
EVENTS_FILE = "gait_events.csv"

#: (column stem, the profile's name in :class:`GaitAnalysis` without its side, the
#: unit as the human files write it).
QUANTITIES: tuple[tuple[str, str, str], ...] = (
    ("hip_flex", "hip", "deg"),
    ("knee_flex", "knee", "deg"),
    ("ankle_dorsi", "ankle", "deg"),
    ("hip_mom", "moment_hip", "Nm_kg"),
    ("knee_mom", "moment_knee", "Nm_kg"),
    ("ankle_mom", "moment_ankle", "Nm_kg"),
    ("hip_pow", "power_hip", "W_kg"),
    ("knee_pow", "power_knee", "W_kg"),
    ("ankle_pow", "power_ankle", "W_kg"),
    ("grf_ap", "grf_fore_aft", "BW"),
    ("grf_vert", "grf_vertical", "BW"),
)
SIDES = (("R", "r"), ("L", "l"))


def side_cycles(ev: Events, side: str) -> np.ndarray:
    """(m, 2) the steady cycles of one side, heel strike to its next heel strike: the
    right side's are ``ev.steady_cycles``; the left's those that start at or after the
    first of them."""
    steady = ev.steady_cycles
    if side == "r" or len(steady) == 0:
        return steady
    s = ev.strike[side]
    cyc = np.stack([s[:-1], s[1:]], axis=1) if len(s) > 1 else np.zeros((0, 2))
    return cyc[cyc[:, 0] >= steady[0, 0]]


def _profile_name(base: str, side: str) -> str:
    """The :func:`cycle_profiles` name of a quantity on a side (GRF: no _r suffix)."""
    if base.startswith("grf_"):
        return base if side == "r" else f"{base}_l"
    return f"{base}_{side}"


def mean_cycle_columns(ga: GaitAnalysis) -> dict[str, np.ndarray]:
    """The columns of ``mean_cycle.csv`` (module docstring), in order."""
    cols: dict[str, np.ndarray] = {"pct": np.linspace(0.0, 100.0, N_PCT)}
    fine = ga.fine is not None and ga.fine_events is not None and len(ga.fine_events.cycles)
    profiles: dict[str, dict] = {}      # the record's profiles of each side
    for stem, base, unit in QUANTITIES:
        from_fine = fine and base.startswith("grf_")
        run, ev = (ga.fine, ga.fine_events) if from_fine else (ga.run, ga.events)
        for up, side in SIDES:
            cycles = side_cycles(ev, side)
            if len(cycles) == 0:
                mean = sd = np.full(N_PCT, np.nan)
            elif from_fine:         # the fine cycles hold the forces only
                g = foot_grf(run["F_g"], run.weight)[side][:, 0 if base == "grf_fore_aft" else 1]
                p = profile(run.t, g, cycles, "BW")
                mean, sd = p.mean, p.sd
            else:
                if side not in profiles:
                    profiles[side] = cycle_profiles(run, cycles)
                p = profiles[side][_profile_name(base, side)]
                mean, sd = p.mean, p.sd
            cols[f"{stem}_{up}_mean_{unit}"] = mean
            cols[f"{stem}_{up}_sd_{unit}"] = sd
    return cols


def event_rows(ev: Events) -> list[tuple[float, str, str, int]]:
    """(time_s, side, event, steady) of every heel strike and toe-off, by time."""
    steady = ev.steady_cycles
    t0 = float(steady[0, 0]) if len(steady) else np.inf
    rows = []
    for up, side in SIDES:
        for event, times in (("heel_strike", ev.strike[side]), ("toe_off", ev.toe_off[side])):
            rows += [(float(t), up, event, int(t >= t0)) for t in times]
    return sorted(rows)


def _csv(header: list[str], rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def write_csv(ga: GaitAnalysis, run_dir: str | Path) -> tuple[Path, Path]:
    """Write ``mean_cycle.csv`` and ``gait_events.csv`` into ``run_dir`` (each
    atomically); returns both paths."""
    run_dir = Path(run_dir)
    cols = mean_cycle_columns(ga)
    names = list(cols)
    table = np.column_stack([cols[k] for k in names])
    rows = [[f"{v:.10g}" for v in row] for row in table]
    mean_file, events_file = run_dir / MEAN_CYCLE_FILE, run_dir / EVENTS_FILE
    write_text(mean_file, _csv(names, rows))
    write_text(events_file, _csv(["time_s", "side", "event", "steady"],
                                 [(f"{t:.10g}", s, e, k) for t, s, e, k in event_rows(ga.events)]))
    return mean_file, events_file
