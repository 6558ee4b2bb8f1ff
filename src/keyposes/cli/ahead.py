"""A first run's imports done ahead, in a child process, while this one compiles the kernels.

A first ``keyposes demo`` in a fresh environment spends seconds that a second run does not,
besides Numba compiling the kernels: Python compiling the bytecode of what it imports for the
first time (uv, like ``pip install --no-compile``, installs none), matplotlib's most of all,
and matplotlib building its font cache. The lazy DP's compilation holds one core for several
seconds in Python (Numba's compiler), so a thread cannot use another core meanwhile (and two
threads importing at once can deadlock on Ctrl-C); a child process can. Started at the
command's first compilation, it imports matplotlib and :mod:`keyposes.plot` (what the picture
imports after the analysis), compiles ``dp.accumulate`` into Numba's cache (the diagram's
kernel, needed after the DP), and exits. The files it writes (bytecode, the font cache,
Numba's cache) are those this process would write, each written whole (to a new file then
renamed, or under a lock file), so a result never depends on the child: the command only
finds them ready, or writes them itself if the child is not done.

It starts only where it helps: a command that draws, whose kernels are compiled (not loaded
from the cache), on a POSIX machine with a core to spare (:func:`core_to_spare`), when Python
writes bytecode (not under ``PYTHONDONTWRITEBYTECODE``) and matplotlib's is not written yet
(:func:`wanted`). It runs at a lower priority (``NICE``), prints nothing (its output goes to
``/dev/null``), sits in a session of its own (a Ctrl-C at the terminal goes to the command,
not to it), and never outlives the command: :func:`ahead` stops it on the way out, and it
stops by itself once the command's end of its stdin pipe closes (the command killed).
"""

from __future__ import annotations

import contextlib
import os
import sys

# The child's priority below the command's: it takes a core that nothing else wants, not the
# compiler's (CFS gives a task at nice 10 about a tenth of a core it has to share).
NICE = 10
# Seconds the command waits for a stopped child before it kills it.
STOP_WAIT = 2.0


@contextlib.contextmanager
def ahead(console, drawing):
    """Run a command's block with ``console.on_compile`` set so that its first Numba
    compilation starts the child, if ``drawing`` (the command writes a picture) and
    :func:`wanted`; the child is stopped when the block ends, however it ends."""
    first = FirstRun(drawing)
    console.on_compile = first.on_compile
    try:
        yield first
    finally:
        console.on_compile = None
        first.close()


class FirstRun:
    """One command's child: started at the command's first compilation, stopped at its end."""

    def __init__(self, drawing):
        self.drawing = drawing
        self.asked = False
        self.child = None

    def on_compile(self):
        if not self.asked:
            self.asked = True
            if self.drawing and wanted():
                self.child = start()

    def close(self):
        if self.child is not None:
            stop(self.child)
            self.child = None


def wanted():
    """True on a first run where a child can help: see the module's docstring."""
    if os.name != "posix" or sys.dont_write_bytecode or not sys.executable:
        return False
    if not core_to_spare():
        return False
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")  # looked up, not imported
    if spec is None or not spec.origin:
        return False
    try:
        pyc = importlib.util.cache_from_source(os.path.join(os.path.dirname(spec.origin),
                                                            "figure.py"))
    except NotImplementedError:  # no bytecode cache in this Python
        return False
    return not os.path.exists(pyc) and _writable(os.path.dirname(pyc))


def core_to_spare():
    """Two cores or more, and the load average (1 minute) below cores - 1: a core that has
    been idle. On a busy machine the child would take a share of the compiler's core: on this
    project's 2-core machine at load 2.2-2.7 the first demo took 27.7-31.6 s with it against
    23.6-30.8 s without."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    try:
        load = os.getloadavg()[0]
    except OSError:  # not known here
        load = 0.0
    return (cores or 1) >= 2 and load < (cores or 1) - 1


def _writable(folder):
    """Whether ``folder`` exists and is writable, or can be created (a read-only install
    never gets its bytecode: a child would start on every run)."""
    while not os.path.isdir(folder):
        parent = os.path.dirname(folder)
        if parent == folder:
            return False
        folder = parent
    return os.access(folder, os.W_OK)


def start():
    """The child process, started (see :func:`child`), or None if it cannot be."""
    import subprocess

    env = dict(os.environ)
    # The same modules as this process: its search path first (the child's would start with
    # the current folder, this one's with the script's).
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    try:
        return subprocess.Popen(
            [sys.executable, "-c", "from keyposes.cli.ahead import child; child()"],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=env, start_new_session=True,
        )
    except OSError:  # no process to spare: the command does it all itself, as without one
        return None


def stop(child):
    """Stop the child if it still runs (SIGTERM: it unwinds, releasing matplotlib's lock
    file if it holds it; killed after ``STOP_WAIT`` seconds) and reap it."""
    import subprocess

    try:
        if child.poll() is None:
            child.terminate()
            try:
                child.wait(STOP_WAIT)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()
    finally:
        child.stdin.close()


def child():
    """The child's work (``python -c "from keyposes.cli.ahead import child; child()"``)."""
    import signal
    import threading

    signal.signal(signal.SIGTERM, _exit)
    threading.Thread(target=_exit_with_parent, daemon=True).start()
    os.nice(NICE)
    _picture()
    _kernels()


def _exit(signum, frame):
    raise SystemExit(0)


def _exit_with_parent():
    """End the child once the command has ended: its stdin reaches end of file. (SIGTERM to
    the main thread, which interrupts a wait it may be in and runs :func:`_exit`.)"""
    import signal
    import threading

    with contextlib.suppress(OSError):
        while os.read(0, 4096):
            pass
    signal.pthread_kill(threading.main_thread().ident, signal.SIGTERM)


def _kernels():
    """numba, what its first compilation loads, and the diagram's kernel in the cache (the
    types the diagram calls it with: dp.py's uint16 back-pointers, see selection.py)."""
    import numpy as np

    from keyposes._kernels.dp import accumulate

    accumulate(np.zeros((3, 3), np.uint16), 2, np.array([2]), np.ones(1), np.zeros(3), 0,
               False)


def _picture():
    """matplotlib (its font cache built on import), keyposes.plot and what writing a PNG
    imports. Drawing a small picture here would also import the few modules that only a
    draw does, but it costs ~0.5 s of what a process pays once (fonts loaded, caches in
    memory), which this one would waste."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import PIL.Image

    import keyposes.plot  # noqa: F401
    from keyposes.plot._axes import mpl_figure

    mpl_figure()
    PIL.Image.preinit()  # the format plugins that saving a PNG loads
