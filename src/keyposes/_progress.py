"""The one progress line on stderr, shared by the command line and batch runs.

On a terminal the line is redrawn in place, and a timer thread redraws it every ``tick``
seconds, so the elapsed time keeps counting while a kernel runs (the kernels release the GIL)
and a long step never looks hung. Off a terminal nothing is drawn, or, with
``piped_lines=True``, one line per tenth of the work (batch runs in logs).

The label can change while the line is shown (``relabel``): the command line says
"compiling (first run only)" while Numba compiles a kernel (:func:`compile_watch`).

Progress from inside a kernel: a **counter** is an int64 array of shape (2,), ``[done,
total]``, in units the kernel chooses (rows of a table, columns of a DP sweep). The kernel
sets ``total`` (or its caller does, before the call) and raises ``done`` as it goes, never
past ``total``; it is the only writer. A parallel loop gives each task its own counter (the
rows of a ``(T, 2)`` array, :func:`keyposes._tasks.counters`), so no two threads write one
slot, and the reader sums them. The reader, on another thread while the kernel runs (it
releases the GIL), takes ``done / total`` without a lock: an aligned int64 is read whole, and
a stale value only draws an older bar. :func:`keyposes._tasks.run_tasks` runs kernels on
threads and passes their counters to a ``progress(done, total)`` hook every
``_tasks.POLL`` seconds; the error table and the band table count rows this way.
"""

from __future__ import annotations

import contextlib
import shutil
import sys
import threading
import time

WIDTH = 24


class ProgressLine:
    """``label [#####-----] 12.3 s, detail`` on ``stream`` (default: stderr).

    Parameters
    ----------
    label : str
        What runs, e.g. ``"keyposes: analysing 2752 frames"``.
    stream : file, optional
        Default ``sys.stderr`` (looked up when the line starts).
    enabled : bool
        False draws nothing at all (``--quiet``).
    show_after : float
        Seconds before the line first appears; quick steps draw nothing.
    tick : float or None
        Seconds between the timer's redraws on a terminal; None: no timer thread.
    piped_lines : bool
        Off a terminal, write one line per tenth of the work instead of nothing.
    """

    def __init__(self, label, *, stream=None, enabled=True, show_after=0.0, tick=0.5,
                 piped_lines=False):
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.tty = enabled and bool(getattr(self.stream, "isatty", lambda: False)())
        self.show_after = show_after
        self.tick = tick
        self.piped_lines = piped_lines
        self.fraction = None  # None: no measure of the work done, only the time
        self.detail = ""
        self.drawn = False
        self.last_decile = -1
        self.start = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._timer = None

    # -- life cycle -------------------------------------------------------------------------

    def __enter__(self):
        self.start = time.perf_counter()
        if self.tty and self.tick:
            self._timer = threading.Thread(target=self._run_timer, daemon=True,
                                           name="keyposes-progress")
            self._timer.start()
        self.draw()
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(done=exc_type is None)
        return False

    def close(self, *, done=True):
        """Stop the timer; a shown line ends full (``done``) or as it was, then a newline."""
        self._stop.set()
        if self._timer is not None:
            self._timer.join()
            self._timer = None
        if done and self.fraction is not None:
            self.fraction = 1.0
        with self._lock:
            if self.tty and self.drawn:
                self._write(end="\n")
                self.drawn = False

    def _run_timer(self):
        while not self._stop.wait(self.tick):
            self.draw()

    # -- what the caller reports ------------------------------------------------------------

    def update(self, fraction=None, detail=None):
        """The share of the work done (0..1, or None if unknown) and an optional detail."""
        if fraction is not None:
            self.fraction = min(max(float(fraction), 0.0), 1.0)
        if detail is not None:
            self.detail = detail
        self.draw()

    def relabel(self, label):
        self.label = label
        self.draw(force=True)

    def message(self, text):
        """A line of its own above the progress line (which is drawn again below it)."""
        if not self.enabled:
            return
        with self._lock:
            if self.tty:
                self.stream.write("\r\x1b[K" + text + "\n")
                self.stream.flush()
                self.drawn = False
            else:
                self.stream.write(text + "\n")
                self.stream.flush()
        self.draw(force=True)

    # -- drawing ------------------------------------------------------------------------------

    def elapsed(self):
        return 0.0 if self.start is None else time.perf_counter() - self.start

    def _text(self, columns=None):
        """The line; a bar narrowed (down to 6 cells) to fit ``columns`` when given."""
        bar = WIDTH
        while True:
            parts = [self.label]
            if self.fraction is not None:
                filled = int(round(bar * self.fraction))
                parts.append(f"[{'#' * filled}{'-' * (bar - filled)}]")
            parts.append(f"{self.elapsed():.1f} s")
            text = " ".join(parts) + (f", {self.detail}" if self.detail else "")
            if columns is None or len(text) < columns or bar <= 6:
                return text
            bar = max(6, bar - (len(text) - columns + 1))

    def _write(self, end=""):
        columns = shutil.get_terminal_size((80, 24)).columns
        text = self._text(columns)
        self.stream.write(f"\r\x1b[K{text[: max(columns - 1, 10)]}{end}")
        self.stream.flush()

    def draw(self, *, force=False):
        if not self.enabled or self.start is None:
            return
        with self._lock:
            if self.tty:
                if force or self.drawn or self.elapsed() >= self.show_after:
                    self._write()
                    self.drawn = True
            elif self.piped_lines and self.fraction is not None:
                decile = int(10 * self.fraction)
                if decile > self.last_decile:
                    self.last_decile = decile
                    self.stream.write(self._text() + "\n")
                    self.stream.flush()


@contextlib.contextmanager
def compile_watch(on_start, on_end):
    """Call ``on_start()`` when Numba starts compiling (a kernel not in its cache) and
    ``on_end(seconds)`` when the outermost compilation ends; loads from the cache are silent.

    Uses Numba's event API (``numba.core.event``, event ``"numba:compile"``, sent only on a
    cache miss).
    """
    from numba.core import event

    class Watch(event.Listener):
        depth = 0
        began = 0.0

        def on_start(self, ev):
            if self.depth == 0:
                self.began = time.perf_counter()
                on_start()
            self.depth += 1

        def on_end(self, ev):
            self.depth -= 1
            if self.depth == 0:
                on_end(time.perf_counter() - self.began)

    with event.install_listener("numba:compile", Watch()):
        yield
