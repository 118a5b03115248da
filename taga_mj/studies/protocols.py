"""A spread-scored search of a protocol (a start from standing, a stop), the
machinery of ``scripts/initiation_robust.py`` and ``scripts/stop_search.py``.

A protocol is a few numbers in a box (:class:`Box`: each named number between its low and
high end), searched as x in the unit cube by CMA-ES (the ``cma`` package; bounds [0, 1],
cma's own seeded random numbers). The score of a protocol (higher is better) is the
script's: typically the mean over N fixed spreads (the same N for every candidate, common
random numbers) of a per-run score, stated in each script's docstring. :func:`search`:

1. optionally scores ``random`` uniform samples of the box first (``score(x, n=1)``: the
   nominal run only) and starts from the best of them;
2. runs CMA-ES (``popsize``, ``sigma`` in unit-cube units) for ``generations`` whole
   generations, or until ``budget_min`` minutes of wall time are spent;
3. after every generation calls ``on_generation(best, history)`` (the script saves its
   search.json there); returns (best score, best x) and the per-generation history (each
   generation's best protocol and score, and CMA-ES's mean, ``mean_protocol``: with
   spreads drawn anew each generation the best is a lucky draw, the mean the estimate).

The same seed, x0 and budget give the same search (one process; only ``budget_min`` reads
the clock). :func:`add_arguments` gives both scripts the same options for it.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class Box:
    """The protocol's named numbers and their ranges [lo, hi]."""

    names: tuple[str, ...]
    lo: np.ndarray
    hi: np.ndarray

    def params(self, x: np.ndarray) -> dict[str, float]:
        """The protocol at x (the unit cube; clipped to it)."""
        return dict(zip(self.names, (self.lo + np.clip(x, 0, 1) * (self.hi - self.lo)).tolist()))

    def x_of(self, p: dict[str, float]) -> np.ndarray:
        """The unit-cube point of the protocol ``p``."""
        return (np.array([p[k] for k in self.names]) - self.lo) / (self.hi - self.lo)


def protocol_of(path_or_json: str) -> dict[str, float]:
    """A protocol from a JSON file or text: a dict of its numbers, or a search.json (its
    ``best`` protocol)."""
    text = path_or_json.strip()
    d = json.loads(text if text.startswith("{") else Path(text).read_text())
    return d["best"]["protocol"] if "best" in d else d


def add_arguments(ap: argparse.ArgumentParser, *, sigma: float, spreads: int, out: str,
                  check_file: str) -> None:
    """The search's options, shared by the protocol scripts."""
    ap.add_argument("--seed", type=int, default=1, help="CMA-ES seed")
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--sigma", type=float, default=sigma)
    ap.add_argument("--spreads", type=int, default=spreads, help="spreads per candidate (N)")
    ap.add_argument("--spread-seed", type=int, default=2026)
    ap.add_argument("--x0", default=None, help="JSON dict of protocol numbers to start at")
    ap.add_argument("--random", type=int, default=0,
                    help="first score this many uniform random protocols (nominal only) "
                         "and start CMA-ES from the best")
    ap.add_argument("--budget-min", type=float, default=math.inf,
                    help="stop after this many minutes (wall)")
    ap.add_argument("--out", default=out, metavar="DIR")
    ap.add_argument("--check", default=None, metavar="SEARCH_JSON",
                    help="check the best protocol of a search.json (or a JSON dict of its "
                         f"numbers) over --spreads spreads of --spread-seed; writes "
                         f"OUT/{check_file}")


def search(score: Callable[..., float], box: Box, x0: np.ndarray, *, seed: int,
           sigma: float, popsize: int, generations: int, random: int = 0,
           budget_min: float = math.inf,
           on_random: Callable[[int, float, float], None] | None = None,
           on_generation: Callable[[tuple[float, np.ndarray], list[dict]], None] | None = None,
           ) -> tuple[tuple[float, np.ndarray], list[dict[str, Any]]]:
    """CMA-ES maximising ``score(x)`` (and ``score(x, n=1)`` for the random samples);
    see the module docstring. Returns ((best score, best x), history)."""
    import cma          # deferred: the search only
    t_start = time.time()
    rng = np.random.default_rng(seed)
    if random:
        best_r = (-1.0, x0)
        for k in range(random):
            x = rng.uniform(0, 1, len(box.names))
            f = score(x, n=1)
            if f > best_r[0]:
                best_r = (f, x)
            if on_random:
                on_random(k, f, best_r[0])
        x0 = best_r[1]
    es = cma.CMAEvolutionStrategy(x0, sigma, {"bounds": [0, 1], "popsize": popsize,
                                              "seed": seed, "verbose": -9})
    history: list[dict[str, Any]] = []
    best = (-math.inf, x0)
    for g in range(generations):
        if (time.time() - t_start) / 60 > budget_min:
            print("budget spent", flush=True)
            break
        xs = es.ask()
        fs = [score(x) for x in xs]
        es.tell(xs, [-f for f in fs])
        i = int(np.argmax(fs))
        if fs[i] > best[0]:
            best = (fs[i], xs[i])
        history.append({"generation": g, "best_score": fs[i], "mean_score": float(np.mean(fs)),
                        "protocol": box.params(xs[i]),
                        "mean_protocol": box.params(np.asarray(es.result.xfavorite))})
        print(f"generation {g}: best {fs[i]:.3f} mean {np.mean(fs):.3f} (overall "
              f"{best[0]:.3f}) [{(time.time() - t_start) / 60:.1f} min]", flush=True)
        if on_generation:
            on_generation(best, history)
    return best, history
