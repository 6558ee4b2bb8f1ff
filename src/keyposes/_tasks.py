"""Parallel loops of nogil kernels on a pool of threads, with live progress.

Numba's ``parallel=True`` makes a kernel several times dearer to compile (the error table:
11.5 s of CPU against 2.9 s for the same kernel serial, ``benchmarks/bench_coldstart.py``),
and every first use pays it. The kernels release the GIL (``nogil=True``), so the same
parallelism comes from calling a serial kernel once per task from Python threads: each task
writes rows no other task writes (the same split the parallel loop had), so the results are
bitwise those of one thread.

While the tasks run, the calling thread polls their progress counters (see
:mod:`keyposes._progress` for the counter convention) and passes the work done to the
caller's ``progress(done, total)`` hook every ``POLL`` seconds.
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Callable, Sequence

import numba
import numpy as np

# Seconds between two polls of the counters (the hook is called this often at most).
POLL = 0.25

Progress = Callable[[float, float], object] | None


def n_threads() -> int:
    """Threads a parallel loop uses: Numba's thread count (``NUMBA_NUM_THREADS``,
    ``numba.set_num_threads``)."""
    return max(1, int(numba.get_num_threads()))


def counters(n_tasks: int) -> np.ndarray:
    """One progress counter per task, ``(n_tasks, 2)`` int64 zeros: row t is task t's
    ``[done, total]`` (see :mod:`keyposes._progress`)."""
    return np.zeros((n_tasks, 2), dtype=np.int64)


def run_tasks(kernel: Callable, task_args: Sequence[tuple], *, counts: np.ndarray | None = None,
              progress: Progress = None, span: tuple[float, float] = (0.0, 1.0),
              total: float = 1.0) -> list:
    """``[kernel(*args) for args in task_args]``, the calls spread over :func:`n_threads`
    threads; the results in task order.

    With a ``progress`` hook and the tasks' ``counts`` (``(T, 2)``, see :func:`counters`),
    the hook gets ``(span[0] + (span[1] - span[0]) * fraction, total)`` while they run,
    ``fraction`` being the summed counts' done over total. One task with no hook runs in the
    calling thread.
    """
    threads = min(n_threads(), len(task_args))
    if progress is None and threads <= 1:
        return [kernel(*args) for args in task_args]
    with cf.ThreadPoolExecutor(max_workers=max(threads, 1),
                               thread_name_prefix="keyposes-kernel") as pool:
        futures = [pool.submit(kernel, *args) for args in task_args]
        pending = set(futures)
        while pending:
            _, pending = cf.wait(pending, timeout=POLL if progress is not None else None)
            if progress is not None and counts is not None:
                progress(span[0] + (span[1] - span[0]) * fraction(counts), total)
        return [f.result() for f in futures]


def fraction(counts: np.ndarray) -> float:
    """Done over total of counters ``(..., 2)`` summed (0.0 while no total is set)."""
    c = np.asarray(counts).reshape(-1, 2).sum(axis=0)
    return float(min(c[0] / c[1], 1.0)) if c[1] > 0 else 0.0
