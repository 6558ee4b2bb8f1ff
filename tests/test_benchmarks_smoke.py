"""The benchmark suites are outside the test run; their helpers run here at toy sizes so
that a change to the internals they use cannot break them unnoticed (it did once: the
direct-kernel comparison after the tables' scaling change)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import keyposes
from keyposes._kernels.table import _error_table_direct
from keyposes._prepared import prepare

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"
pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmarks/ not present")


def _load(name):
    spec = importlib.util.spec_from_file_location(f"_bench_{name}", BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("error", ["interp", "line"])
@pytest.mark.parametrize("scale", [1.0, 1e-200, 1e200])
def test_direct_kernel_in_table_units_equals_error_table(error, scale):
    """The O(N^3 D) reference kernel on the prepared parts, times scale * wp, is the table
    (the comparison bench_core.test_table_direct makes at N = 1000)."""
    X = _load("_curves").smooth_curve(80) * scale
    parts = prepare(X, error=error)
    E = _error_table_direct(parts.X, error == "line") * (parts.scale * parts.wp)
    ref = keyposes.error_table(X, error=error)
    np.testing.assert_allclose(E, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_long_take_benchmark_helpers_run():
    bench = _load("bench_longtake")
    split = bench.banded_split(500, band=40)
    assert split["n"] == 500 and split["scanned"] > 0
    assert min(split["table"], split["bounds"], split["dp"]) >= 0.0
    q = bench.quality(400, window=150, band=60)
    assert 1.0 <= q["seg_median"] and q["band_cert_equal"]
    assert -1.0 <= q["seg_corr"] <= 1.0 and -1.0 <= q["band_corr"] <= 1.0


def test_small_k_benchmark_helpers_run(tmp_path, monkeypatch):
    bench = _load("bench_smallk")
    monkeypatch.setattr(bench, "CACHE", str(tmp_path / "exact.json"))
    monkeypatch.setattr(bench, "K_MAX", 6)
    monkeypatch.setattr(keyposes._defaults, "REFINE_FRAMES", 100)
    assert bench.jumps_take(3000).shape == (3000, 93)
    q = bench.quality("smooth", 400)
    assert q["step"] == 5 and 1.0 <= q["median"] <= q["worst"] and q["below"] == 0
    assert (tmp_path / "exact.json").exists()


def test_many_benchmark_helpers_run():
    """bench_many's long-mib transcription (with its fix) gives salient_poses_many's scores,
    and its window makers run (toy sizes; the torch side is the benchmark's alone)."""
    bench = _load("bench_many")
    rng = np.random.default_rng(0)
    E = bench.random_tables(rng, 3, 12)
    res = keyposes.salient_poses_many(E, objective="sum", k_range=range(3, 13))
    e = bench.longmib_tables(E)
    for b in range(3):
        scores, sets = bench.longmib_sets(e[b], fixed=True)
        np.testing.assert_allclose(scores, bench.ours_scores(res, 12)[b], atol=1e-12)
        assert sorted(sets) == list(range(3, 13))
    q, root, off = bench.skeleton_windows(rng, 2, T=10)
    assert bench.fk_windows(q, root, off).shape == (2, 10, 66)
