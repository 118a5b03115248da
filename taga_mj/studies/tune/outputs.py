"""The search's files (:mod:`taga_mj.studies.tune`, "Output folder"): the history
(``history.csv``, ``history.json``), the best configuration (``best.toml``) and the
convergence plot (``convergence.png``)."""

from __future__ import annotations

import csv
import io
import textwrap
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ...files import atomic_write, save_json, write_text
from .objectives import FAIL, HUMAN_WEIGHTS
from .space import RANGES, SearchSpace
from .task import KEPT


_TERM_COLUMNS = tuple(HUMAN_WEIGHTS) + ("hip_rms_deg", "knee_rms_deg", "ankle_rms_deg",
                                        "hip_within_1sd", "knee_within_1sd", "ankle_within_1sd",
                                        "grf_vertical_rms_bw")


def write_history(out: Path, history: Sequence[Mapping[str, Any]], space,
                  kept: Sequence[str] = KEPT) -> None:
    """``history.json`` (every entry) and ``history.csv`` (one row per evaluation):
    ``kept``, the evaluation's own columns (a protocol search's are its own)."""
    save_json(out / "history.json", {"keys": list(space.keys), "published": list(space.published),
                                     "evaluations": list(history)})
    head = ["generation", "eval", "id", "objective", "walks", "status", "misses", "distance",
            *[k for k in kept if k != "status"]]
    with_terms = any(e.get("terms") for e in history)
    cols = head + ([f"term.{k}" for k in _TERM_COLUMNS] if with_terms else []) + list(space.keys)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for e in history:
        row = [e[k] if k != "misses" else "+".join(e["misses"]) for k in head]
        if with_terms:
            row += [(e.get("terms") or {}).get(k) for k in _TERM_COLUMNS]
        row += [e["params"][k] for k in space.keys]
        w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in row])
    write_text(out / "history.csv", buf.getvalue())


def _coordinates_text(space: SearchSpace) -> str:
    if not space.linear:
        return "log-factors on the published values"
    return ("log-factors on the published values; linear steps over their search ranges for "
            + ", ".join(f"{k.split('.')[1]} {RANGES[k][0]:g}..{RANGES[k][1]:g}"
                        for k in space.linear))


def write_best(path: Path, best: Mapping[str, Any], space: SearchSpace, command: str,
               n: int) -> None:
    """The best evaluation as a configuration file (``base = "paper"``, the searched
    values), with where it came from in comments."""
    walks = "walks" if best["walks"] else f"does NOT walk (misses {', '.join(best['misses'])})"
    text = (f"The best of {n} evaluations of the search (taga_mj/studies/tune/): {best['id']}, "
            f"generation {best['generation']}, objective {best['objective']:.6g}; {walks} from "
            f"list K; distance to the published values sum(x^2) = {best['distance']:.6g}. "
            f"Searched: {space.describe()} ({_coordinates_text(space)}); every other "
            "value as published.")
    lines = [f"# {command}"]
    lines += [f"# {line}" for line in textwrap.wrap(text, 86, break_on_hyphens=False)]
    lines += ['base = "paper"', ""]
    by: dict[str, list[str]] = {}
    for k in space.keys:
        g, name = k.split(".")
        by.setdefault(g, []).append(f"{name} = {float(best['params'][k])!r}")
    for g, rows in by.items():
        lines += [f"[{g}]", *rows, ""]
    write_text(path, "\n".join(lines))


def generation_stats(history: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Per generation: ``generation``, ``best`` and ``median`` objective, and the best
    so far (``best_so_far``), each (g,)."""
    gens = sorted({e["generation"] for e in history})
    f = [[e["objective"] for e in history if e["generation"] == g] for g in gens]
    best = np.array([min(v) for v in f])
    return {"generation": np.array(gens), "best": best,
            "median": np.array([float(np.median(v)) for v in f]),
            "best_so_far": np.minimum.accumulate(best)}


def write_plot(path: Path, history: Sequence[Mapping[str, Any]], fail_line: bool = True) -> None:
    """``convergence.png``: best and median objective per generation, best so far; the
    penalty's start (FAIL) marked (``fail_line``: not for a protocol's objective)."""
    import matplotlib          # deferred: loaded only to draw (Agg, no display)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = generation_stats(history)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(s["generation"], s["median"], "o-", ms=3, label="median of the generation")
    ax.plot(s["generation"], s["best"], "o-", ms=3, label="best of the generation")
    ax.plot(s["generation"], s["best_so_far"], "k--", lw=1, label="best so far")
    if fail_line:
        ax.axhline(FAIL, color="r", lw=0.8, ls=":", label=f"{FAIL:g}: not walking above")
    if np.all(np.asarray([e["objective"] for e in history]) > 0):
        ax.set_yscale("log")        # (a protocol's objective can reach 0)
    ax.set_xlabel("generation")
    ax.set_ylabel("objective (lower is better)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120), suffix=".png")
    plt.close(fig)
