"""Notes and the progress line on stderr, and the one-line failure message."""

from __future__ import annotations

import contextlib
import sys

from keyposes._progress import ProgressLine, compile_watch

PROG = "keyposes"
# A step's progress line appears once the step has run this long (quick steps draw nothing),
# or from the start when it is expected to take at least this long.
PROGRESS_MIN_SECONDS = 1.0
COMPILING = "compiling (first run only)"


class Console:
    """Notes and progress on stderr: notes unless --quiet, progress only on a terminal."""

    def __init__(self, quiet):
        self.quiet = quiet
        stream = sys.stderr
        self.tty = (not quiet) and hasattr(stream, "isatty") and stream.isatty()
        self.deferred = []
        self.compiled = 0  # kernels compiled (cache misses) in this command, and how long
        self.compile_seconds = 0.0
        self.on_compile = None  # called as a compilation starts (cli/ahead.py)

    def note(self, message):
        if not self.quiet:
            print(f"{PROG}: {message}", file=sys.stderr, flush=True)

    def note_at_end(self, message):
        """A note printed when the command has succeeded (a failure is then its one line)."""
        if message not in self.deferred:
            self.deferred.append(message)

    def flush_deferred(self):
        for message in self.deferred:
            self.note(message)
        self.deferred.clear()

    def phase(self, label, expected=None):
        """A progress line for one step; ``expected`` is its estimated time in seconds."""
        return Phase(self, label, expected)


class Phase(ProgressLine):
    """One step of the work, drawn as a line with a bar on a terminal.

    The elapsed time ticks while the kernels run; the long-take methods report their progress
    (:meth:`hook`) and the bar fills as they go. While Numba compiles a kernel (a first run,
    or a changed kernel) the line says so (:meth:`watch_compiling`).
    """

    def __init__(self, console, label, expected=None):
        soon = expected is None or expected >= PROGRESS_MIN_SECONDS
        super().__init__(f"{PROG}: {label}", stream=sys.stderr, enabled=console.tty,
                         show_after=0.0 if soon else PROGRESS_MIN_SECONDS)
        self.console = console
        self.base_label = self.label
        self.fraction = 0.0
        self.compile_seconds = 0.0
        self.compiled = 0  # kernels compiled (not loaded from the cache) during the step

    def hook(self, done, total):
        """Progress hook ``(done, total)`` for the library's long-take methods."""
        if total:
            self.update(done / total)

    @contextlib.contextmanager
    def watch_compiling(self):
        """Say "compiling (first run only)" while Numba compiles; add up the seconds."""

        def started():
            self.relabel(f"{self.base_label}: {COMPILING}")
            if self.console.on_compile is not None:
                self.console.on_compile()

        def ended(seconds):
            self.compile_seconds += seconds
            self.compiled += 1
            self.console.compiled += 1
            self.console.compile_seconds += seconds
            self.detail = f"compiled in {self.compile_seconds:.1f} s (first run only)"
            self.relabel(self.base_label)

        with compile_watch(started, ended):
            yield self


def fail(message, console):
    # Errors are printed even with --quiet: the exit status alone does not say what failed.
    if console.tty:
        sys.stderr.write("\r\x1b[K")
    print(f"{PROG}: {' '.join(str(message).split())}", file=sys.stderr, flush=True)
