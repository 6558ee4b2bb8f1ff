"""The exact method without the error table: the lazy DP of ``_kernels/lazy.py``.

``lazy_salient_poses(parts, k_max=..., fixed=...)`` gives bitwise the Selections of
``salient_poses(error_table(parts), k_max=..., fixed=...)``, in O(N^2) memory (the Gram
matrix, 8 N^2 bytes, the DP values of every level, 4 N k_max bytes, and 2-byte back-pointers)
and a small share of the table's N^3 / 6 interval-frame evaluations.
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable

import numpy as np

from keyposes._kernels.cells import CELL_DONE, CELL_STOP, CELL_TOTAL
from keyposes._kernels.entries import (
    CUBIC,
    INTERP,
    RUN_START,
    SEED,
    SPHERE_ROUND,
    STAMP,
    entry_mode,
)
from keyposes._kernels.gram import gram as gram_matrix
from keyposes._kernels.lazy import lazy_dp
from keyposes._kernels.pipeline import N_STATS, PROG_FLUSHED, PROG_STRIDE, RING
from keyposes._prepared import PreparedCurve, overflow_message
from keyposes._quiet import no_runs, quiet_runs
from keyposes._tasks import POLL, n_threads
from keyposes._validation import check_pins
from keyposes.selection import Segment, Selections
from keyposes.values.cubic import lazy_args, lazy_parts, no_lazy_parts

# Rows of the Gram matrix compared with its columns to trust it symmetric.
SYMMETRY_ROWS = 16
# Threads the kernel may use (columns by parity, see _kernels/lazy.py), for segments of at
# least PARALLEL_MIN frames and as many as Numba has (NUMBA_NUM_THREADS); the results are the
# same on any number. Measured on this project's 2-core machine (same process, alternating):
# quiet, two threads took 0.69x the time of one at N = 5,000 and 10,000 in session 5, 0.82x
# at 10,000 and 0.87x at 20,000 on 2026-12-22 (bench_lazy.py, fresh processes); with the
# other core busy, 0.9-1.7x (a thread that waits for a
# descheduled one loses its turn). So two threads only while the machine has a core to spare:
# a load average (1 minute, this process included) below cores - threads + LOAD_SLACK.
# Below PARALLEL_MIN frames a segment runs the one-thread kernel: two threads lose there
# (quiet, same process, alternating, 2026-12-22: two / one = 1.9 at 50 frames, 1.4 at 300,
# 2.3 at 1,000, 0.95 at 2,000, 1.1 at 3,000; the threads wait for each other's columns), and
# a short take, the demo's first run among them, compiles only that kernel (both variants
# compile in the same time now: 3.1-3.5 s CPU for _lazy_dp, bench_coldstart.py demo and
# demo-threads).
PARALLEL_MIN = 4000
MAX_THREADS = 2
LOAD_SLACK = 1.5


def gram(parts: PreparedCurve):
    """(G, gd, scale2, has_pos, sym): the Gram matrix of the positions as the table kernel
    has it (the same product, so the same rounding), its diagonal and largest diagonal entry,
    and whether it is bitwise symmetric (:func:`keyposes._kernels.gram.gram` makes it so;
    checked on a few rows): then the kernel reads G[i, j] as G[j, i], from the
    row of its column."""
    n = parts.n_frames
    has_pos = parts.X.shape[1] > 0 and parts.wp > 0.0
    if not has_pos:
        return np.zeros((1, 1)), np.zeros(n), 0.0, False, False
    G = gram_matrix(parts.X)
    gd = np.ascontiguousarray(np.diagonal(G))
    rows = np.unique(np.linspace(0, n - 1, min(n, SYMMETRY_ROWS)).astype(np.int64))
    sym = all(np.array_equal(G[r], G[:, r]) for r in rows)
    return G, gd, float(gd.max()), True, sym


def lazy_salient_poses(parts: PreparedCurve, *, k_max=None, fixed=(),
                       progress: Callable[[int, int], object] | None = None,
                       parallel_min: int | None = None, full: bool = False,
                       keep_values: bool = False):
    """``salient_poses(error_table(parts), k_max=k_max, fixed=fixed)`` without the table:
    the same Selections, bitwise, and (``.stats``) the work the lazy DP did.

    ``progress(done, total)``, if given, is called from this thread every ``_tasks.POLL``
    seconds while the kernel runs in a worker thread (see :func:`run_polled`). Segments of
    ``parallel_min`` frames or more (default PARALLEL_MIN) run the kernel built for the
    machine's threads (``keyposes warmup`` passes 0 to compile it on a short take).
    ``full``: run the kernel with the rare steps from the first column (the same result;
    ``keyposes warmup`` passes True to compile it, see :func:`sweep`). ``keep_values``: the
    Selections also get ``.values``, for each segment its DP values by level and frame
    (see :func:`column_values`), e.g. for the C curve of a prefix."""
    if parallel_min is None:
        parallel_min = PARALLEL_MIN
    n = parts.n_frames
    k_max, pins, anchors = check_pins(k_max, fixed, n)
    n_seg = anchors.size - 1
    m_cap = k_max - n_seg + 1
    G, gd, scale2, has_pos, sym = gram(parts)
    w2 = parts.wp * parts.wp
    stats = np.zeros(N_STATS, dtype=np.int64)
    mode = entry_mode(parts.P.shape[0], has_pos, parts.line, parts.error == "cubic")
    if mode == CUBIC:
        # the table computes every entry, runs of equal frames too (its direct fit), so
        # no frame is held here
        hold = np.arange(n, dtype=np.int64)
        cub, sph_abs = lazy_parts(parts, G, gd)
    else:
        hold = parts.holds()
        cub = no_lazy_parts()
        sph_abs = SPHERE_ROUND * float((parts.wr * parts.wr).sum())
    hstart = hold_starts(hold)
    quiet = (quiet_runs(parts.X, scale2, hold, parts.wp * parts.wp, parts.scale)
             if mode == INTERP else no_runs(n))
    # Long segments: the kernel built for the threads Numba may use, whatever the load: the
    # busy-machine fallback to one thread runs the same compiled kernel (nth = 1), not
    # another one (compiling the other variant costs a first run ~20 s more)
    built_for = min(n_threads(), MAX_THREADS)
    threads = kernel_threads()
    cells = np.zeros(3, dtype=np.int64)
    span = np.diff(anchors)
    cells[CELL_TOTAL] = int((span * (span + 1) // 2).sum())  # the kernels' work units
    segments, kept = [], []
    for a, b in zip(anchors[:-1], anchors[1:], strict=True):
        a, b = int(a), int(b)
        m = b - a + 1
        m_max = min(m, m_cap)
        # back-pointers by column while the kernel writes them (each column's in one place)
        offT = np.zeros((m, m_max + 1), dtype=np.uint16 if m < 65536 else np.uint32)
        nth = threads if m >= parallel_min else 1
        kernel = functools.partial(sweep, mode, built_for if m >= parallel_min else 1,
                                   full=full, quiet=quiet[0].shape[0] > 0)
        seg_stats = np.zeros((nth, N_STATS), dtype=np.int64)
        vo = level_offsets(m, m_max)
        V = np.full(vo[m_max + 1], np.inf)  # the DP values (see _kernels/lazy.py)
        V[0] = 0.0
        vbuf = np.full((RING, m_max + 1), np.inf)
        vbuf[0, 1] = 0.0
        prog = np.zeros(PROG_STRIDE * (nth + 1), dtype=np.int64)
        prog[PROG_FLUSHED] = -1
        done0 = int(cells[CELL_DONE])
        invt = np.zeros(m)  # invt[d] = 1 / d, as the table computes it
        invt[1:] = 1.0 / np.arange(1, m)
        tasks = [(G, gd, scale2, parts.X, parts.P, parts.wr, w2, parts.scale, parts.line,
                  has_pos, sym, a, m, m_max, offT, seg_stats[t], cells, V, vbuf, prog, t, nth,
                  done0, vo, *workspace(m, n, parts.P.shape[0]), invt, sph_abs, hold, hstart,
                  *run_workspace(m), *quiet, *run_workspace(m), lazy_args(cub, parts.X.shape[1]),
                  1 + t)
                 for t in range(nth)]
        if progress is None and nth == 1:
            kernel(*tasks[0])
        else:
            run_polled(kernel, tasks, cells, progress)
        C = np.full(m_max + 1, np.nan)
        C[2:] = V[vo[2:m_max + 1] + m - np.arange(2, m_max + 1)]  # C_k: the last frame's
        if keep_values:
            kept.append((V, vo))
        del V, vbuf, tasks  # (the tasks hold V too)
        seg_stats = seg_stats.sum(axis=0)
        off = np.ascontiguousarray(offT.T)
        del offT
        if not np.isfinite(C[2:]).all():
            raise ValueError(overflow_message())
        stats += seg_stats
        segments.append(Segment(a, b, C, off, int(seg_stats[1])))
    sel = Selections(segments, n, k_max, pins)
    if keep_values:
        sel.values = kept
    names = ("triples", "visits", "redos", "entries", "touched", "waits", "yields", "direct")
    sel.stats = dict(zip(names, map(int, stats), strict=True))
    return sel


def column_values(values, column: int, m_max: int) -> np.ndarray:
    """C[m] for m = 2..m_max (NaN below): the DP's value of the best m keyframes from the
    segment's first frame to local frame ``column`` (``values``: one segment's ``(V, vo)``
    of ``keep_values``), bitwise the C curve of that prefix's own DP; m_max <= column + 1
    and at most the segment's own."""
    V, vo = values
    m = np.arange(2, m_max + 1)
    C = np.full(m_max + 1, np.nan)
    C[2:] = V[vo[m] + column - m + 1]
    return C


