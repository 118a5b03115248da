"""The compiled loop is the same source as the uncompiled one (issue: one home per
equation): every intermediate of the controller, every engine's accelerations and a
few steps of every scheme, over seeded random states, compiled in this process and
uncompiled (NUMBA_DISABLE_JIT=1) in a child process, agree to 1e-12 relative."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from taga_mj.analysis.checks import kernel_probe
from taga_mj.jit import COMPILED
from taga_mj.config.load import load_config

SEED, N_STATES = 11, 12


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    if not COMPILED:
        pytest.skip("this process runs uncompiled already")
    path = tmp_path_factory.mktemp("probe") / "uncompiled.npz"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-m", "taga_mj.analysis.checks", str(path), str(SEED),
                    str(N_STATES)], check=True, env=env, timeout=1200)
    with np.load(path) as f:
        slow = dict(f)
    fast = kernel_probe(load_config("default"), SEED, N_STATES)
    return fast, slow


def test_the_child_ran_uncompiled(both):
    _, slow = both
    assert not bool(slow["compiled"])


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| over max(|a|) of the quantity (its own scale), nan-aware."""
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(a)
    scale = max(float(np.max(np.abs(a[ok]), initial=0.0)), 1e-300)
    return float(np.max(np.abs(a[ok] - b[ok]), initial=0.0)) / scale


def test_every_intermediate_and_acceleration_agrees(both):
    fast, slow = both
    keys = sorted(k for k in fast if not k.endswith(("_steps_q", "_steps_c")))
    assert {"controller_Q", "controller_S", "controller_T_a", "controller_du",
            "reference_qdd", "reference_F", "mujoco_qacc", "frame_F_g", "frame_T_p"} <= set(keys)
    errs = {k: _rel_err(fast[k], slow[k]) for k in keys}
    assert max(errs.values()) <= 1e-12, {k: e for k, e in errs.items() if e > 1e-12}


@pytest.mark.parametrize("scheme", ["reference", "coupled", "native_rk4", "native_implicitfast",
                                    "reference_located", "coupled_located",
                                    "native_rk4_located", "reference_gill", "coupled_gill"])
def test_steps_of_every_scheme_agree(both, scheme):
    fast, slow = both
    for part in ("q", "c"):
        k = f"{scheme}_steps_{part}"
        assert _rel_err(fast[k], slow[k]) <= 1e-12, k


def test_the_one_time_compile_is_announced_per_scheme_and_a_warm_cache_is_quiet(
        tmp_path, monkeypatch, capsys):
    """simulate.announce_compile: with numba's cache holding no compiled loop of a scheme
    for this checkout it says so once per process, naming the scheme and the folder
    (another checkout's loop, in its own subfolder of the cache, does not count); with
    one it says nothing; mark_compiled leaves the marker a later process reads."""
    import numba
    from numba.core.caching import UserProvidedCacheLocator

    from taga_mj.sim import loop
    from taga_mj.sim import simulate as S

    if numba.config.DISABLE_JIT:
        pytest.skip("uncompiled")
    ours = UserProvidedCacheLocator.get_suitable_cache_subpath(loop.__file__)
    for sub, says in (("sim_0123", 1), (ours, 0)):     # the marker in each subfolder
        (tmp_path / "cache" / sub).mkdir(parents=True)
        (tmp_path / "cache" / sub / "loop.run_steps.coupled.compiled").write_bytes(b"")
        monkeypatch.setattr(S, "_LOOKED", set())
        monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
        S.announce_compile("coupled")
        assert capsys.readouterr().err.count("compiling the closed loop of the coupled") \
            == says, sub
    S.announce_compile("reference")                   # another scheme: not compiled yet
    assert "compiling the closed loop of the reference scheme" in capsys.readouterr().err
    monkeypatch.setattr(S, "_LOOKED", set())
    monkeypatch.setattr(S, "_MARKED", set())
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cold"))
    S.announce_compile("coupled")
    S.announce_compile("coupled")                     # once per process
    err = capsys.readouterr().err
    assert err.count("compiling the closed loop") == 1 and str(tmp_path / "cold") in err
    S.mark_compiled("coupled")
    monkeypatch.setattr(S, "_LOOKED", set())
    S.announce_compile("coupled")                     # a later process: quiet
    assert capsys.readouterr().err == ""
