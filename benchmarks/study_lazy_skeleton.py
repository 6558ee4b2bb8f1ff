"""Issue 23's lazy skeleton tables, measured: how far a bounded evaluation could go.

The batch entry's cost on skeleton windows is the error table (every interval's playback,
O(T^3 J / 6)); issue 23 asks whether the additive all-k DP can do with part of it: an entry
e(i, j) matters only where ``V[m - 1, i] + e(i, j) <= V[m, j]`` for some level m, and a partial
evaluation (some in-between frames) bounds it from below (their largest for interval="max",
their sum over the number of in-betweens for "mean"). This script measures, on the
benchmark's windows (bench_many.skeleton_windows: 92 frames x 22 joints), what any such
scheme must still evaluate, knowing the exact results in advance (an oracle, so a floor):

* ``argmin``: entries that are some level's exact best predecessor at their column (a
  forward DP over all levels cannot avoid computing them exactly);
* ``fwd needed`` / ``fwd frames``: with the final per-level bests as thresholds
  (``tau = max_m V[m, j] - V[m - 1, i]``), the entries at or under their threshold (they must be
  evaluated to the end) and the frames evaluated in all if every other entry stops at the first
  point its bound exceeds the threshold, its frames taken largest first (the best order);
* ``fb needed`` / ``fb frames``: the same with the forward-backward threshold
  ``max over m <= k of C_k - V[m - 1, i] - W[k - m, j]`` (W the best cost from j to the last
  frame with k - m more intervals): only entries on some optimal k-set survive;
* ``lazy``: the bitwise-exact lazy DP the issue proposes (keyposes._kernels.skeleton_dp:
  column by column, every level; each level's best predecessor of the previous column, one
  frame on, evaluated first and exactly, then every other entry against its slack with the
  bests so far, in chunks of 8 frames from the middle out, abandoned once its bound exceeds
  the slack), for the additive and the minimax objective, checked against the table path's
  DP (C_k and back-pointers equal bitwise): the entries it touches, the frames it evaluates
  and its CPU time against the table path's;
* ``sines``: the CPU time of the slerp angles alone (an atan2 and a sine per interval and
  slerped joint: what any evaluation of an entry needs first).

Run from the repository root (quiet machine preferred; the numbers are fractions and CPU
times)::

    PYTHONPATH=src python benchmarks/study_lazy_skeleton.py --windows 8
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from numba import njit

from bench_many import PARENTS_LAFAN, skeleton_windows
from keyposes._kernels.dp import minimax_dp
from keyposes._kernels.many import lower_valid
from keyposes._kernels.skeleton import (
    FRAME_MAX,
    FRAME_MEAN,
    JOINT_SUM,
    frame_errors,
    global_positions,
    interval_distances,
    interval_error,
    interval_sines,
    interval_work,
    scratch,
    skeleton_table,
)
from keyposes._kernels.skeleton_dp import MARGIN, lazy_dp


@njit(cache=True)
def frame_table(lq, root, offsets, parents, joint_mode):
    """F[i, j, k]: the error of in-between k of interval (i, j); the mean and max tables."""
    T, J = lq.shape[0], lq.shape[1]
    R, G, P, D, S, Fb = scratch(T, J)
    rot, sign, k2, dd = interval_work(parents, T)
    global_positions(lq, root, offsets, parents, R)
    F = np.zeros((T, T, T))
    Emean = np.zeros((T, T))
    Emax = np.zeros((T, T))
    for i in range(T - 2):
        for j in range(i + 2, T):
            interval_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, k2, dd,
                               i, j)
            frame_errors(D, 0, j - i - 1, J, joint_mode, Fb)
            F[i, j, : j - i - 1] = Fb[: j - i - 1]
            Emean[i, j] = interval_error(Fb, j - i - 1, FRAME_MEAN)
            Emax[i, j] = interval_error(Fb, j - i - 1, FRAME_MAX)
    return F, Emean, Emax


@njit(cache=True)
def _entry(E, i, j):
    return E[i, j] if j - i >= 2 else 0.0


@njit(cache=True)
def oracle(F, E, maxmode):
    """(argmin, fwd needed, fwd frames, fb needed, fb frames, the median over entries of
    the entry over its forward threshold): fractions of the entries / of the table's frames
    (see the module)."""
    T = E.shape[0]
    V = np.full((T + 1, T), np.inf)
    V[1, 0] = 0.0
    for m in range(2, T + 1):
        for j in range(m - 1, T):
            b = np.inf
            for i in range(m - 2, j):
                b = min(b, V[m - 1, i] + _entry(E, i, j))
            V[m, j] = b
    W = np.full((T, T), np.inf)  # W[s, j]: best cost from j to T - 1 in s intervals
    W[0, T - 1] = 0.0
    for s in range(1, T):
        for j in range(T - 1 - s, -1, -1):
            b = np.inf
            for i in range(j + 1, T):
                b = min(b, W[s - 1, i] + _entry(E, j, i))
            W[s, j] = b
    n_ent = 0
    n_arg = 0
    frames = 0
    need = np.zeros(2)
    work = np.zeros(2)
    ratio = np.zeros(T * T)
    for j in range(2, T):
        for i in range(j - 1):
            n = j - i - 1
            n_ent += 1
            frames += n
            e = E[i, j]
            fwd = -np.inf
            fb = -np.inf
            arg = False
            for m in range(2, i + 3):
                if V[m - 1, i] == np.inf:
                    continue
                fwd = max(fwd, V[m, j] - V[m - 1, i])
                arg = arg or V[m - 1, i] + e == V[m, j]
                for k in range(m, T + 1):
                    s = k - m
                    if s > T - 1 - j or W[s, j] == np.inf or (s == 0 and j != T - 1):
                        continue
                    fb = max(fb, V[k, T - 1] - V[m - 1, i] - W[s, j])
            n_arg += arg
            ratio[n_ent - 1] = e / fwd if fwd > 0 else np.inf
            for q, tau in enumerate((fwd, fb)):
                if e <= tau + MARGIN * abs(tau):
                    need[q] += 1
                    work[q] += n
                    continue
                f = np.sort(F[i, j, :n])[::-1]
                c = 1
                if not maxmode:
                    acc = 0.0
                    c = 0
                    while acc <= tau * n:
                        acc += f[c]
                        c += 1
                work[q] += c
    return (n_arg / n_ent, need[0] / n_ent, work[0] / frames, need[1] / n_ent,
            work[1] / frames, np.median(ratio[:n_ent]))


@njit(cache=True)
def table_dp(lq, root, offsets, parents, joint_mode, frame_mode, k_max, off, work,
             additive):
    """The batch entry's table path: the whole table (lower triangle), then the DP."""
    n = lq.shape[0]
    E = np.zeros((n, n))
    skeleton_table(lq, root, offsets, parents, joint_mode, frame_mode, E, work, True)
    valid = lower_valid(E, n)
    C, _ = minimax_dp(E.reshape(n * n), valid, n, k_max, True, off, additive, n)
    return C


