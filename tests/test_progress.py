"""The progress line: it keeps ticking while work runs, and says when Numba compiles."""

import io
import re
import time

import numba
import numpy as np
import pytest

import keyposes
from keyposes._progress import ProgressLine, compile_watch
from keyposes.cli import main


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def drawn_times(text):
    """The elapsed times of every redraw of a progress line, in order."""
    return [float(t) for t in re.findall(r"\] (\d+\.\d) s", text)]


def test_the_timer_ticks_while_the_caller_is_busy():
    stream = FakeTTY()
    with ProgressLine("busy", stream=stream, tick=0.05) as line:
        line.update(0.0)
        time.sleep(0.5)  # releases the GIL, as the kernels do (nogil)
    times = drawn_times(stream.getvalue())
    assert len(times) >= 4 and times == sorted(times) and times[-1] >= 0.4
    assert stream.getvalue().endswith("\n") and "[" + "#" * 24 + "]" in stream.getvalue()


def test_no_line_off_a_terminal_unless_asked_for_lines():
    stream = io.StringIO()
    with ProgressLine("quiet", stream=stream, tick=0.01) as line:
        line.update(0.5)
        time.sleep(0.05)
    assert stream.getvalue() == ""
    stream = io.StringIO()
    with ProgressLine("log", stream=stream, piped_lines=True) as line:
        for i in range(101):
            line.update(i / 100)
    assert len(stream.getvalue().splitlines()) == 11  # one line per tenth


def test_a_quick_step_draws_nothing():
    stream = FakeTTY()
    with ProgressLine("quick", stream=stream, show_after=5.0, tick=0.01):
        time.sleep(0.05)
    assert stream.getvalue() == ""


def test_compile_watch_sees_compilations_not_cache_loads():
    @numba.njit
    def fresh(x):
        return x + 1

    events = []
    with compile_watch(lambda: events.append("start"), events.append):
        fresh(1)
        fresh(2)  # compiled already: no event
    assert events[0] == "start" and len(events) == 2 and events[1] > 0


def test_the_command_line_ticks_during_a_long_analysis(tmp_path, monkeypatch):
    from keyposes.cli import console

    real = keyposes.analyze

    def slow(*args, **kwargs):
        time.sleep(1.2)
        return real(*args, **kwargs)

    monkeypatch.setattr(keyposes, "analyze", slow)
    monkeypatch.setattr(console, "PROGRESS_MIN_SECONDS", 0.0)
    fake = FakeTTY()
    monkeypatch.setattr("sys.stderr", fake)
    X = np.c_[np.arange(60.0), np.sin(np.arange(60.0) / 4)]
    path = tmp_path / "line.bvh"
    path.write_text(_bvh(X))
    assert main(["diagram", str(path)]) == 0
    times = drawn_times(fake.getvalue())
    assert len(times) >= 3 and times[-1] >= 1.0  # ticks every half second


def test_the_command_line_says_compiling(tmp_path, monkeypatch):
    from keyposes.cli import console

    real = keyposes.analyze

    def compiles(*args, **kwargs):
        @numba.njit
        def fresh(x):
            return x * 2

        fresh(3)
        return real(*args, **kwargs)

    monkeypatch.setattr(keyposes, "analyze", compiles)
    monkeypatch.setattr(console, "PROGRESS_MIN_SECONDS", 0.0)
    fake = FakeTTY()
    monkeypatch.setattr("sys.stderr", fake)
    path = tmp_path / "line.bvh"
    path.write_text(_bvh(np.c_[np.arange(60.0), np.cos(np.arange(60.0) / 5)]))
    assert main(["diagram", str(path)]) == 0
    shown = fake.getvalue()
    assert "compiling (first run only)" in shown
    assert re.search(r"compiled in \d+\.\d s", shown.splitlines()[-1])


