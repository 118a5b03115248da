"""`taga-mj bench` (taga_mj/bench.py): the file's layout and its ratios, on a tiny run.
Speed itself is measured by the command and reported, never asserted here."""

import dataclasses

import pytest

from taga_mj import bench as Bn


@pytest.fixture(scope="module")
def tiny():
    mp = pytest.MonkeyPatch()
    mp.setattr(Bn, "pin_to_one_core", lambda: None)      # leave the test process alone
    try:
        yield Bn.run("default", duration=0.05, repeats=2, uncompiled_s=0.0,
                     measure_compile=False, say=lambda s: None, parts_calls=0)
    finally:
        mp.undo()


def test_every_loop_and_q6_tuned_native_held_are_timed(tiny):
    s = tiny["schemes"]
    for name in ("native_rk4", "native_rk4_located", "coupled", "coupled_located",
                 "native_implicitfast", "reference_located", "coupled_gill_located",
                 "coupled_adaptive", "reference_adaptive"):
        assert s[name]["status"] == "walked" and len(s[name]["repeats_us_per_step"]) == 2
    prev = tiny["q6_native_held"]
    assert (prev["config"], prev["mode"], prev["sets"]) == ("q6-tuned", "native",
                                                            ["sim.switching=held"])
    assert prev["status"] == "walked" and len(prev["repeats_us_per_step"]) == 2


def test_the_ratios_are_taken_within_each_repeat(tiny):
    s, prev = tiny["schemes"], tiny["q6_native_held"]
    per_rep = [a / b for a, b in zip(s["coupled_located"]["repeats_us_per_step"],
                                     prev["repeats_us_per_step"])]
    assert tiny["default_over_q6_native_held_repeats"] == per_rep
    assert tiny["default_over_q6_native_held"] == pytest.approx(sum(per_rep) / 2)
    r, nat = s["coupled"], s["native_rk4"]
    assert r["over_bare"] == pytest.approx(sum(r["repeats_over_bare"]) / 2)
    # over native RK4 held of the same configuration, within each repeat
    assert r["over_native_held"] == pytest.approx(sum(
        a / b for a, b in zip(r["repeats_us_per_step"], nat["repeats_us_per_step"])) / 2)
    assert nat["over_native_held"] == 1.0
    assert "q6_native_held" not in s        # beside the schemes, not one of them


def test_another_configuration_has_no_q6_native_held_row(monkeypatch):
    monkeypatch.setattr(Bn, "pin_to_one_core", lambda: None)
    out = Bn.run("q6-tuned", duration=0.02, repeats=1, uncompiled_s=0.0,
                 measure_compile=False, say=lambda s: None, variants=False)
    assert "q6_native_held" not in out and set(out["schemes"]) == {
        "native_implicitfast", "native_rk4", "coupled", "reference"}


def test_the_mjcf_contact_times_the_native_loops_held_and_the_coupled_one(monkeypatch):
    """--contact mujoco: MuJoCo native with the MJCF's own contact, held (mj_step cannot be
    split at a crossing), and the coupled scheme held and located, against bare mj_step
    with contact on; the reference engine has eq. 11 only."""
    monkeypatch.setattr(Bn, "pin_to_one_core", lambda: None)
    out = Bn.run("default", duration=0.02, repeats=1, uncompiled_s=0.0, measure_compile=False,
                 say=lambda s: None, contact="mujoco")
    assert set(out["schemes"]) == {"native_implicitfast", "native_rk4", "coupled",
                                   "coupled_located", Bn.EQ11_ROW}
    assert "coupled_over_bare_ratio" in out and "reference_over_bare_ratio" not in out


