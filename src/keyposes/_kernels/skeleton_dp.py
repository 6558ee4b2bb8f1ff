"""The all-k DP of one skeleton window (additive or minimax) without its whole table, for
interval="max": entries evaluated only as far as they can matter.

:func:`lazy_dp` gives what ``dp.minimax_dp(E, ..., additive)`` gives on the window's skeleton
playback table ``E`` (:func:`skeleton.skeleton_table`), bitwise: C_m and the back-pointers,
ties to the smallest predecessor. Column by column, every level at once: level m's best B_m
at column j starts from the predecessor j - 1 (an interval without in-betweens, error 0);
each level's best predecessor of the previous column, one frame on, is evaluated first
(exactly), then every other entry e(i, j). It can change level m only if ``V[m - 1, i] +
e(i, j) <= B_m`` (additive), or ``V[m - 1, i] <= B_m`` and ``e(i, j) <= B_m`` (minimax): only if
e(i, j) is at most its slack, ``max_m B_m - V[m - 1, i]``, or the largest such B_m. An entry
with no slack is skipped; the others are evaluated a chunk of in-between frames at a time,
the middle chunk first (the frames furthest from both keys stray furthest), and abandoned
once a lower bound from their frames so far exceeds the slack strictly (additive: by a
margin for the rounding of the sums): their largest error (interval="max"; exact), or their
sum over the number of in-betweens shrunk by the sum's rounding bound (interval="mean"). An
abandoned entry would neither win nor tie at any level, so the result is the full table's.
An entry evaluated to the end is the table's value bitwise: each frame by the same code
(:func:`skeleton.frame_distances`, :func:`skeleton.frame_errors`; a frame's value does not
depend on the others computed with it), combined in frame order by
:func:`skeleton.interval_error`.

Measured (benchmarks/study_lazy_skeleton.py, 92 frames x 22 joints, medians of 8 windows):
with objective="sum" and interval="max" it evaluates 44% of the table's frames in ~0.7x the
table path's CPU time; with interval="mean" 85% in ~1.1x (a partial sum bounds a mean
weakly: even knowing every level's final best, 71% of the frames would be needed); with the
minimax objective every frame (the few-key levels' bests exceed nearly every entry). The
batch entry uses it for objective="sum", interval="max" only.
"""

import numpy as np
from numba import njit

from keyposes._kernels.skeleton import (
    FRAME_MAX,
    frame_distances,
    frame_errors,
    global_positions,
    interval_error,
    interval_sines,
    interval_work,
)

# In-between frames evaluated between two checks of an entry's bound (one vector of lanes).
CHUNK = 8

# An entry is abandoned when its bound exceeds its slack by this much of the column's
# largest level value (the slack's and the comparison's rounding are ~1e-16 of it).
MARGIN = 1e-12


@njit(cache=True, nogil=True)
def lazy_entry(lq, root, offsets, parents, rot, work, sign, k2, dd, i, j, joint_mode,
               frame_mode, limit):
    """(value, True, frames): e(i, j) bitwise the table's; or (bound, False, frames) once a
    lower bound of it exceeds ``limit``."""
    R, G, P, D, S, F = work
    J = lq.shape[1]
    n = j - i - 1
    interval_sines(lq, i, j, rot, S, sign, k2, dd)
    chunks = (n + CHUNK - 1) // CHUNK
    lo = (chunks - 1) // 2  # the middle chunk first, then alternately after and before it
    hi = lo + 1
    part = 0.0
    shrink = 1.0 - (4.0 * n + 8.0) * 2.0**-52  # fl(part) / n * shrink <= fl(sum) / n
    done = 0
    for q in range(chunks):
        if (q % 2 == 0 and lo >= 0) or hi >= chunks:
            c = lo
            lo -= 1
        else:
            c = hi
            hi += 1
        k0 = c * CHUNK
        k1 = min(n, k0 + CHUNK)
        frame_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, i, j, k0, k1)
        frame_errors(D, k0, k1, J, joint_mode, F)
        done += k1 - k0
        for k in range(k0, k1):
            part = max(part, F[k]) if frame_mode == FRAME_MAX else part + F[k]
        if done < n:
            bound = part if frame_mode == FRAME_MAX else part / n * shrink
            if bound > limit:
                return bound, False, done
    return interval_error(F, n, frame_mode), True, done


