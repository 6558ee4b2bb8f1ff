"""The first run's child process (keyposes.cli.ahead): when it starts, what it writes, and
that it never outlives the command, Ctrl-C included."""

import importlib.machinery
import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from keyposes.cli import ahead

SRC = str(Path(ahead.__file__).parents[2])
pytestmark = pytest.mark.skipif(os.name != "posix", reason="the child runs on POSIX only")


@pytest.fixture
def fake_matplotlib(tmp_path, monkeypatch):
    """A 'matplotlib' package in tmp_path whose bytecode is not written; returns the path of
    the bytecode file wanted() looks for. Python writes bytecode; a core is to spare."""
    pkg = tmp_path / "site" / "matplotlib"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "figure.py").write_text("")
    spec = importlib.machinery.ModuleSpec("matplotlib", None, origin=str(pkg / "__init__.py"))
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: spec if name == "matplotlib" else real(name, *a))
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    monkeypatch.setattr(sys, "pycache_prefix", None)
    monkeypatch.setattr(ahead, "core_to_spare", lambda: True)
    return Path(importlib.util.cache_from_source(str(pkg / "figure.py")))


def test_wanted_on_a_first_run_only(fake_matplotlib, monkeypatch):
    assert ahead.wanted()
    fake_matplotlib.parent.mkdir()
    fake_matplotlib.write_bytes(b"")  # matplotlib's bytecode exists: not a first run
    assert not ahead.wanted()


def test_not_wanted_without_bytecode_writes(fake_matplotlib, monkeypatch):
    monkeypatch.setattr(sys, "dont_write_bytecode", True)  # PYTHONDONTWRITEBYTECODE
    assert not ahead.wanted()


def test_not_wanted_where_bytecode_cannot_be_written(fake_matplotlib, monkeypatch):
    # a read-only install never gets its bytecode: a child on every run would only cost
    real = os.access
    pkg = str(fake_matplotlib.parents[1])
    monkeypatch.setattr(ahead.os, "access", lambda p, mode: False if str(p) == pkg
                        else real(p, mode))
    assert not ahead.wanted()


def test_not_wanted_without_matplotlib(fake_matplotlib, monkeypatch):
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None)
    assert not ahead.wanted()


def test_not_wanted_without_a_core_to_spare(fake_matplotlib, monkeypatch):
    monkeypatch.setattr(ahead, "core_to_spare", lambda: False)
    assert not ahead.wanted()


