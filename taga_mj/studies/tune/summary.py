"""A configuration's gait against the human data: walked as the search walks its
candidates, analysed finely (the best of a search, ``best.json``; the tuned
configurations' tests)."""

from __future__ import annotations

import dataclasses
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis import human
from ...analysis.comparison import compare_curve, human_comparison, scalar_comparison
from ...analysis.gait_analysis import analyse
from ...analysis.run import load_run
from ...config.load import load_config
from ...files import writable_dir
from ..experiment import Experiment, write_run
from .objectives import (ANGLE_TERMS, distance, human_objective, human_terms, misses,
                         paper_objective)
from .space import changed_values, coordinates
from .task import KEPT, TuneTask, finite


#: The held-out angles (:func:`held_out`): the WBDS01 file's columns of each joint.
HELD_OUT_COLUMNS = {"hip": "hip_flex", "knee": "knee_flex", "ankle": "ankle_dorsi"}

#: The vertical GRF's peaks a summary reports [BW] (:mod:`taga_mj.analysis.cycles`): the
#: collision spike in the window after heel strike, then the loading peak, the
#: mid-stance trough and the push-off peak.
GRF_PEAKS = ("collision_vertical", "first_peak", "trough", "second_peak")


def held_out(ga) -> dict[str, dict[str, float]]:
    """The right side's mean steady cycle of each joint (gait analysis ``ga``) against
    angles no objective reads: subject WBDS01's overground walk at its comfortable speed
    (both sides' mean; the fit reads the 9-subject treadmill group's angles and WBDS01's
    forces only). Per joint the RMS [deg], r, and the fraction of the cycle within the
    group's SD of WBDS01's curve (``within_1sd``). WBDS01 may be one of the group's 9
    subjects (the group file does not name them): a held-out condition, not a held-out
    subject."""
    H, w = human.curves(), human.wbds01()
    out = {}
    for joint, prof in ANGLE_TERMS:
        col = HELD_OUT_COLUMNS[joint]
        subject = 0.5 * (w[f"{col}_R_deg"] + w[f"{col}_L_deg"])
        model, sd = ga.profiles[prof].mean, H[joint].hi - H[joint].mean
        rms, r = compare_curve(model, subject)
        out[joint] = {"rms_deg": rms, "r": r,
                      "within_1sd": float(np.mean(np.abs(model - subject) <= sd))}
    return out


def config_summary(config: str | os.PathLike, task: TuneTask | None = None,
                   out: str | os.PathLike | None = None) -> dict[str, Any]:
    """A configuration (name or file) walked as ``task`` walks (default: 60 s, MuJoCo
    native RK4) and analysed finely (GRF from 0.25 ms cycles): distance to the published
    values (over every numeric value that differs), the walking criteria, both
    objectives' values, the human terms, every curve's RMS and r
    (:func:`taga_mj.analysis.comparison.human_comparison`) and the scalar metrics. With ``out``,
    the walk is written there as ``taga-mj walk`` writes it."""
    task = TuneTask("human") if task is None else task
    # the configuration's own switching, rk and step: the file's walk, whatever the search's
    task = dataclasses.replace(task, scheme=dataclasses.replace(task.scheme, switching=None,
                                                                rk=None, step=None))
    cfg = load_config(str(config))
    diff = changed_values(cfg)
    x = coordinates(diff)
    res = task.walk(cfg)
    exp = Experiment(name=f"tune {Path(str(config)).stem}", duration=task.duration,
                     config=str(config), scheme=task.scheme)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(out) if out is not None else Path(tmp)
        write_run(res, exp, writable_dir(folder))
        run = load_run(folder)
        m = dict(run.metrics)
        miss = misses(m)
        summary: dict[str, Any] = {
            "config": str(config), "changed": diff, "distance": distance(x),
            "duration_s": task.duration, "engine": res.engine, "walks": not miss,
            "misses": miss, "metrics": {k: m.get(k) for k in KEPT},
            "objective_paper": paper_objective(m, x, task.duration)}
        if not miss:
            ga = analyse(run, fine=True)
            terms = human_terms(ga)
            summary.update(
                objective_human=human_objective(m, terms, task.duration), terms=terms,
                grf_source=ga.grf_source, held_out=held_out(ga),
                grf_peaks_bw={k: ga.scalars.get(f"grf_{k}_bw") for k in GRF_PEAKS},
                curves={c.model: {"label": c.label, "rms": c.rms, "r": c.r, "unit": c.unit,
                                  "rms_no_collision": c.rms_no_collision}
                        for c in human_comparison(ga)},
                scalars={s.metric: {"model": s.model, "human": s.human, "low": s.low,
                                    "high": s.high, "within": s.within}
                         for s in scalar_comparison(ga)})
    return finite(summary)
