"""The whole analysis (``taga-mj experiment floquet``): the orbit of the walk, its
multipliers and the simulated check (:func:`run`, ``floquet.json``), the multipliers of
the loop's own return map on each scheme beside them (:func:`loop_multipliers`), and
:func:`main`."""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

from ...config.load import load_config
from ...config.params import apply_overrides
from ...files import save_json
from ...model.body import segments as B
from ...sim.engines.factory import Scheme
from .decay import (N_STRIDES, PERTURBATION, half_decay_strides, multipliers, normal_gain,
                    simulated_decay)
from .newton import FD_STEP, TOL, FixedPoint, fixed_point, jacobian, orbit_scales
from .returnmap import SCHEME, WALK_S, ReturnMap, loop_to_section, walk_to_section
from .section import SectionError, pattern


#: Output file of :func:`run`.
RESULT_FILE = "floquet.json"
#: Strides of the loop as it is from the fixed point (``raw_loop`` in the file).
RAW_STRIDES = 10


def loop_multipliers(config: str = "default", *, walk_s: float = WALK_S,
                     fd_step: float = FD_STEP, tol: float = TOL, scheme: Scheme = Scheme(),
                     progress: bool = True) -> dict:
    """The Floquet multipliers from the loop's own return map (:class:`LoopMap`): the
    fixed point by Newton (:func:`fixed_point`) from the strike after ``walk_s`` s, DP
    there by central differences at ``fd_step`` of each coordinate's range, and its
    eigenvalues; :func:`main` writes them as ``loop_maps`` beside :func:`run`'s."""
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else None
    t0 = time.perf_counter()
    cfg = load_config(config, default="default")
    pmap, hit = loop_to_section(cfg, walk_s, scheme=scheme)
    z0 = pmap.to_z(hit)
    first = pmap.stride(z0)
    scale = orbit_scales(pmap, z0, period=first[1])
    if say:
        say(f"floquet (loop map): section at t = {hit.t:.6f} s, latched "
            f"{pattern(pmap.section.engaged)}, {pmap.section.n} coordinates")
    fp = fixed_point(pmap.stride, z0, scale, fd_step=fd_step, tol=tol, say=say,
                     names=pmap.section.names, first=first)
    lam = multipliers(fp.jacobian)
    return {"multipliers": [[float(v.real), float(v.imag)] for v in lam],
            "max_abs": float(np.abs(lam[0])), "period_s": fp.period,
            "fixed_point_residual": fp.residual, "newton_residuals": list(fp.history),
            "evaluations_of_P": pmap.evaluations, "config": cfg.name,
            "engine": dataclasses.replace(scheme, switching="located").as_dict(),
            "dt": pmap.engine.dt, "fd_step": fd_step, "wall_s": time.perf_counter() - t0}