def test_a_core_to_spare(monkeypatch):
    monkeypatch.setattr(ahead.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(ahead.os, "getloadavg", lambda: (0.3, 0.3, 0.3))
    assert ahead.core_to_spare()
    monkeypatch.setattr(ahead.os, "getloadavg", lambda: (1.2, 0.3, 0.3))  # the other core busy
    assert not ahead.core_to_spare()
    monkeypatch.setattr(ahead.os, "sched_getaffinity", lambda pid: {0}, raising=False)
    monkeypatch.setattr(ahead.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert not ahead.core_to_spare()  # one core: the child would share the compiler's


def test_started_by_the_first_compilation_only(monkeypatch):
    # a compilation inside a step (a first run, or a changed kernel) starts the child once;
    # a run whose kernels come from the cache compiles nothing, so it starts none
    import numba

    from keyposes.cli.console import Console

    started = []
    monkeypatch.setattr(ahead, "wanted", lambda: True)
    monkeypatch.setattr(ahead, "start", lambda: started.append(1) or None)
    console = Console(quiet=True)
    with ahead.ahead(console, drawing=True):
        with console.phase("step") as phase, phase.watch_compiling():
            numba.njit(lambda x: x + 1)(1)  # compiled only once: no cache
        assert started == [1]
        with console.phase("step") as phase, phase.watch_compiling():
            numba.njit(lambda x: x + 2)(1)
        assert started == [1]
    assert console.on_compile is None
    with ahead.ahead(console, drawing=False):  # a command that draws nothing
        with console.phase("step") as phase, phase.watch_compiling():
            numba.njit(lambda x: x + 3)(1)
    assert started == [1]


def _env(tmp_path, **extra):
    env = dict(os.environ, PYTHONPATH=SRC, MPLCONFIGDIR=str(tmp_path / "mpl"), **extra)
    env.pop("KEYPOSES_DEBUG", None)
    return env


def test_child_writes_the_bytecode_fonts_and_kernel(tmp_path, monkeypatch):
    # the child, on its own (its stdin a pipe held open), with bytecode under a prefix of its
    # own: it writes matplotlib's bytecode (what wanted() looks for), the font cache and the
    # diagram kernel's cache entry, and prints nothing
    prefix, nb = tmp_path / "pyc", tmp_path / "nb"
    env = _env(tmp_path, PYTHONPYCACHEPREFIX=str(prefix), NUMBA_CACHE_DIR=str(nb))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    out, err = tmp_path / "out", tmp_path / "err"
    with open(out, "wb") as o, open(err, "wb") as e:
        proc = subprocess.Popen(
            [sys.executable, "-c", "from keyposes.cli.ahead import child; child()"],
            stdin=subprocess.PIPE, stdout=o, stderr=e, env=env)
        try:
            assert proc.wait(timeout=300) == 0
        finally:
            proc.stdin.close()  # (held open until then: its end would stop the child)
            proc.kill()
    assert out.read_bytes() == b"" and err.read_bytes() == b""
    assert list((tmp_path / "mpl").glob("fontlist-*.json"))
    assert [p for p in nb.rglob("*.nbi") if "accumulate" in p.name]
    import matplotlib

    figure = os.path.join(os.path.dirname(matplotlib.__file__), "figure.py")
    monkeypatch.setattr(sys, "pycache_prefix", str(prefix))
    assert os.path.exists(importlib.util.cache_from_source(figure))
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    monkeypatch.setattr(ahead, "core_to_spare", lambda: True)
    assert not ahead.wanted()  # what the child wrote makes the next run not start one


def _sleeping_child(tmp_path):
    """ahead.start() with a child that sleeps instead of working (its stop paths only).

    Returned once the child has installed its SIGTERM handler and its watch on the pipe
    (it says so on stdout): a signal sent earlier would meet Python's default handler, and
    how long the child takes to get there depends on how busy the machine is.
    """
    code = textwrap.dedent("""
        import signal, sys, threading, time
        from keyposes.cli import ahead
        signal.signal(signal.SIGTERM, ahead._exit)
        threading.Thread(target=ahead._exit_with_parent, daemon=True).start()
        print("ready", flush=True)
        time.sleep(60)
    """)
    child = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, env=_env(tmp_path),
                             start_new_session=True)
    assert child.stdout.readline() == b"ready\n"  # blocks until then, however long
    return child


def test_stop_ends_a_running_child(tmp_path):
    child = _sleeping_child(tmp_path)
    ahead.stop(child)
    # SIGTERM unwinds it (SystemExit 0) within STOP_WAIT; a kill after it would give -9
    assert child.returncode == 0


def test_child_ends_when_the_command_is_gone(tmp_path):
    child = _sleeping_child(tmp_path)
    child.stdin.close()  # what the command's death does to the pipe
    assert child.wait(timeout=10) == 0


DEMO = """
import os, signal, sys
from keyposes.cli import ahead
ahead.wanted = lambda: True
on_compile = ahead.FirstRun.on_compile
def noted(self):
    first = not self.asked
    on_compile(self)  # starts the child, which the command now holds (self.child)
    if first and self.child is not None:
        tmp = sys.argv[1] + ".tmp"
        with open(tmp, "w") as f:
            f.write(str(self.child.pid))
        os.replace(tmp, sys.argv[1])  # whole or absent
        signal.pause()  # the command is in its first compilation here, until the Ctrl-C
ahead.FirstRun.on_compile = noted
from keyposes.cli import main
sys.exit(main(["demo", "--plot", sys.argv[2]]))
"""


def test_ctrl_c_while_the_child_works(tmp_path):
    # Ctrl-C at a terminal signals the command's process group: the command says
    # "interrupted" and exits 130, without a traceback, and its child is gone with it. (An
    # empty Numba cache: the child starts with the first compilation.) The command waits in
    # that compilation, after the child started, until the signal comes: the outcome does
    # not depend on how busy the machine is (the signal used to land anywhere in the demo,
    # e.g. before the command held its child, which then outlived it).
    pid_file = tmp_path / "child.pid"
    proc = subprocess.Popen([sys.executable, "-c", DEMO, str(pid_file), str(tmp_path / "d.png")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=_env(tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "nb")),
                            start_new_session=True, cwd=tmp_path)
    try:
        while not pid_file.exists():  # waiting for the command to get there, not a race
            assert proc.poll() is None, proc.communicate()[1].decode()
            time.sleep(0.02)
        child = int(pid_file.read_text())
        os.kill(child, 0)  # the child runs (or has finished and waits to be reaped)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert err.decode().strip().splitlines()[-1] == "keyposes: interrupted"
    assert b"Traceback" not in err
    with pytest.raises(ProcessLookupError):  # stopped and reaped by the command
        os.kill(child, 0)
