"""Minimax dynamic programme over an error table, for every number of keyframes at once.

Layouts: the table of one segment is packed by columns, ``T[j * (j - 1) // 2 + i] = E[a + i,
a + j]`` for local frames 0 <= i < j < n, so the scan over predecessors of ``j`` is contiguous.
Back-pointers ``off[m, j] = j - i`` (uint16 when n < 65,536, else uint32) give the predecessor
of local frame ``j`` in the optimal ``m``-set ending at ``j``.
"""

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def pack_columns(E, a, n):
    """Pack the table of frames a..a+n-1 by columns and test the inclusion bound per column.

    Serial: O(n^2) against the table's O(n^3), and a parallel launch costs a scheduler time
    slice (~15 ms) whenever the other core is busy, 50x the work of a 600-frame window.

    ``valid[j]`` is True when E[i, j] >= E[i', j] / 2 for every i < i' < j: the condition
    under which the DP may stop scanning column j early. It holds for interpolation error on
    position parts (docs/definitions.md, Exactness notes) and is checked here exactly, so
    any table is safe to prune.
    """
    T = np.empty(n * (n - 1) // 2)
    valid = np.zeros(n, dtype=np.bool_)
    for j in range(1, n):
        base = j * (j - 1) // 2
        ok = True
        run_max = 0.0
        for i in range(j - 1, -1, -1):
            e = E[a + i, a + j]
            T[base + i] = e
            if e < 0.5 * run_max:
                ok = False
            run_max = max(run_max, e)
        valid[j] = ok
    return T, valid


# Levels of the DP computed in one sweep over the columns (see minimax_dp).
SWEEP_LEVELS = 32


@njit(cache=True, nogil=True)
def minimax_dp(T, valid, n, k_max, prune, off, additive=False, row=0):
    """C_m = min over m-sets of the largest table value, for m = 2..k_max; fills ``off``.

    ``additive``: the sum of the set's table values instead of the largest (the additive
    objective, C_m[j] = min over i of C_{m-1}[i] + E[i, j]); everything else is the same.
    ``row`` > 0: column j's values are at ``T[j * row + i]`` instead of packed (the lower
    triangle of a flattened (n, row) table holding ``E[j, i] = E[i, j]``).

    Tie rule: among predecessors with bitwise-equal value the smallest wins. Pruning stops the
    downward scan of column j once half the largest E[i', j] seen exceeds the best value,
    which (where ``valid[j]``) every remaining predecessor's E[i, j] also exceeds, and so
    (C_{m-1} >= 0) its value, max or sum. The stop is strict, so no tie is lost. Returns (C,
    inner iterations). No fastmath: inf sentinels.

    Column j of level m needs level m - 1 at columns < j only, so one sweep over the columns
    computes ``SWEEP_LEVELS`` levels: each packed column is read from memory once per sweep
    and reused from cache by its levels, not fetched again for every level.
    """
    C = np.full(k_max + 1, np.nan)
    V = np.full((SWEEP_LEVELS + 1, n), np.inf)  # V[t]: level m0 - 1 + t of this sweep
    V[0, 0] = 0.0  # level 1: only the first frame
    iters = 0
    for m0 in range(2, k_max + 1, SWEEP_LEVELS):
        n_lev = min(SWEEP_LEVELS, k_max + 1 - m0)
        V[1:] = np.inf
        for j in range(m0 - 1, n):
            base = j * row if row > 0 else j * (j - 1) // 2
            check = prune and valid[j]
            for t in range(n_lev):
                m = m0 + t
                if j < m - 1:
                    break  # and so for every later level of this column
                lo = m - 2
                best = np.inf
                arg = j - 1
                seen = 0.0
                for i in range(j - 1, lo - 1, -1):
                    e = T[base + i]
                    if check and 0.5 * seen > best:
                        break
                    iters += 1
                    p = V[t, i]
                    if additive:
                        v = p + e
                    else:
                        v = p if p > e else e
                    if v <= best:
                        best = v
                        arg = i
                    if e > seen:
                        seen = e
                V[t + 1, j] = best
                off[m, j] = j - arg
        for t in range(n_lev):
            C[m0 + t] = V[t + 1, n - 1]
        V[0] = V[n_lev]
    return C, iters


@njit(cache=True, nogil=True)
def backtrack(off, m, last):
    """Local frames of the optimal m-set ending at local frame ``last``."""
    out = np.empty(m, dtype=np.int64)
    j = last
    for q in range(m - 1, 0, -1):
        out[q] = j
        j -= np.int64(off[q + 1, j])
    out[0] = j
    return out


@njit(cache=True, nogil=True)
def accumulate(off, last, ms, weights, h, start, skip_last):
    """h[start + f] += weights[q] for every frame f of the optimal ms[q]-set.

    ``skip_last`` leaves out the set's last frame (shared with the next segment).
    """
    for q in range(ms.shape[0]):
        m = ms[q]
        w = weights[q]
        if w == 0.0:
            continue
        j = last
        if not skip_last:
            h[start + j] += w
        for level in range(m, 1, -1):
            j -= np.int64(off[level, j])
            h[start + j] += w


@njit(cache=True, nogil=True)
def minmax_convolve(F, C, n_max, additive=False):
    """H[n] = min over c of max(F[n - c], C[c]) (``additive``: of F[n - c] + C[c]); ties
    give the smallest c. Arrays by count.

    ``F`` and ``C`` are indexed by number of intervals (inf where impossible); returns
    (H, choice) for n = 0..n_max.
    """
    H = np.full(n_max + 1, np.inf)
    choice = np.zeros(n_max + 1, dtype=np.int64)
    for n in range(n_max + 1):
        best = np.inf
        arg = 0
        for c in range(1, min(n, C.shape[0] - 1) + 1):
            if n - c >= F.shape[0]:
                continue
            v = F[n - c] + C[c] if additive else max(F[n - c], C[c])
            if v < best:
                best = v
                arg = c
        H[n] = best
        choice[n] = arg
    return H, choice


@njit(cache=True, nogil=True)
def allocation_weights(choices, ks, counts):
    """Per segment s and its number of keyframes m, the sum of 1/K over the totals K in ks
    whose optimal allocation gives segment s exactly m keyframes. ``choices[s, n]`` is the
    number of intervals segment s takes when segments 0..s share n intervals."""
    S = choices.shape[0]
    W = np.zeros((S, counts.max() + 1))
    for q in range(ks.shape[0]):
        K = ks[q]
        n = K - 1
        for s in range(S - 1, 0, -1):
            c = choices[s, n]
            W[s, c + 1] += 1.0 / K
            n -= c
        W[0, n + 1] += 1.0 / K
    return W


@njit(cache=True, nogil=True)
def cut_inclusion(off, last, cut, k_max):
    """How often a window's optimal sets contain frame ``cut``, by what precedes it.

    For each optimal k-set of the window (k = 2..k_max, ending at local frame ``last``), m =
    1 + its number of frames before ``cut``. Returns q with q[m] = the fraction of those sets
    with that m that contain ``cut`` (1 where no set has that m): an estimate of how often
    the exact method would choose ``cut`` when the part up to it has m keyframes.
    """
    num = np.zeros(cut + 2)
    den = np.zeros(cut + 2)
    for k in range(2, k_max + 1):
        j = last
        before = 0
        has_cut = False
        for level in range(k, 0, -1):
            if j < cut:
                before += 1
            elif j == cut:
                has_cut = True
            if level > 1:
                j -= np.int64(off[level, j])
        m = before + 1
        den[m] += 1.0
        if has_cut:
            num[m] += 1.0
    q = np.ones(cut + 2)
    for m in range(cut + 2):
        if den[m] > 0:
            q[m] = num[m] / den[m]
    return q