def run(config: str = "default", out: str | Path | None = None, progress: bool = True, *,
        walk_s: float = WALK_S, fd_step: float = FD_STEP, tol: float = TOL,
        n_strides: int = N_STRIDES, perturbation: float = PERTURBATION, seed: int = 0,
        check_step: bool = True, scheme: Scheme = SCHEME) -> dict:
    """The whole analysis: the orbit, its multipliers and the simulated check; writes
    ``out/floquet.json`` (atomically) when ``out`` is given and returns its contents
    (``half_decay_strides`` is None when max_abs >= 1: never).

    Args:
      config: a named configuration or a TOML file (:func:`taga_mj.config.load.load_config`).
      progress: progress lines on stderr (each Newton iteration, the Jacobian's columns,
        each simulated stride); nothing with False.
      walk_s: the walk from list K before the first strike [s].
      fd_step: the finite-difference step relative to each coordinate's range along
        the orbit.
      tol: Newton stops below this scaled residual (or when it stops decreasing).
      n_strides, perturbation, seed: the simulated check (:func:`simulated_decay`).
      check_step: DP once more at 10 x ``fd_step`` and how far it differs.
      scheme: the engine (:data:`SCHEME`; its switching is held, below).

    This package locates the switches itself (its docstring, "Located switches") on the
    loop with ``sim.switching = "held"``, whatever the configuration says: the loop's own
    located switching (:mod:`taga_mj.sim.switching`) latches a touchdown inside its step,
    which this package's restarts and its free-heel section do not expect.
    """
    say = (lambda s: print(s, file=sys.stderr, flush=True)) if progress else None
    t0 = time.perf_counter()
    cfg = load_config(config, default="default")
    cfg = apply_overrides(cfg, {"sim.switching": "held"}, source="floquet")
    if say:
        say(f"floquet: walking {walk_s:g} s from list K ({cfg.name}, {scheme.engine} "
            f"{scheme.mode} {scheme.integrator})")
    pmap, cr0 = walk_to_section(cfg, walk_s, scheme=scheme)
    sec = pmap.section
    switches: dict[bytes, list] = {}          # each Newton stride's located switches, by z

    def stride(z: np.ndarray) -> tuple[np.ndarray, float]:
        log: list = []
        Pz, cr = pmap.apply(z, log=log)
        switches[z.tobytes()] = log
        return Pz, cr.state.t

    z0 = sec.to_z(cr0.state)
    first = stride(z0)
    scale = orbit_scales(pmap, z0, period=first[1])
    if say:
        say(f"floquet: section at t = {cr0.state.t:.5f} s, latched {pattern(sec.engaged)}, "
            f"{sec.n} coordinates; Newton on P(z) - z")
    fp = fixed_point(stride, z0, scale, fd_step=fd_step, tol=tol, say=say, names=sec.names,
                     first=first)
    lam = multipliers(fp.jacobian)
    max_abs = float(np.abs(lam[0]))
    log = switches[fp.z.tobytes()]             # the stride from the fixed point
    step_check = None
    if check_step:
        if say:
            say(f"floquet: DP again at 10 x the step ({10 * fd_step:g})")
        J10 = jacobian(pmap, fp.z, 10 * fd_step * scale, say=say, names=sec.names)
        S = lambda J: J * scale[None, :] / scale[:, None]  # noqa: E731
        step_check = {"fd_step": 10 * fd_step,
                      "max_abs": float(np.abs(multipliers(J10)[0])),
                      "max_scaled_difference": float(np.max(np.abs(S(J10) - S(fp.jacobian))))}
    floor = 100.0 * float(np.linalg.norm((fp.Pz - fp.z) / scale))
    if say:
        say(f"floquet: max |multiplier| {max_abs:.4f}; a perturbation of {perturbation:g} "
            f"for {n_strides} strides")
    decay = simulated_decay(pmap.stride, fp.z, scale, size=perturbation, n_strides=n_strides,
                            floor=floor, rng=np.random.default_rng(seed), say=say)
    raw = _raw_loop(pmap, fp, scale)
    hds = half_decay_strides(max_abs)
    result = {
        "multipliers": [[float(v.real), float(v.imag)] for v in lam],
        "max_abs": max_abs,
        "half_decay_strides": hds if math.isfinite(hds) else None,
        "simulated_decay_ratio": decay.ratio,
        "section_normal_gain": normal_gain(sec, fp.z, fp.jacobian, scale),
        "fixed_point_residual": fp.residual,
        "fixed_point_residual_abs": fp.residual_abs,
        "residual_meaning": "max_i |P(z)_i - z_i| / scale_i at the fixed point (scaled); "
                            "_abs: |P(z) - z|_2 unscaled",
        "newton_residuals": list(fp.history),
        "period_s": fp.period,
        "dimension": sec.n,
        "coordinates": list(sec.names),
        "coordinate_meaning": sec.meaning(),
        "latched_on_section": [B.CONTACTS[k] for k in sec.latched],
        "located_switches": [{"t_s": t, "what": what, "fraction": a} for t, what, a in log],
        "fixed_point": fp.z.tolist(),
        "scale": scale.tolist(),
        "fd_step": fd_step,
        "fd_step_meaning": "central differences, step fd_step x each coordinate's range "
                           "along one stride of the orbit (scale)",
        "fd_step_check": step_check,
        "simulated": {"perturbation": perturbation, "seed": seed, "strides": n_strides,
                      "first_stride_counted": decay.first, "last_stride_counted": decay.last,
                      "floor": decay.floor, "distance": decay.distance.tolist(),
                      "periods_s": decay.periods.tolist()},
        "raw_loop": raw,
        "evaluations_of_P": pmap.evaluations,
        "wall_s": time.perf_counter() - t0,
        "config": cfg.name,
        "engine": scheme.as_dict(),
        "dt": pmap.engine.dt,
        "walk_s": walk_s,
    }
    if out is not None:
        save_json(Path(out) / RESULT_FILE, result)
    return result


