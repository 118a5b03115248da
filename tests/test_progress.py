"""The progress bar of sweeps and searches (taga_mj.studies.progress): rewritten in place
on a terminal, a line per tenth (a sweep) or per call of log (a search) elsewhere."""

from __future__ import annotations

import io

from taga_mj.studies.progress import Progress, duration_text


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_duration_text():
    assert duration_text(59.6) == "1:00" and duration_text(3725) == "1:02:05"


def test_on_a_terminal_the_line_is_rewritten_and_closed_once():
    out = Terminal()
    bar = Progress(4, label="tune", per_tenth=False, stream=out)
    for k in range(4):
        bar.update(error=k == 1, extra=f"  gen {k // 2}")
    bar.close()
    bar.close()
    text = out.getvalue()
    assert text.count("\r") == 4 and text.endswith("\x1b[K\n")
    last = text.split("\r")[-1]
    assert last.startswith("tune [####################] 4/4 100.0%")
    assert "1 error  gen 1" in last and "runs/min" in last


def test_off_a_terminal_a_search_logs_only_when_asked():
    out = io.StringIO()
    bar = Progress(6, 3, label="tune", per_tenth=False, stream=out)
    for _ in range(3):
        bar.update(extra="  gen 1")
    assert out.getvalue() == ""
    bar.log("  gen 2  best 0.5")
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tune [####################] 6/6 100.0%")
    assert lines[0].endswith("  gen 2  best 0.5")


def test_disabled_writes_nothing():
    out = Terminal()
    bar = Progress(2, enabled=False, stream=out)
    bar.show()
    bar.update()
    bar.log()
    bar.close()
    assert out.getvalue() == "" and bar.done == 1