def level_offsets(n, m_max):
    """vo: level m of the DP values (local frames m - 1 .. n - 1) starts at V[vo[m]];
    V has vo[m_max + 1] entries (see _kernels/lazy.py)."""
    vo = np.zeros(m_max + 2, dtype=np.int64)
    vo[2:] = np.cumsum(n - np.arange(1, m_max + 1, dtype=np.int64) + 1)
    return vo


def sweep(mode, threads, *args, full=False, quiet=False):
    """One call of the lazy DP kernel (:func:`keyposes._kernels.lazy.lazy_dp`) for ``mode``
    built for ``threads`` (and for quiet runs: ``quiet``), with the kernel's arguments
    ``args``: the kernel without the rare steps, then, if it stopped at a column that needs
    one, the full kernel from there (``full``: the full kernel from the start)."""
    if full:
        lazy_dp(mode, threads, full=True, quiet=quiet)(*args)
        return
    j = lazy_dp(mode, threads, quiet=quiet)(*args)
    if j:
        lazy_dp(mode, threads, full=True, quiet=quiet)(*args[:-1], j)


def hold_starts(hold: np.ndarray) -> np.ndarray:
    """(N,) int64: the first frame of each frame's run of equal frames, from ``hold`` (the
    last frame of each frame's run, ``PreparedCurve.holds``)."""
    f = np.arange(hold.size, dtype=np.int64)
    first = np.ones(hold.size, dtype=bool)
    first[1:] = hold[1:] != hold[:-1]
    return np.maximum.accumulate(np.where(first, f, 0))


