"""The command line: help, refusal of bad input with nothing written, a short run."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from taga_mj.cli import build_parser, main


#: The commands of ``taga-mj`` (README, "The command line").
COMMANDS = ("walk", "tune", "sweep", "experiment", "figures", "report", "view", "render",
            "compare-engines", "bench", "config")


def test_help_lists_the_commands():
    out = subprocess.run([sys.executable, "-m", "taga_mj.cli", "--help"],
                         capture_output=True, text=True, check=True).stdout
    for cmd in ("walk", "compare-engines", "config"):
        assert cmd in out
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert tuple(sub.choices) == COMMANDS
    listed = out.split("COMMAND", 1)[1]
    for cmd in COMMANDS:                       # each with its one-line help
        assert re.search(rf"^\s+{re.escape(cmd)}\s+\S", listed, re.M), cmd


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        main([*argv, "--help"])
    assert e.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("argv, options", [
    (["walk"], ("--config", "--set", "--engine {mujoco,reference}", "--mode {native,coupled}",
                "--integrator {rk4,implicitfast}", "--switching {held,located}", "--rk",
                "--contact {paper,mujoco}", "--controller {neural,passive}", "--duration",
                "--out", "--resume", "--video")),
    (["render"], ("--run", "--out", "--width", "--height", "--fps", "--speed", "--start",
                  "--duration", "--no-overlay")),
    (["experiment"], ("--jobs", "--dask", "--resume", "--out", "--set", "--config")),
    (["tune"], ("{paper,human,initiation,stop}", "--setting", "--spreads", "--rest", "--resample",
                "--phase-spread", "--tiebreak", "--check", "--settings", "--toml", "--out", "--evaluations", "--seed", "--groups", "--jobs",
                "--dask", "--resume", "--popsize", "--sigma0", "--integrator {rk4,implicitfast}",
                "--duration", "--start", "--switching {held,located}", "--quiet")),
    (["sweep"], ("SWEEP.toml", "--out", "--jobs", "--dask", "--resume", "--quiet")),
])
def test_each_commands_help_lists_its_options(argv, options, capsys):
    out = _help(argv, capsys)
    assert out.startswith(f"usage: taga-mj {argv[0]}")
    for opt in options:
        assert opt in out, opt


def test_bad_set_is_refused_and_nothing_is_written(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["walk", "--set", "body.m_H=-3", "--out", str(out)]) == 2
    assert "body.m_H" in capsys.readouterr().err
    assert not out.exists()


def test_passive_walk_falls_and_writes_results(tmp_path):
    out = tmp_path / "run"
    assert main(["walk", "--controller", "passive", "--engine", "reference",
                 "--duration", "1.5", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "fell" and 0.2 < m["t_fall"] < 1.5
    assert m["config"]["body"]["m_H"] == 38.0
    tr = np.load(out / "trajectory.npz")
    assert tr["q"].shape[1] == 24 and tr["t"][-1] == pytest.approx(m["t_end"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left


def test_config_command_prints_overrides(capsys):
    assert main(["config", "--set", "rhythmic.p5=16", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rhythmic"]["p5"] == 16.0


def test_view_without_a_display_says_so(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "--duration", "0.1"]) == 1
    assert "display" in capsys.readouterr().err


def test_outputs_are_readable_by_others(tmp_path):
    import os
    import stat
    from taga_mj.files import save_json
    old = os.umask(0o022)
    try:
        save_json(tmp_path / "m.json", {"a": 1})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m.json").stat().st_mode) == 0o644


def test_contact_mode_is_recorded_and_impossible_combinations_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["walk", "--contact", "mujoco", "--duration", "0.2", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["contact"] == "mujoco" and m["mode"] == "coupled"    # the default on either
    bad = tmp_path / "bad"
    # mj_step's own contact switches inside the step, where it cannot be located
    assert main(["walk", "--contact", "mujoco", "--mode", "native", "--out", str(bad)]) == 2
    assert "--switching held" in capsys.readouterr().err
    assert main(["walk", "--contact", "mujoco", "--engine", "reference", "--out", str(bad)]) == 2
    assert "--contact mujoco" in capsys.readouterr().err
    assert not bad.exists()


def test_walk_interrupted_keeps_what_was_run(tmp_path):
    """Ctrl-C during `taga-mj walk`: exit 130, outputs written and marked interrupted,
    resumable from state.npz."""
    import json
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "w"
    p = subprocess.Popen([sys.executable, "-m", "taga_mj.cli", "walk", "--duration", "600",
                          "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    deadline = time.time() + 120
    err = ""
    while time.time() < deadline:            # wait for the first progress line
        line = p.stderr.readline()
        err += line
        if "x_pelvis" in line:
            break
    p.send_signal(signal.SIGINT)
    rest_out, rest_err = p.communicate(timeout=120)
    assert p.returncode == 130, err + rest_err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "interrupted" and 0 < m["t_end"] < 600
    assert "interrupted at t =" in rest_err and "--resume" in rest_err
    assert (out / "state.npz").is_file() and (out / "trajectory.npz").is_file()
    from taga_mj.analysis.run import load_run
    from taga_mj.sim.simulate import read_state
    st = read_state(out / "state.npz", 28)               # resumable: the neural controller's
    run = load_run(out)
    assert run.t[-1] == m["t_end"]
    # the loop stops between chunks, at a record time: the trajectory ends at the state
    assert run.t[-1] == st.t and run.q[-1].tobytes() == st.q.tobytes()
    assert m["config"]["name"] == "default" and m["controller"] == "neural"


@pytest.mark.parametrize("argv, expect", [
    (["walk", "--duration", "0.1", "--out", "{f}"], "is an existing file, not a folder"),
    (["walk", "--duration", "0.1", "--out", "{f}/sub"], "is a file, not a folder"),
    (["experiment", "push", "--out", "{f}"], "is an existing file, not a folder"),
    (["experiment", "push", "--config", "default", "--out", "{d}/x"],
     "--config: an experiment file names its configuration"),
    (["experiment", "curves", "--config", "default", "--out", "{d}/x"],
     "--config: the curves analysis does not take it"),
    (["experiment", "floquet", "--config", "nosuch", "--out", "{d}/x"],
     "unknown configuration 'nosuch'"),
    (["walk", "--engine", "reference", "--mode", "coupled", "--out", "{d}/x"],
     "--mode coupled: means nothing for --engine reference"),
    (["walk", "--engine", "reference", "--contact", "mujoco", "--out", "{d}/x"],
     "--contact mujoco: means nothing"),
    (["walk", "--mode", "coupled", "--integrator", "implicitfast", "--out", "{d}/x"],
     "--integrator implicitfast: means nothing for --mode coupled"),
    (["walk", "--duration", "0.1", "--resume", "{d}/trunc.npz", "--out", "{d}/x"],
     "is not a taga-mj state file"),
    (["report", "--run", "{d}/badjson"], "metrics.json: not valid JSON"),
    (["figures", "--run", "{d}/badnpz"], "trajectory.npz: not a readable .npz file"),
    (["report", "--run", "{d}/foreign"], "not a taga-mj trajectory"),
    (["render", "--run", "{d}/badjson", "--out", "{d}/v.mp4"], "metrics.json: not valid JSON"),
    (["render", "--run", "{d}/badjson", "--out", "{d}"], "is a folder, give a file name"),
])
def test_bad_paths_and_options_give_one_line(tmp_path, capsys, argv, expect):
    """Unwritable outputs, damaged inputs and options that mean nothing for the engine:
    one line naming the path or option (exit 2), never a traceback, nothing written."""
    import numpy as np
    f = tmp_path / "afile"
    f.write_text("x")
    (tmp_path / "trunc.npz").write_bytes(b"PK\x03\x04 truncated")
    for name, traj, metrics in (("badjson", True, "{not json"), ("badnpz", False, "{}"),
                                ("foreign", None, "{}")):
        d = tmp_path / name
        d.mkdir()
        (d / "metrics.json").write_text(metrics)
        if traj is None:
            np.savez(d / "trajectory.npz", a=np.zeros(3))
        elif traj:
            np.savez(d / "trajectory.npz", t=np.zeros(2), q=np.zeros((2, 24)),
                     qd=np.zeros((2, 24)), F_g=np.zeros((2, 4, 2)))
        else:
            (d / "trajectory.npz").write_bytes(b"PK\x03\x04 truncated")
    args = [a.format(f=f, d=tmp_path) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_unwritable_output_folder(tmp_path, monkeypatch, capsys):
    import os
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p).endswith("ro") else
                        real(p, mode))
    assert main(["walk", "--duration", "0.1", "--out", str(tmp_path / "ro")]) == 2
    assert "is not writable" in capsys.readouterr().err


def test_a_bad_mujoco_gl_is_one_line_and_exit_2(tmp_path):
    """taga_mj.entry (the console script): mujoco's import raises on a MUJOCO_GL it does
    not know; the command says so in one line, names the allowed values, exits 2 and
    writes nothing."""
    import os
    import subprocess
    import sys

    from taga_mj.entry import mujoco_gl_problem

    assert mujoco_gl_problem({"MUJOCO_GL": "egl"}, "Linux") is None
    assert mujoco_gl_problem({}, "Linux") is None
    assert "cgl" in mujoco_gl_problem({"MUJOCO_GL": "egl"}, "Darwin")
    code = ("from taga_mj.entry import main; raise SystemExit(main(['walk', '--duration', "
            f"'0.1', '--out', {str(tmp_path / 'w')!r}]))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "MUJOCO_GL": "nonsense"}, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines() == [p.stderr.strip()]
    assert "MUJOCO_GL='nonsense'" in p.stderr and "osmesa" in p.stderr
    assert not (tmp_path / "w").exists()


def test_a_run_too_long_for_memory_is_refused_before_anything_is_made(tmp_path, capsys):
    """--duration 1e9: a walk's records, written as it goes, would not fit on the disk
    (named and refused with exit 2 before the output folder is made); a run kept in
    memory (simulate without a sink) is refused for its size in memory, not with a
    numpy allocation traceback (tests/test_run_files.py: the disk's free space)."""
    from taga_mj.cli import main
    from taga_mj.config.load import load_config
    from taga_mj.errors import ConfigError
    from taga_mj.model.neural.controller import NeuralController
    from taga_mj.sim import simulate as S
    from taga_mj.sim.engines.factory import make_engine

    out = tmp_path / "long"
    assert main(["walk", "--duration", "1e9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--duration 1e+09 s: writing its trajectory takes up to" in err and "TiB" in err
    assert not out.exists()
    cfg = load_config("default")
    with pytest.raises(ConfigError, match=r"its records take .* TiB .* half of this machine"):
        S.simulate(make_engine(cfg), NeuralController(cfg), 1e9)
    assert S.record_bytes(120.0, 0.005, 28) > 1.99 * S.record_bytes(60.0, 0.005, 28)


def test_a_state_resumed_under_another_configuration_says_which_it_continues_with(
        tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["walk", "--duration", "0.2", "--out", str(out)]) == 0
    capsys.readouterr()
    state = str(out / "state.npz")
    assert main(["walk", "--duration", "0.1", "--resume", state, "--out",
                 str(tmp_path / "b")]) == 0
    assert "--resume:" not in capsys.readouterr().err          # the same configuration
    assert main(["walk", "--duration", "0.1", "--resume", state, "--config", "paper",
                 "--out", str(tmp_path / "c")]) == 0
    err = capsys.readouterr().err
    assert ("the state was written under configuration 'default'; the run continues "
            "under 'paper'") in err
    assert "impedance.pi3 8000.0 -> 800.0" in err and "rhythmic.p12 0.3 -> 3.0" in err
