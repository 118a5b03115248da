"""The README's Python examples run as written, print what their comments say, and write
folders the command line reads."""

import contextlib
import io
import os
import re
from pathlib import Path

import pytest

from taga_mj.analysis import resim
from taga_mj.analysis.run import load_run

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M)


def _run(code: str, where: Path) -> str:
    """``code`` run as a script in the folder ``where``; what it printed."""
    out = io.StringIO()
    old = os.getcwd()
    os.chdir(where)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, str(README), "exec"), {"__name__": "__main__"})
    finally:
        os.chdir(old)
    return out.getvalue()


def test_the_readme_has_its_examples():
    blocks = _blocks()
    assert len(blocks) >= 4
    assert "write_run(" in blocks[0] and "Schedule(" in blocks[1]


def test_the_first_example_prints_its_comment_and_its_folder_is_one_the_cli_reads(tmp_path):
    """The API example: the walk its comment quotes, and a run folder from which the
    command line rebuilds the run's engine (the result carries its scheme)."""
    code = _blocks()[0]
    quoted = re.search(r"# (walking [\d.]+ [\d.]+)", code).group(1).split()
    printed = _run(code, tmp_path).split()
    assert printed[0] == quoted[0]
    assert float(printed[1]) == pytest.approx(float(quoted[1]), abs=5e-4)
    assert float(printed[2]) == pytest.approx(float(quoted[2]), abs=5e-5)
    run = load_run(tmp_path / "renders" / "u0-6.5")
    assert run.metrics["mode"] == "coupled"
    assert resim.make_engine(run).name == run.metrics["engine"] == "mujoco_coupled"


@pytest.mark.slow
def test_the_schedule_and_experiment_examples_run(tmp_path):
    printed = _run(_blocks()[1], tmp_path)
    assert printed.startswith("completed ")
    printed = _run(_blocks()[2], tmp_path).split()
    assert printed[0] in ("True", "False")
    assert (tmp_path / "renders" / "experiments" / "my-push").is_dir()


@pytest.mark.slow
def test_the_sweep_example_runs(tmp_path):
    _run(_blocks()[3], tmp_path)
    assert (tmp_path / "renders" / "sweep").is_dir()