def run_workspace(n):
    """One kernel call's running minima over held frames, per level (see _kernels/lazy.py):
    runv (values) and runs (RUN_START -1: none yet)."""
    runs = np.zeros((3, n + 2), dtype=np.int64)
    runs[RUN_START] = -1
    return np.full(n + 2, np.inf), runs


def workspace(n, N, S):
    """One kernel call's own arrays for a segment of n frames (N in the take, S sphere
    parts), allocated here so that the kernel compiles no allocation: the memo (mi: stamps
    and seeds -1; mf), the table kernels' scratch (scr, arc), then the candidate lists
    (alive, dropped, revived, merged). See _kernels/lazy.py."""
    mi = np.zeros((n, 8), dtype=np.int32)
    mi[:, STAMP] = -1
    mi[:, SEED] = -1
    lists = np.empty((4, n), dtype=np.int64)
    return (mi, np.zeros((n, 4)), np.zeros((5, N)), np.zeros((S, 3)), lists[0], lists[1],
            lists[2], lists[3])


def machine_load() -> float:
    """The 1-minute load average (0.0 where the system has none)."""
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):
        return 0.0


def kernel_threads() -> int:
    """Threads for the lazy DP: Numba's (up to MAX_THREADS), fewer while the machine is busy
    (see LOAD_SLACK)."""
    threads = min(n_threads(), MAX_THREADS)
    cores = os.cpu_count() or 1
    while threads > 1 and machine_load() >= cores - threads + LOAD_SLACK:
        threads -= 1
    return threads


def run_polled(kernel, tasks, cells, progress=None, tick: float = POLL):
    """``kernel(*args)`` for every ``args`` in ``tasks``, each in a worker thread (they run
    together); meanwhile ``progress(done, total)`` (from ``cells``), if given, in this thread
    every ``tick`` seconds and once at the end. The results, in task order.

    ``cells`` is an int64 array ``[done, total, stop]``: a progress counter as
    :mod:`keyposes._progress` describes (the kernel raises ``done`` with atomic stores,
    ``_kernels.cells.publish``) and a stop cell the kernels poll: if the hook raises, a kernel
    raises, or this thread is interrupted (Ctrl-C), stop is set, the kernels return early, and
    the exception goes on (the partial results are discarded).
    """
    out = [None] * len(tasks)

    def work(t):
        try:
            out[t] = (True, kernel(*tasks[t]))
        except BaseException as exc:  # noqa: BLE001 - handed to the calling thread
            out[t] = (False, exc)
            cells[CELL_STOP] = 1

    workers = [threading.Thread(target=work, args=(t,), name="keyposes-kernel", daemon=True)
               for t in range(len(tasks))]
    for worker in workers:
        worker.start()
    try:
        for worker in workers:
            while worker.is_alive():
                worker.join(tick)
                if progress is not None and worker.is_alive():
                    progress(int(cells[CELL_DONE]), int(cells[CELL_TOTAL]))
    except BaseException:
        cells[CELL_STOP] = 1
        for worker in workers:
            worker.join()
        raise
    for ok, value in out:
        if not ok:
            raise value
    if progress is not None:  # at the end, also when the kernels finished before a tick
        progress(int(cells[CELL_DONE]), int(cells[CELL_TOTAL]))
    return [value for _, value in out]
