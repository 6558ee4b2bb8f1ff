"""Notes and the progress bar on stderr, and the one-line failure message."""

from __future__ import annotations

import shutil
import sys
import time

PROG = "keyposes"
# Progress is drawn for steps expected to take at least this long (or that report progress).
PROGRESS_MIN_SECONDS = 1.0


class Console:
    """Notes and progress on stderr: notes unless --quiet, progress only on a terminal."""

    def __init__(self, quiet):
        self.quiet = quiet
        stream = sys.stderr
        self.tty = (not quiet) and hasattr(stream, "isatty") and stream.isatty()

    def note(self, message):
        if not self.quiet:
            print(f"{PROG}: {message}", file=sys.stderr, flush=True)

    def phase(self, label, expected=None):
        """A progress line for one step; ``expected`` is its estimated time in seconds."""
        return _Phase(self, label, expected)


class _Phase:
    """One step of the work, drawn as a line with a bar on a terminal.

    The exact method's Numba kernels hold the GIL, so its bar can only be drawn when the step
    starts and when it ends; the long-take methods report their progress (``update``) and
    the bar fills as they go.
    """

    WIDTH = 24

    def __init__(self, console, label, expected=None):
        self.console = console
        self.label = label
        self.last = 0.0
        # Quick steps draw nothing: shown from the start when expected to take a while, or
        # as soon as progress reports come in.
        self.shown = expected is None or expected >= PROGRESS_MIN_SECONDS

    def _draw(self, fraction, end=""):
        if not (self.console.tty and self.shown):
            return
        filled = int(round(self.WIDTH * min(max(fraction, 0.0), 1.0)))
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        elapsed = time.perf_counter() - self.start
        line = f"{PROG}: {self.label} [{bar}] {elapsed:.1f} s"
        width = shutil.get_terminal_size((80, 24)).columns
        sys.stderr.write(f"\r\x1b[K{line[: max(width - 1, 10)]}{end}")
        sys.stderr.flush()

    def __enter__(self):
        self.start = time.perf_counter()
        self._draw(0.0)
        return self

    def update(self, done, total):
        """Progress hook ``(done, total)`` for the library's long-take methods."""
        now = time.perf_counter()
        if not self.shown and now - self.start >= PROGRESS_MIN_SECONDS:
            self.shown = True
        if now - self.last >= 0.1 and total:
            self.last = now
            self._draw(done / total)

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self._draw(1.0, "\n")
        elif self.console.tty and self.shown:
            sys.stderr.write("\n")
        return False


def fail(message, console):
    # Errors are printed even with --quiet: the exit status alone does not say what failed.
    if console.tty:
        sys.stderr.write("\r\x1b[K")
    print(f"{PROG}: {' '.join(str(message).split())}", file=sys.stderr, flush=True)