def _raw_loop(pmap: ReturnMap, fp: FixedPoint, scale: np.ndarray) -> dict:
    """The loop as it is (no located switches, on ``pmap``'s runner) from the fixed point
    for :data:`RAW_STRIDES` strides: how far its strikes stay from z* (scaled 2-norm)."""
    raw = ReturnMap(pmap.runner, pmap.section.engaged, located=False, t_max=pmap.t_max)
    z, dist, periods = fp.z, [], []
    for _ in range(RAW_STRIDES):
        z, T = raw.stride(z)
        dist.append(float(np.linalg.norm((z - fp.z) / scale)))
        periods.append(T)
    return {"note": "the loop without located switches, from z*: its strikes wander about "
                    "the orbit by the step-timing jumps of P (module docstring)",
            "distance": dist, "periods_s": periods}


#: The loops whose own return map (:class:`LoopMap`) main() sets beside the analysis:
#: (label, scheme; its switching located).
LOOP_MAPS: tuple[tuple[str, Scheme], ...] = (
    ("MuJoCo coupled RK4, located", Scheme(mode="coupled")),
    ("reference engine, located", Scheme(engine="reference")),
    ("MuJoCo native RK4, located", Scheme(mode="native")),
)


def main(out_dir: Path, *, config: str = "default") -> int:
    """``taga-mj experiment floquet [--config NAME] --out DIR``: :func:`run` of ``config``
    into ``out_dir``, then the
    multipliers from the loop's own return map (:func:`loop_multipliers`) on each of
    :data:`LOOP_MAPS` beside them (``loop_maps`` in the file); a short summary on
    stdout; 0 on success, 1 if the orbit could not be analysed."""
    try:
        r = run(config, out=out_dir)
        loops = []
        for label, scheme in LOOP_MAPS:
            print(f"floquet: the loop's own return map, {label}", file=sys.stderr, flush=True)
            loops.append({"label": label, **loop_multipliers(r["config"], scheme=scheme)})
    except SectionError as e:
        print(f"floquet: {e}", file=sys.stderr)
        return 1
    r["loop_maps"] = loops
    save_json(Path(out_dir) / RESULT_FILE, r)
    top = ", ".join(f"{complex(a, b):.4f}" for a, b in r["multipliers"][:4])
    hds = r["half_decay_strides"]
    print(f"floquet ({r['config']}): period {r['period_s']:.6f} s, {r['dimension']} "
          f"coordinates, fixed-point residual {r['fixed_point_residual']:.1e}")
    print(f"  leading multipliers {top}")
    print(f"  max |multiplier| {r['max_abs']:.4f}: a perturbation halves in "
          + ("(never)" if hds is None else f"{hds:.2f} strides"))
    print(f"  simulated decay ratio per stride {r['simulated_decay_ratio']:.4f}")
    for lp in loops:
        lead = ", ".join(f"{complex(a, b):.4f}" for a, b in lp["multipliers"][:4])
        print(f"  loop's own map, {lp['label']}: period {lp['period_s']:.6f} s, max "
              f"|multiplier| {lp['max_abs']:.4f} ({lead}); residual "
              f"{lp['fixed_point_residual']:.1e}")
    print(f"  wall {r['wall_s'] + sum(lp['wall_s'] for lp in loops):.0f} s; "
          f"{Path(out_dir) / RESULT_FILE}")
    return 0