@pytest.mark.parametrize("everything", [False, True])
def test_warmup_runs_the_pipelines(everything, capsys):
    from keyposes.cli.warmup import pipelines

    assert main(["warmup", "-q"] + (["--all"] if everything else [])) == 0
    out = capsys.readouterr().out
    assert out.startswith("kernels ready in ") and out.count("\n") == 1
    methods = {s.get("method") for _, _, s in pipelines(everything)}
    assert methods == ({"exact", "segmented", "banded"} if everything else
                       {"exact", "segmented"})


def test_warmup_builds_the_long_take_kernel():
    """Takes of PARALLEL_MIN frames or more run the lazy DP kernel built for the machine's
    threads; warmup's short pieces must have compiled (or loaded) that one too."""
    from keyposes._kernels.entries import INTERP
    from keyposes._kernels.lazy import lazy_dp
    from keyposes._lazy import MAX_THREADS
    from keyposes._tasks import n_threads

    assert main(["warmup", "-q"]) == 0
    for threads in (1, min(n_threads(), MAX_THREADS)):
        # and the kernel with the rare steps (a redo), which ties and rounded data can need
        for full in (False, True):
            assert lazy_dp(INTERP, threads, full).signatures, (threads, full)


def test_warmup_runs_the_full_kernel_of_each_mode(monkeypatch):
    # the kernels warmup runs (recorded: other tests may have compiled them already)
    import keyposes._kernels.lazy as kernels
    import keyposes._lazy as lazy
    from keyposes._kernels.entries import CUBIC, INTERP, LINE, SPHERES

    ran = set()
    monkeypatch.setattr(lazy, "lazy_dp", lambda mode, threads, full=False, **kw: ran.add(
        (mode, threads, full)) or kernels.lazy_dp(mode, threads, full, **kw))
    assert main(["warmup", "-q", "--all"]) == 0
    for mode in (INTERP, LINE, SPHERES, CUBIC):  # positions, line error, locators, cubic
        assert (mode, 1, True) in ran and (mode, 1, False) in ran, mode


def test_warmup_builds_the_quiet_run_kernels(monkeypatch):
    # a hold with noise far below the motion's size runs the kernel's quiet variant (its own
    # Gram matrix): warmup compiles it, with and without the rare steps, on every thread count
    import keyposes._kernels.lazy as kernels
    import keyposes._lazy as lazy
    from keyposes._kernels.entries import INTERP
    from keyposes._lazy import MAX_THREADS
    from keyposes._quiet import QUIET_MIN
    from keyposes._tasks import n_threads
    from keyposes.cli.warmup import QUIET_FRAMES

    ran = set()
    monkeypatch.setattr(lazy, "lazy_dp", lambda mode, threads, full=False, **kw: ran.add(
        (mode, threads, full, kw.get("quiet", False))) or kernels.lazy_dp(
        mode, threads, full, **kw))
    assert main(["warmup", "-q"]) == 0
    assert QUIET_FRAMES >= QUIET_MIN
    for threads in {1, min(n_threads(), MAX_THREADS)}:
        for full in (False, True):
            assert (INTERP, threads, full, True) in ran, (threads, full)


def _bvh(X):
    """A one-joint BVH whose root moves along X (N, 2) in the x-y plane."""
    rows = "".join(f"{x:.6f} {y:.6f} 0 0 0 0\n" for x, y in X)
    return ("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition "
            "Zposition Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
            f"MOTION\nFrames: {len(X)}\nFrame Time: 0.033333\n{rows}")


def test_the_demo_says_when_its_first_run_compiled(tmp_path, monkeypatch, capsys):
    real = keyposes.analyze

    def compiles(*args, **kwargs):
        @numba.njit
        def fresh(x):
            return x - 1

        fresh(3)
        return real(*args, **kwargs)

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(keyposes, "analyze", compiles)
    assert main(["demo", "--step", "16"]) == 0
    err = capsys.readouterr().err
    assert "this first run compiled 1 kernel in " in err and "keyposes warmup" in err
    monkeypatch.setattr(keyposes, "analyze", real)
    assert main(["demo", "--step", "16"]) == 0  # a run that compiles nothing says nothing
    assert "first run" not in capsys.readouterr().err