@njit(cache=True)
def all_sines(lq, parents, work):
    """The slerp angles and sines of every interval (what every entry needs first)."""
    n = lq.shape[0]
    rot, sign, k2, dd = interval_work(parents, n)
    S = work[4]
    total = 0.0
    for i in range(n - 2):
        for j in range(i + 2, n):
            interval_sines(lq, i, j, rot, S, sign, k2, dd)
            total += S[rot[0], j - i]
    return total


def cpu(f, *args, reps=3):
    """(result, median CPU seconds) of f(*args)."""
    times = []
    for _ in range(reps):
        t0 = time.process_time()
        out = f(*args)
        times.append(time.process_time() - t0)
    return out, float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--windows", type=int, default=8)
    a = parser.parse_args()
    T = 92
    q, root, off = skeleton_windows(np.random.default_rng(0), a.windows)
    work = scratch(T, q.shape[2])
    print(f"load average {os.getloadavg()}; {a.windows} windows of {T} frames x {q.shape[2]} "
          f"joints, frame error = sum over joints (the benchmark's)")
    total = sum((g - 1) * (T - g) for g in range(2, T))
    rows = {(i, o): [] for i in ("mean", "max") for o in ("sum", "max")}
    stats = {"mean": [], "max": []}
    for b in range(a.windows):
        F, Emean, Emax = frame_table(q[b], root[b], off, PARENTS_LAFAN, JOINT_SUM)
        for name, E, mode in (("mean", Emean, FRAME_MEAN), ("max", Emax, FRAME_MAX)):
            stats[name].append(oracle(F, E, mode == FRAME_MAX))
            for objective in ("sum", "max"):
                add = objective == "sum"
                o1 = np.zeros((T + 1, T), dtype=np.uint16)
                o2 = np.zeros((T + 1, T), dtype=np.uint16)
                (C1, frames, touched), t_lazy = cpu(lazy_dp, q[b], root[b], off,
                                                    PARENTS_LAFAN, JOINT_SUM, mode, T, o1,
                                                    work, add)
                C2, t_table = cpu(table_dp, q[b], root[b], off, PARENTS_LAFAN, JOINT_SUM,
                                  mode, T, o2, work, add)
                same = np.array_equal(C1[2:], C2[2:]) and np.array_equal(o1, o2)
                rows[name, objective].append((touched / ((T - 1) * (T - 2) // 2),
                                              frames / total, same, t_lazy, t_table))
    for name, r in stats.items():
        med = np.median(np.array(r), axis=0)
        print(f"interval={name}, objective sum, oracle (fractions of entries / of frames): "
              f"argmin entries {med[0]:.3f}; fwd needed {med[1]:.3f}, fwd frames "
              f"{med[2]:.3f}; fb needed {med[3]:.4f}, fb frames {med[4]:.3f}; entry / fwd "
              f"threshold {med[5]:.2f} (median)")
    for (name, objective), r in rows.items():
        r = np.array(r, dtype=float)
        med = np.median(r, axis=0)
        print(f"interval={name}, objective {objective}: lazy DP touches {med[0]:.3f} of the "
              f"entries, evaluates {med[1]:.3f} of the frames, bitwise the table path's on "
              f"{int(r[:, 2].sum())} of {len(r)} windows; CPU {med[3] * 1e3:.1f} ms against "
              f"{med[4] * 1e3:.1f} ms for table + DP (median per window)")
    _, t_sines = cpu(all_sines, q[0], PARENTS_LAFAN, work)
    print(f"slerp angles and sines of all 4,095 intervals alone: {t_sines * 1e3:.2f} ms CPU "
          f"per window")


if __name__ == "__main__":
    main()
