"""The table-free exact DP (issue 10): seconds, triples evaluated and peak memory.

Run: ``pytest benchmarks/bench_lazy.py --benchmark-columns=median,min,max -s`` (N = 2,000,
the bundled jumps clip, and the same-process ratio against error_table + salient_poses), with
``KEYPOSES_BENCH_FULL=1`` also N = 10,000 and 20,000 in fresh processes (peak RSS).
Targets (issue 10): N = 2,000 <= 0.25 s; jumps clip <= 0.5 s; N = 10,000 <= 10 s and 3 GB;
N = 20,000 <= 60 s. The kernel runs on two threads when Numba has two (NUMBA_NUM_THREADS) and
the machine a core to spare (``keyposes._lazy.kernel_threads``); say the machine's load
(``uptime``). On a shared machine
the CPU seconds (``process_time``, printed beside the wall-clock medians) are the steadier
figure for one thread: a loaded machine deschedules the kernel. ``test_threads`` compares one
and two threads in the same process.
"""

import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import keyposes
from keyposes._lazy import lazy_salient_poses
from keyposes._prepared import prepare

sys.path.insert(0, os.path.dirname(__file__))
from _curves import smooth_curve  # noqa: E402

FULL = os.environ.get("KEYPOSES_BENCH_FULL") == "1"


@pytest.fixture(scope="module", autouse=True)
def warm_jit():
    lazy_salient_poses(prepare(smooth_curve(60)))
    keyposes.salient_poses(keyposes.error_table(smooth_curve(60)))


def _jumps():
    anim = keyposes.sample("jumps")
    return keyposes.curve_from_animation(anim, mode="translation")


def _report(benchmark, sel, n):
    st = sel.stats
    share = st["triples"] / (n**3 / 6.0)
    benchmark.extra_info.update(st, share=share)
    print(f"\nN = {n}: triples {st['triples']:.3g} ({100 * share:.2f}% of N^3/6), visits "
          f"{st['visits']:.3g}, entries completed {st['entries']:.3g}, redos {st['redos']}, "
          f"levels that waited {st['waits']:.3g}")


@pytest.mark.parametrize("which", ["2000", "jumps"])
def test_lazy_exact(benchmark, which):
    """All k by the lazy DP (Gram matrix included), warm."""
    parts = prepare(smooth_curve(2000) if which == "2000" else _jumps())
    cpu = []

    def timed():
        c0 = time.process_time()
        sel = lazy_salient_poses(parts)
        cpu.append(time.process_time() - c0)
        return sel

    sel = benchmark.pedantic(timed, rounds=3, warmup_rounds=0)
    benchmark.extra_info.update(cpu=float(np.median(cpu)))
    print(f"\nCPU seconds, median of {len(cpu)}: {np.median(cpu):.3f}", end="")
    _report(benchmark, sel, parts.n_frames)


@pytest.mark.parametrize("which", ["2000", "jumps"])
def test_threads(benchmark, which, monkeypatch):
    """One thread against two, same process, alternating: wall-clock medians of 3 each."""
    import keyposes._lazy as lazy

    parts = prepare(smooth_curve(2000) if which == "2000" else _jumps())
    times = {1: [], 2: []}
    for _ in range(3):
        for nt in (1, 2):
            monkeypatch.setattr(lazy, "n_threads", lambda nt=nt: nt)
            monkeypatch.setattr(lazy, "MAX_THREADS", nt)
            monkeypatch.setattr(lazy, "machine_load", lambda: 0.0)
            monkeypatch.setattr(lazy, "PARALLEL_MIN", 2)  # (the defaults: one below 4,000)
            t0 = time.perf_counter()
            lazy_salient_poses(parts)
            times[nt].append(time.perf_counter() - t0)
    one, two = np.median(times[1]), np.median(times[2])
    benchmark.extra_info.update(one=one, two=two, ratio=two / one)
    print(f"\n{which}: one thread {one:.3f} s, two threads {two:.3f} s, ratio {two / one:.2f}")
    benchmark.pedantic(lambda: None, rounds=1)


@pytest.mark.parametrize("n", [2000, 5000])
def test_ratio_to_table(benchmark, n):
    """Same process, one round each: lazy / (error_table + salient_poses), the medians of 3
    alternating runs; the results are compared bitwise."""
    X = smooth_curve(n)
    parts = prepare(X)

    def both():
        t0 = time.perf_counter()
        sel = lazy_salient_poses(parts)
        t1 = time.perf_counter()
        ref = keyposes.salient_poses(keyposes.error_table(X))
        t2 = time.perf_counter()
        np.testing.assert_array_equal(sel.errors, ref.errors)
        return t1 - t0, t2 - t1

    times = np.array([both() for _ in range(3)])
    lazy, table = np.median(times, axis=0)
    benchmark.extra_info.update(lazy=lazy, table=table, ratio=lazy / table)
    print(f"\nN = {n}: lazy {lazy:.2f} s, table + DP {table:.2f} s, ratio {lazy / table:.2f}")
    benchmark.pedantic(lambda: None, rounds=1)


def _run(code: str) -> str:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.dirname(__file__), *sys.path]))
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, check=True,
                         capture_output=True, text=True)
    return out.stdout


@pytest.mark.skipif(not FULL, reason="set KEYPOSES_BENCH_FULL=1 for N = 10,000 and 20,000")
@pytest.mark.parametrize("n", [10000, 20000])
def test_lazy_exact_large(benchmark, n):
    """analyze(method="exact") at N frames in a fresh process: seconds of the DP, triples and
    peak RSS (the Gram matrix is 8 N^2 bytes)."""
    code = f"""
        import resource, time, warnings
        from _curves import smooth_curve
        from keyposes._lazy import lazy_salient_poses
        from keyposes._prepared import prepare
        lazy_salient_poses(prepare(smooth_curve(60)))
        parts = prepare(smooth_curve({n}))
        t0 = time.perf_counter(); c0 = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sel = lazy_salient_poses(parts)
        t1 = time.perf_counter(); c1 = time.process_time()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(t1 - t0, c1 - c0, sel.stats["triples"], sel.stats["visits"], peak)
    """
    out = benchmark.pedantic(_run, args=(code,), rounds=1)
    wall, cpu, triples, visits, peak = map(float, out.split())
    share = triples / (n**3 / 6.0)
    benchmark.extra_info.update(seconds=wall, cpu=cpu, triples=triples, share=share,
                                visits=visits, peak_rss_mb=peak)
    print(f"\nN = {n} exact (lazy): {wall:.1f} s wall, {cpu:.1f} s CPU; triples {triples:.3g} "
          f"({100 * share:.2f}% of N^3/6), visits {visits:.3g}; peak RSS {peak:.0f} MB")
