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


def test_seeds_put_the_default_first(bench):
    from keyposes import _defaults

    seeds = bench.seed_order(["line", "interp", _defaults.REDUCE_ERROR, "line"])
    assert seeds[0] == _defaults.REDUCE_ERROR and sorted(seeds) == sorted(set(seeds))
    cols = bench.columns(seeds)
    assert cols[len(bench.PLAIN) + 1] == f"default: {_defaults.REDUCE_ERROR} keys refined"
    assert len(cols) == len(bench.PLAIN) + 2 * len(seeds)


def test_rows_on_a_toy_take(bench):
    anim = bench.synthetic_take(120)
    seeds = bench.seed_order(["interp", "cubic"])
    rows, seconds, selections = bench.rows_for(anim, "toy", seeds)
    assert list(selections) == seeds
    assert all(sel.selections.n_frames == 120 for sel in selections.values())
    assert len(rows) == len(bench.FRACTIONS)
    assert all(c > 0 and w > 0 for c, w in seconds.values())
    assert sum(name.endswith("selection") for name in seconds) == len(seeds)
    for _name, n, k, _frac, size, cells in rows:
        assert n == 120 and k >= 2 and size > 0 and len(cells) == len(bench.columns(seeds))
        assert all(mx >= mean >= 0 for mx, mean in cells)
    text = bench.table(rows, seeds)
    assert "| toy (N = 120) |" in text and "**" in text
    lines = bench.verdict(rows, seeds).splitlines()
    assert len(lines) == 2 * len(seeds) - 1
    assert lines[0].startswith(f"{seeds[0]} keys refined (the default): the smallest max of ")
    assert lines[-1].startswith(f"{seeds[1]} keys refined against {seeds[0]} keys refined: ")


def test_timing_compares_with_the_reference(bench):
    anim = bench.synthetic_take(100)
    lines = bench.timing([("toy", anim)], ["interp"], 1, n_ref=100)
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    assert [c[1] for c in cells][0] == "analyze(smooth_curve(100)) (reference)"
    assert cells[0][4] == "1.00" and len(cells) == 4
    sel, refine, both = (float(c[2]) for c in cells[1:])
    assert both == pytest.approx(sel + refine, abs=2e-3)


def test_decimate_rows_compare_at_equal_total_keys(bench, tmp_path):
    anim = bench.synthetic_take(100)
    pos = anim.positions
    npz = tmp_path / "dec_toy.npz"
    off = np.zeros_like(pos)
    off[50, 3] = [3.0, 4.0, 0.0]  # one joint 5 units off at one frame
    np.savez(npz, original=pos, decimated=np.stack([pos + off]), ratios=np.array([0.1]),
             keys=np.array([10 * anim.n_channels]), n_fcurves=np.array([anim.n_channels]))
    seeds = ["cubic", "interp"]
    _rows, _seconds, selections = bench.rows_for(anim, "toy", seeds)
    (row,) = bench.decimate_rows(anim, "toy", npz, selections)
    assert row[:5] == ("toy", "RATIO 0.1", 10 * anim.n_channels, 5.0, 5.0 / pos[..., 0].size)
    assert row[5] == 10 * anim.n_channels and len(row[6]) == len(seeds)
    assert all(mx >= mean > 0 for mx, mean in row[6])
    text = bench.decimate_table([row], seeds)
    assert "| toy | RATIO 0.1 |" in text
    assert "interp keys refined: smaller max and mean than Decimate in " in text


def test_global_rows_bound_the_refined_keys_from_below(bench):
    # The exact optimum over all key sets of the reduction's own max error is at most what
    # the refined keys (a corridor optimum) reach, and both are positive.
    anim = bench.synthetic_take(80)
    _rows, _seconds, selections = bench.rows_for(anim, "toy", ["cubic"])
    lines = bench.global_rows(anim, "toy", selections["cubic"])
    assert len(lines) == len(bench.FRACTIONS)
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        best, refined, ratio = float(cells[2]), float(cells[3]), float(cells[4])
        assert 0 < best <= refined * (1 + 1e-9) and ratio >= 1 - 1e-3