@njit(cache=True, nogil=True)
def lazy_dp(lq, root, offsets, parents, joint_mode, frame_mode, k_max, off, work, additive):
    """(C, frames evaluated, entries touched): the all-k DP of the window's skeleton table,
    as ``minimax_dp(..., additive)`` gives it, each entry evaluated
    only while it can still reach some level's best so far (see the module): first,
    exactly, each level's best predecessor of the previous column (one frame on: level m's
    best rarely moves far), then every other entry against its slack."""
    n = lq.shape[0]
    rot, sign, k2, dd = interval_work(parents, n)
    global_positions(lq, root, offsets, parents, work[0])
    V = np.full((k_max + 1, n), np.inf)
    V[1, 0] = 0.0
    B = np.empty(k_max + 1)
    A = np.zeros(k_max + 1, dtype=np.int64)
    prev = np.zeros(k_max + 1, dtype=np.int64)
    stamp = np.full(n, -1)
    frames = 0
    touched = 0
    for j in range(1, n):
        top = min(k_max, j + 1)
        largest = 0.0
        for m in range(2, top + 1):
            prev[m] = A[m] + 1 if m < top else j - 1  # the last column's, one frame on
            B[m] = V[m - 1, j - 1] + 0.0  # predecessor j - 1: no in-betweens, error 0
            A[m] = j - 1
            if m > 2:  # level 2 has the one predecessor 0 (B[2] = inf until it is seen)
                largest = max(largest, B[m])
        for m in range(2, top + 1):
            i = prev[m]
            if i < 0 or i >= j - 1 or stamp[i] == j:
                continue
            stamp[i] = j
            e, _, used = lazy_entry(lq, root, offsets, parents, rot, work, sign, k2, dd, i, j,
                                    joint_mode, frame_mode, np.inf)
            frames += used
            touched += 1
            _update(V, B, A, i, min(top, i + 2), e, additive)
        for i in range(j - 2, -1, -1):
            if stamp[i] == j:
                continue
            levels = min(top, i + 2)  # V[m - 1, i] is finite for m <= i + 2
            slack = -np.inf
            for m in range(2, levels + 1):
                if additive:
                    slack = max(slack, B[m] - V[m - 1, i])
                elif V[m - 1, i] <= B[m]:
                    slack = max(slack, B[m])
            if slack < 0.0:  # worse than every level's best before adding e >= 0
                continue
            # max(V, e) compares exactly: the bound alone must exceed the slack.
            limit = slack + MARGIN * largest if additive else slack
            e, exact, used = lazy_entry(lq, root, offsets, parents, rot, work, sign, k2, dd,
                                        i, j, joint_mode, frame_mode, limit)
            frames += used
            touched += 1
            if exact:
                _update(V, B, A, i, levels, e, additive)
        for m in range(2, top + 1):
            V[m, j] = B[m]
            off[m, j] = j - A[m]
    C = np.full(k_max + 1, np.nan)
    for m in range(2, k_max + 1):
        C[m] = V[m, n - 1]
    return C, frames, touched


@njit(cache=True, nogil=True)
def _update(V, B, A, i, levels, e, additive):
    """Predecessor i with entry e at levels 2..levels: the smaller value (V + e, or the
    larger of the two) wins, of equal ones the smaller predecessor (the DP's tie rule, in
    whatever order entries come)."""
    for m in range(2, levels + 1):
        p = V[m - 1, i]
        if additive:
            v = p + e
        else:
            v = p if p > e else e
        if v < B[m] or (v == B[m] and i < A[m]):
            B[m] = v
            A[m] = i
