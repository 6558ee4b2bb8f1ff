"""Parallel loops on threads (keyposes._tasks) and the kernels' progress counters."""

import threading

import numpy as np
import pytest

import keyposes
from keyposes._kernels.table import BLOCK, error_table_task
from keyposes._prepared import CHUNK, prepare
from keyposes._tasks import counters, fraction, run_tasks


def test_results_in_task_order_and_exceptions_reach_the_caller():
    assert run_tasks(lambda a, b: a * b, [(t, 10) for t in range(7)]) == [10 * t for t in
                                                                          range(7)]

    def fails(t):
        if t == 2:
            raise ZeroDivisionError("task 2")
        return t

    with pytest.raises(ZeroDivisionError, match="task 2"):
        run_tasks(fails, [(t,) for t in range(4)])


def test_the_hook_sees_the_counters_while_the_tasks_run():
    """A task waits, half done, until the hook has seen half the work: only a hook called
    while the task runs lets it finish (no timing assumption)."""
    counts = counters(2)
    half_seen = threading.Event()
    calls = []

    def task(t, count):
        count[1] = 10
        count[0] = 5
        if not half_seen.wait(timeout=30):
            raise AssertionError("the hook was not called while the task ran")
        count[0] = 10

    def hook(done, total):
        calls.append((done, total))
        if done >= 0.5 * total:
            half_seen.set()

    run_tasks(task, [(t, counts[t]) for t in range(2)], counts=counts, progress=hook,
              span=(3.0, 5.0), total=8.0)
    assert half_seen.is_set()
    dones = [d for d, _ in calls]
    assert all(t == 8.0 for _, t in calls) and dones == sorted(dones)
    assert 3.0 <= dones[0] and dones[-1] == 5.0  # within the span, ending at its end
    assert fraction(counts) == 1.0 and fraction(counters(3)) == 0.0


def test_the_table_kernel_counts_every_row_block():
    X = np.cumsum(np.random.default_rng(0).normal(size=(150, 4)), axis=0)
    parts = prepare(X)
    n = parts.n_frames
    GE = parts.X @ parts.X.T
    gd = np.diagonal(GE).copy()
    T = 3
    counts = counters(T)
    for t in range(T):  # serial here: the tasks write disjoint rows
        error_table_task(GE, parts.X, parts.wp, parts.P, parts.wr, False, gd,
                          float(gd.max()), t, T, counts[t], parts.holds())
    n_blocks = -(-n // BLOCK)
    assert counts[:, 0].tolist() == counts[:, 1].tolist()
    assert counts[:, 1].sum() == n_blocks * BLOCK
    for i in range(n):
        GE[i, : i + 2] = 0.0
    assert np.array_equal(parts.unscale(GE), keyposes.error_table(X))


def test_band_table_reports_progress_within_its_steps():
    X = np.cumsum(np.random.default_rng(1).normal(size=(CHUNK + 300, 3)), axis=0)
    calls = []
    Ec = prepare(X).band_table(20, lambda d, t: calls.append((d, t)), steps=(1, 6))
    assert calls[-1] == (3, 6)  # two chunks after step 1, of 6 steps in all
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert all(t == 6 for _, t in calls) and calls[0][0] >= 1
    assert Ec.shape == (X.shape[0], 21)
