"""The one-line progress bar of a batch of runs (a sweep's points, a search's
evaluations) on stderr: ``done`` of ``total``, the rate and the ETA of this session, the
errors, and what the caller adds (a search's generation and best objective).

On a terminal the line is rewritten in place at each :meth:`Progress.update`; elsewhere
(a log) a line is written at each tenth of the total (``per_tenth``, a sweep) or at each
:meth:`Progress.log` (a search, once a generation)."""

from __future__ import annotations

import sys
import time


def duration_text(s: float) -> str:
    """``m:ss`` (``h:mm:ss`` from an hour on) of ``s`` seconds."""
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def progress_line(done: int, total: int, new: int, elapsed: float, errors: int = 0,
                  label: str = "sweep") -> str:
    """The progress bar: ``done`` of ``total`` runs, ``new`` of them in ``elapsed``
    seconds of this session (the rate and the ETA come from those)."""
    frac = done / total if total else 1.0
    filled = int(20 * frac)
    line = f"{label} [{'#' * filled}{'.' * (20 - filled)}] {done}/{total} {100 * frac:5.1f}%"
    if new > 0 and elapsed > 0:
        rate = new / elapsed
        line += f"  {60 * rate:.1f} runs/min  ETA {duration_text((total - done) / rate)}"
    if errors:
        line += f"  {errors} error{'s' if errors > 1 else ''}"
    return line


class Progress:
    """The bar of ``total`` runs, ``done`` of them finished before this session (see the
    module docstring). ``label`` starts the line; ``enabled=False`` writes nothing."""

    def __init__(self, total: int, done: int = 0, *, label: str = "sweep",
                 per_tenth: bool = True, enabled: bool = True, stream=None):
        self.total, self.done, self.start = total, done, done
        self.errors = 0
        self.label, self.per_tenth, self.enabled = label, per_tenth, enabled
        self.stream = stream if stream is not None else sys.stderr
        self.tty = enabled and getattr(self.stream, "isatty", lambda: False)()
        self.t0 = time.perf_counter()
        self._tenth = -1
        self._open = False

    def line(self, extra: str = "") -> str:
        """The bar now, ``extra`` appended."""
        return progress_line(self.done, self.total, self.done - self.start,
                             time.perf_counter() - self.t0, self.errors, self.label) + extra

    def update(self, error: bool = False, extra: str = "") -> None:
        """One more run finished (``error``: it failed); :meth:`show`."""
        self.done += 1
        self.errors += bool(error)
        self.show(extra)

    def show(self, extra: str = "") -> None:
        """The line rewritten on a terminal; elsewhere written when a new tenth of the
        total is reached (``per_tenth``)."""
        if not self.enabled:
            return
        if self.tty:
            self.stream.write(f"\r{self.line(extra)}\x1b[K")
            self._open = True
        elif self.per_tenth:
            tenth = 10 * self.done // max(self.total, 1)
            if tenth == self._tenth:
                return
            self._tenth = tenth
            self.stream.write(self.line(extra) + "\n")
        else:
            return
        self.stream.flush()

    def log(self, extra: str = "") -> None:
        """A line of the log (off a terminal; on one the bar is rewritten anyway)."""
        if self.enabled and not self.tty:
            self.stream.write(self.line(extra) + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the rewritten line (on a terminal)."""
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False