def test_mujocos_timers_are_off_and_their_cost_is_timed_beside(tiny, monkeypatch):
    """The loops and bare stepping run with MuJoCo's timers off (taga-mj's engines'
    default), and bare RK4 is timed with them on in each repeat too; --mujoco-timers
    swaps the two and leaves them on."""
    from taga_mj import mjlib

    assert tiny["mujoco_timers"] is False
    other = tiny["bare_rk4_other_timers"]
    assert other["mujoco_timers"] is True and len(other["repeats_us_per_step"]) == 2
    monkeypatch.setattr(Bn, "pin_to_one_core", lambda: None)
    try:
        out = Bn.run("q6-tuned", duration=0.02, repeats=1, uncompiled_s=0.0,
                     measure_compile=False, say=lambda s: None, variants=False,
                     mujoco_timers=True)
        assert out["mujoco_timers"] is True and mjlib.mujoco_timers() is True
        assert out["bare_rk4_other_timers"]["mujoco_timers"] is False
    finally:
        mjlib.mujoco_timers(False)


def test_the_compile_child_times_each_scheme_in_turn_and_its_peak_memory():
    """bench.compile_seconds (here with the package's cache, so it loads rather than
    compiles): one first run per scheme, the default's first, each with the child's peak
    resident memory after it (never falling: a peak)."""
    out = Bn.compile_seconds("default", cached=True)
    by, peak = out["first_run_s_by_scheme"], out["peak_rss_mb_after"]
    assert list(by) == list(Bn.COMPILE_ORDER) == list(peak)
    assert Bn.COMPILE_ORDER[0] == "coupled"
    assert all(v > 0 for v in by.values())
    assert 0 < sum(by.values()) <= out["first_runs_s"] + 1e-6
    values = [peak[n] for n in Bn.COMPILE_ORDER]
    assert values == sorted(values) and values[0] > 50        # MB: at least numpy and MuJoCo


def test_every_row_has_both_ratios_and_the_table_prints_each(tiny):
    """Each row against bare RK4 and bare implicitfast (medians of the within-repeat
    ratios), and one printed line per row."""
    s = tiny["schemes"]
    for name, r in s.items():
        for integ in ("rk4", "implicitfast"):
            per_rep = [u / b for u, b in zip(r["repeats_us_per_step"],
                                             tiny["bare_us_per_step_repeats"][integ])]
            assert r[f"over_bare_{integ}"] == pytest.approx(sum(per_rep) / 2), (name, integ)
        assert r["over_bare"] == r[f"over_bare_{r['bare_integrator']}"]
        assert "compile_s" not in r                  # measure_compile=False
    lines = Bn.table(s)
    assert len(lines) == 2 + len(s) and all(any(ln.startswith(n + " ") for ln in lines)
                                             for n in s)
    assert [Bn._compile_key(sc) for _, sc, _ in Bn.SCHEMES] == [
        "native_implicitfast", "native_implicitfast", "coupled", "reference"]
    assert [Bn._compile_key(dataclasses.replace(sc, step="adaptive"))
            for _, sc, _ in Bn.SCHEMES[2:]] == ["coupled_adaptive", "reference_adaptive"]


@pytest.mark.slow
def test_the_parts_are_timed_and_the_located_step_is_accounted_for(monkeypatch):
    """Each part of the default's loop, timed alone in the same repeats as bare RK4; the
    accounting splits the loop's own step into its parts (by subtraction). Slow: the
    parts' kernels compile the loop's step again (about a minute)."""
    from taga_mj import bench_parts as BP
    monkeypatch.setattr(Bn, "pin_to_one_core", lambda: None)
    p = Bn.run_parts("default", repeats=2, calls=50, say=lambda s: None)["parts"]
    assert set(p["us_per_call"]) == {k for k, _ in BP.PARTS}
    for name, runs in p["us_per_call_repeats"].items():
        assert len(runs) == 2 and all(u > 0 for u in runs), name
    us, a = p["us_per_call"], p["located_step_accounting_us"]
    assert a["mj_forward_x4"] == 4 * us["mj_forward"]
    assert sum(a.values()) == pytest.approx(us["loop_located"])
    lines = BP.table(p)
    assert len(lines) == 2 + len(BP.PARTS) + 1 and "a located step" in lines[-1]
