"""benchmarks/bench_reduce.py's helpers at toy sizes, so that changes cannot break it unseen."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_reduce.py"
pytestmark = [pytest.mark.skipif(not BENCH.is_file(), reason="benchmarks/ not present"),
              pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")]


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("_bench_reduce", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_douglas_peucker_splits_at_the_worst_frame(bench):
    X = np.zeros((11, 1))
    X[3] = 5.0
    X[8] = 2.0
    assert bench.douglas_peucker(X, 3).tolist() == [0, 3, 10]
    assert bench.douglas_peucker(X, 4).tolist() == [0, 3, 4, 10]  # 4 is 4.3 off the chord 3-10
    assert bench.douglas_peucker(X, 50).size == 11  # stops when every frame is a key


def test_rows_on_a_toy_take(bench):
    anim = bench.synthetic_take(120)
    rows, seconds, selection = bench.rows_for(anim, "toy")
    assert selection.selections.n_frames == 120
    assert len(rows) == len(bench.FRACTIONS) and all(s > 0 for s in seconds.values())
    for _name, n, k, _frac, size, cells in rows:
        assert n == 120 and k >= 2 and size > 0 and len(cells) == len(bench.COLUMNS)
        assert all(mx >= mean >= 0 for mx, mean in cells)
    text = bench.table(rows)
    assert "| toy (N = 120) |" in text and "**" in text
    assert bench.verdict(rows).startswith("default has the smallest max error in ")


def test_decimate_rows_compare_at_equal_total_keys(bench, tmp_path):
    anim = bench.synthetic_take(100)
    pos = anim.positions
    npz = tmp_path / "dec_toy.npz"
    off = np.zeros_like(pos)
    off[50, 3] = [3.0, 4.0, 0.0]  # one joint 5 units off at one frame
    np.savez(npz, original=pos, decimated=np.stack([pos + off]), ratios=np.array([0.1]),
             keys=np.array([10 * anim.n_channels]), n_fcurves=np.array([anim.n_channels]))
    _rows, _seconds, selection = bench.rows_for(anim, "toy")
    (row,) = bench.decimate_rows(anim, "toy", npz, selection)
    assert row[:5] == ("toy", "RATIO 0.1", 10 * anim.n_channels, 5.0, 5.0 / pos[..., 0].size)
    assert row[5] == 10 * anim.n_channels and row[6] >= row[7] > 0
    assert "| toy | RATIO 0.1 |" in bench.decimate_table([row])


def test_global_rows_bound_the_refined_keys_from_below(bench):
    # The exact optimum over all key sets of the reduction's own max error is at most what
    # the refined keys (a corridor optimum) reach, and both are positive.
    anim = bench.synthetic_take(80)
    _rows, _seconds, selection = bench.rows_for(anim, "toy")
    lines = bench.global_rows(anim, "toy", selection)
    assert len(lines) == len(bench.FRACTIONS)
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        best, refined, ratio = float(cells[2]), float(cells[3]), float(cells[4])
        assert 0 < best <= refined * (1 + 1e-9) and ratio >= 1 - 1e-3
