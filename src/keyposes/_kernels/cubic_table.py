"""The cubic error's table (``error_table(..., error="cubic")``): every interval's frame values
(``cubic.frame_term``, on the frame moments and the intervals' records of ``cubic.py``) in
vectorised passes over the frames, their maximum, and the direct fit where the Gram form has
cancelled. The lazy DP (``lazy.py``, CUBIC mode) evaluates the same frame values one at a
time, so its entries are bitwise these.

Layouts as in ``cubic.py``: ``G`` (N, N) the Gram matrix, bitwise symmetric, ``E`` (N, N)
receives the table's upper triangle from j = i + 4 (``E`` may be ``G`` itself), ``Am`` the
left half of the frame moments (N, 4, N) (``frame_moments(..., 1, False)``; the right half is
grown block by block, see :func:`cubic_frames`).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH, FASTMATH_FINITE
from keyposes._kernels.cubic import (
    LANES,
    MIN_SPAN,
    RECORD,
    TINY,
    cubic_direct,
    cubic_fits,
    frame_term,
    interval_constants,
)
from keyposes._kernels.lazy_ops import fma


@njit(cache=True, nogil=True, fastmath=FASTMATH, _nrt=False)
def _interval_frames(gi, gj, gd, Ar, Al, nk, rec, out, i, j):
    """out[f] = frame_term of every frame i < f < j of interval (i, j) (no reduction, so
    it vectorises; :func:`_bits_max` takes the maximum): ``gi``, ``gj`` Gram rows of i and j,
    ``Ar`` = Am[j - 1], ``Al`` = Am[i + 1] (4, N), ``rec`` the interval's record."""
    n = j - i
    k = interval_constants(nk[n], rec, gd[i], gd[j])
    inv = k[0]
    lo = i + 1
    gdv = gd[lo:j]
    giv = gi[lo:j]
    gjv = gj[lo:j]
    r0 = Ar[0, lo:j]
    r1 = Ar[1, lo:j]
    r2 = Ar[2, lo:j]
    r3 = Ar[3, lo:j]
    l0 = Al[0, lo:j]
    l1 = Al[1, lo:j]
    l2 = Al[2, lo:j]
    l3 = Al[3, lo:j]
    o = out[lo:j]
    for q in range(n - 1):
        t = float(2 * q + 2 - n) * inv  # frame f = i + 1 + q, t = (2 (f - i) - n) / n
        o[q] = frame_term(gdv[q], giv[q], gjv[q], r0[q], r1[q], r2[q], r3[q], l0[q], l1[q],
                          l2[q], l3[q], t, k)


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def _bits_max(bits, lo, hi):
    """The largest of the non-negative floats whose int64 bit patterns are bits[lo:hi]
    (ordered as the floats are), as bits: LLVM vectorises an integer maximum, not a float
    one."""
    v = bits[lo:hi]
    e = 0
    for q in range(hi - lo):
        e = max(e, v[q])
    return e


@njit(cache=True, nogil=True, fastmath=FASTMATH, _nrt=False)
def cubic_frames(G, gd, X, Am, nk, scale2, i0, i1, gT, R, F, out, bits, one, alpha, beta, E,
                 w):
    """Rows i0 .. i1 - 1 of the table from their records ``F`` (F[(i - i0) N + j], see
    :func:`cubic_fits`): ``E[i, j]`` = w sqrt(the largest frame_term) for j >= i + 4, or the
    direct fit's where that is at most TINY n scale2. ``Am`` holds the left half of the frame
    moments (Am[g, q, f], g < f); the right half's row j - 1 is grown in ``R`` (4, N) as j
    grows, the very sums of ``frame_moments`` in its order (``cubic.moment_step``: so its
    bits), from the Gram rows' lower triangles. ``gT`` (i1 - i0, N) receives the rows' Gram
    rows first (``E`` may be ``G`` itself: then only the later rows' lower triangles are read);
    ``out`` (N,) with ``bits`` its int64 view, ``one`` (1,) int64; ``alpha``, ``beta`` (D,)
    scratch. Returns the intervals recomputed directly."""
    N = G.shape[0]
    nb = i1 - i0
    direct = 0
    one_f = one.view(np.float64)
    for b in range(nb):
        for f in range(N):
            gT[b, f] = G[i0 + b, f]
    g0 = i0 + 1  # R holds the right moments up to g0 of the frames i0 < f <= g0
    for q in range(4):
        R[q, g0] = 0.0
    for j in range(i0 + MIN_SPAN, N):
        while g0 < j - 1:  # the term h = g of every frame i0 < f < g (frame_moments, side 0)
            g = g0 + 1
            row = G[g]
            x = row[g - 1]
            for q in range(4):
                R[q, g - 1] = x
                R[q, g] = 0.0
            r0 = R[0]
            r1 = R[1]
            r2 = R[2]
            r3 = R[3]
            for f in range(i0 + 1, g - 1):  # cubic.moment_step's operations, written out (its
                x = row[f]  # tuple kept LLVM from vectorising this loop: 10-15% of the table)
                wf = float(g - f)
                w2 = wf * wf
                r0[f] = r0[f] + x
                r1[f] = fma(wf, x, r1[f])
                r2[f] = fma(w2, x, r2[f])
                r3[f] = fma(w2 * wf, x, r3[f])
            g0 = g
        gj = G[j]
        for b in range(min(nb, j - i0 - MIN_SPAN + 1)):  # the rows i <= j - MIN_SPAN
            i = i0 + b
            _interval_frames(gT[b], gj, gd, R, Am[i + 1], nk, F[b * N + j], out, i, j)
            one[0] = _bits_max(bits, i + 1, j)
            emax = one_f[0]
            n = j - i
            if emax <= TINY * n * scale2:
                emax = cubic_direct(X, i, j, out, alpha, beta)
                direct += 1
            E[i, j] = w * math.sqrt(emax)
    return direct


def table_task(G, gd, X, Am, nk, sums, scale2, E, w, task, n_tasks, count):
    """Task ``task`` of ``n_tasks`` of the table: blocks ``task, task + n_tasks, ...`` of LANES
    rows (dealt round-robin, a few per thread, they balance the triangle), each its records
    (:func:`cubic_fits`), then its frames (:func:`cubic_frames`); both kernels are called
    from here, not from one another, so the records are the very ones the lazy DP's set-up
    computes. ``count`` is ``[rows done, rows]``. Returns the intervals recomputed directly."""
    N, D = X.shape
    N1, N2, P1, K2 = sums
    U = np.zeros((LANES, 3, D))
    Q = np.zeros((LANES, 6))
    wi = np.zeros((LANES, 3))
    F = np.zeros((LANES * N, RECORD))
    gT = np.zeros((LANES, N))
    R = np.zeros((4, N))
    out = np.zeros(N)
    one = np.zeros(1, dtype=np.int64)
    alpha = np.zeros(D)
    beta = np.zeros(D)
    blocks = range(task, -(-N // LANES), n_tasks)
    count[1] = len(blocks) * LANES
    direct = 0
    for blk in blocks:
        i0 = blk * LANES
        i1 = min(N, i0 + LANES)
        cubic_fits(G, gd, X, N1, N2, P1, K2, i0, i1, U, Q, wi, F, False)
        direct += cubic_frames(G, gd, X, Am, nk, scale2, i0, i1, gT, R, F, out,
                               out.view(np.int64), one, alpha, beta, E, w)
        count[0] += LANES
    return direct
