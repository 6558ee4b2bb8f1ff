"""Core engine benchmarks: error table, all-k DP, diagram (pytest-benchmark).

Run: ``pytest benchmarks/bench_core.py --benchmark-columns=median,min,max`` (small set), or
with ``KEYPOSES_BENCH_FULL=1`` for the N = 10,000 memory run as well.
"""

import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import keyposes
from keyposes._kernels.table import _error_table_direct
from keyposes._prepared import prepare

sys.path.insert(0, os.path.dirname(__file__))
from _curves import smooth_curve  # noqa: E402

FULL = os.environ.get("KEYPOSES_BENCH_FULL") == "1"


@pytest.fixture(scope="module", autouse=True)
def warm_jit():
    keyposes.analyze(smooth_curve(60))
    keyposes.analyze(smooth_curve(60), error="cubic")
    _error_table_direct(prepare(smooth_curve(60)).X, False)


def _pipeline(X):
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    return keyposes.saliency_diagram(sel)


@pytest.mark.parametrize("n", [1000, 2000])
def test_pipeline(benchmark, n):
    """Table + all-k DP + diagram; targets 0.25 s (N = 1000) and 1.5 s (N = 2000)."""
    X = smooth_curve(n)
    diag = benchmark.pedantic(_pipeline, args=(X,), rounds=5, warmup_rounds=1)
    assert abs(diag.values.sum() - 1) < 1e-12


@pytest.mark.parametrize("n", [1000, 2000])
def test_table_gram(benchmark, n):
    X = smooth_curve(n)
    benchmark.pedantic(keyposes.error_table, args=(X,), rounds=5, warmup_rounds=1)


def test_table_direct(benchmark):
    """The direct O(N^3 D) kernel at N = 1000, to compare with test_table_gram[1000]."""
    parts = prepare(smooth_curve(1000))
    E = benchmark.pedantic(_error_table_direct, args=(parts.X, False), rounds=2,
                           warmup_rounds=0)
    # the kernel works on the unit-scale data; the table is scale * wp times its values
    np.testing.assert_allclose(E * (parts.scale * parts.wp),
                               keyposes.error_table(smooth_curve(1000)), atol=1e-8)


@pytest.mark.parametrize("prune", [True, False], ids=["pruned", "unpruned"])
def test_dp(benchmark, prune):
    """All-k DP at N = 2000; the inner iteration count is in extra_info."""
    E = keyposes.error_table(smooth_curve(2000))
    sel = benchmark.pedantic(keyposes.salient_poses, args=(E,), kwargs={"prune": prune},
                             rounds=3, warmup_rounds=1)
    benchmark.extra_info["inner_iterations"] = sel.iterations


def test_cubic_table(benchmark):
    """error="cubic" at N = 2000: the least-squares cubic table (the exact method's table
    path, O(N^3 / 6) frames); extra_info has its CPU seconds (all threads)."""
    X = smooth_curve(2000)
    cpu = []

    def table():
        c = time.process_time()
        keyposes.error_table(X, error="cubic")
        cpu.append(time.process_time() - c)

    benchmark.pedantic(table, rounds=3, warmup_rounds=0)
    benchmark.extra_info["cpu_seconds"] = sorted(cpu)[len(cpu) // 2]


@pytest.mark.parametrize("error", ["interp", "cubic"])
def test_analyze_2000(benchmark, error):
    """analyze(X, error=...) at N = 2000, every k and the diagram: issue 22's target is the
    cubic selection within 3x of the interpolation's (the table-free exact DP); compare the
    two medians, run in the same session."""
    X = smooth_curve(2000)
    res = benchmark.pedantic(keyposes.analyze, args=(X,), kwargs={"error": error}, rounds=3,
                             warmup_rounds=1)
    assert res.method == "exact"


def _run(code: str) -> str:
    env = dict(os.environ, PYTHONPATH=os.path.dirname(__file__))
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, check=True,
                         capture_output=True, text=True)
    return out.stdout


def test_cold_start(benchmark):
    """A fresh process: import + first analysis at N = 200, cache warm on disk (<= 3 s)."""
    code = """
        from _curves import smooth_curve
        import keyposes
        keyposes.analyze(smooth_curve(200))
    """
    _run(code)  # fill the on-disk cache
    benchmark.pedantic(_run, args=(code,), rounds=3, warmup_rounds=0)


@pytest.mark.skipif(not FULL, reason="set KEYPOSES_BENCH_FULL=1 for the N = 10,000 run")
def test_peak_memory_10000(benchmark):
    """Table + DP + diagram at N = 10,000 by the exact method, in a fresh process; the
    seconds of each stage and the peak RSS go to extra_info (and are printed with -s)."""
    code = """
        import resource, time
        from _curves import smooth_curve
        import keyposes
        keyposes.analyze(smooth_curve(100), method="exact")
        X = smooth_curve(10000)
        t0 = time.perf_counter()
        E = keyposes.error_table(X)
        t1 = time.perf_counter()
        sel = keyposes.salient_poses(E)
        t2 = time.perf_counter()
        keyposes.saliency_diagram(sel)
        t3 = time.perf_counter()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(t3 - t0, t1 - t0, t2 - t1, t3 - t2, peak)
    """
    out = benchmark.pedantic(_run, args=(code,), rounds=1)
    seconds, table, dp, diagram, peak_mb = map(float, out.split())
    benchmark.extra_info.update(seconds=seconds, table=table, dp=dp, diagram=diagram,
                                peak_rss_mb=peak_mb)
    print(f"\nN = 10,000 exact: {seconds:.1f} s (table {table:.1f}, DP {dp:.1f}, diagram "
          f"{diagram:.1f}); peak RSS {peak_mb:.0f} MB")
    assert peak_mb < 2.5 * 1024
