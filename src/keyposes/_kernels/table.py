"""Error-table kernels.

Layouts: ``X`` is (N, D) float64 C-contiguous, already detrended (interpolation error) or
centred (line error). ``GE`` is an (N, N) float64 buffer holding the Gram matrix ``X @ X.T`` on
entry; on exit its upper triangle holds the error table and everything else is zero. Rows are
independent: row ``i`` reads its own row (copied first), the diagonal and the lower triangles of
later rows, and writes only ``GE[i, i+1:]``, so tasks over rows are race-free.

Sphere parts ``P`` are (S, N, 3) unit vectors with ``wr[s] = weight * radius``; their
kernels are in ``sphere.py``.
"""

import math

import numpy as np
from numba import njit, prange

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._kernels.sphere import (  # noqa: F401 - arcs, exact: other kernels import them here
    max_range,
    sphere_arcs,
    sphere_exact,
    sphere_interval,
)

# An interval whose largest squared residual is below TINY * (largest squared norm of the
# detrended data) is recomputed directly: there the Gram form has lost too many digits.
TINY = 1e-8
# Rows computed together: they share each later row's pass through memory and form the
# vector lanes of the interpolation kernel.
BLOCK = 32
# Line error: a Gram value's rounding bound is LINE_ROUNDING * (D + 4) times the squared norms
# involved (see line_gram); 4 eps covers the sums of Gram entries and the quotient.
LINE_ROUNDING = 4.0 * 2.220446049250313e-16


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def interp_sq_frame(X, i, j, f, t):
    """|X_f - lerp(X_i, X_j, t)|^2, O(D) (t = (f - i) / (j - i))."""
    a = 1.0 - t
    s = 0.0
    for d in range(X.shape[1]):
        r = X[f, d] - a * X[i, d] - t * X[j, d]
        s += r * r
    return s


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interp_sq_direct(X, i, j, out):
    """out[f] = |X_f - lerp(X_i, X_j, t)|^2 for i < f < j, O((j - i) D)."""
    inv = 1.0 / (j - i)
    for f in range(i + 1, j):
        out[f] = interp_sq_frame(X, i, j, f, (f - i) * inv)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def line_sq_frame(X, i, j, f):
    """Squared distance of X_f to the line through X_i, X_j (to X_i if they coincide),
    from the residual itself: (X_f - X_i) - c (X_j - X_i), c = <X_f - X_i, v> / |v|^2."""
    D = X.shape[1]
    uv = 0.0
    vv = 0.0
    for d in range(D):
        v = X[j, d] - X[i, d]
        uv += (X[f, d] - X[i, d]) * v
        vv += v * v
    c = uv / vv if vv > 0.0 else 0.0
    s = 0.0
    for d in range(D):
        r = (X[f, d] - X[i, d]) - c * (X[j, d] - X[i, d])
        s += r * r
    return s


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _line_sq_direct(X, i, j, out):
    """out[f] = squared distance of X_f to the line through X_i, X_j for i < f < j."""
    for f in range(i + 1, j):
        out[f] = line_sq_frame(X, i, j, f)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def line_gram(gjf, gif, pff, gdf, gii, gij, gdj, inv_c2, rnd):
    """(q, delta): a frame's squared line distance from Gram entries, q = |u|^2 - <u, v>^2 /
    |v|^2 with u = X_f - X_i, v = X_j - X_i, and a bound on its rounding error.

    Gram entries carry an error of at most ~D eps times the squared norms involved; through
    the quotient it grows by (1 + |u| / |v|)^2 <= 2 (1 + |u|^2 / |v|^2), so
    delta = rnd (|X_f|^2 + |X_i|^2 + |X_j|^2) (1 + |u|^2 / |v|^2) with rnd = LINE_ROUNDING
    (D + 4). The difference cancels where q is small next to its terms: there delta > q.
    """
    uv = gjf - gif - gij + gii
    q = pff - uv * uv * inv_c2
    delta = rnd * (gdf + gii + gdj) * (1.0 + max(pff, 0.0) * inv_c2)
    return q, delta


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _line_max(gj, goff, X, gd, i, j, scale2, gi, pf, out):
    """Largest squared line distance over i < f < j, with an error relative to the entry.

    The Gram form gives each frame's value q and its rounding bound delta (:func:`line_gram`)
    in O(1); every frame that may be the largest (q + delta >= the largest q - delta) is then
    recomputed from its residual (:func:`line_sq_frame`, O(D)), and the entry is the largest
    of those. A chord that is tiny next to the data (|v|^2 <= TINY * scale2) is measured
    directly throughout. ``out`` is scratch.
    """
    gii = gd[i]
    gij = gi[j]
    gdj = gd[j]
    c2 = gii + gdj - 2.0 * gij  # |X_j - X_i|^2
    emax = 0.0
    if c2 > TINY * scale2:
        inv_c2 = 1.0 / c2
        rnd = LINE_ROUNDING * (X.shape[1] + 4)
        low = -1.0e300
        for f in range(i + 1, j):
            q, delta = line_gram(gj[f + goff], gi[f], pf[f], gd[f], gii, gij, gdj, inv_c2, rnd)
            out[f] = q
            low = max(low, q - delta)
        for f in range(i + 1, j):
            q, delta = line_gram(gj[f + goff], gi[f], pf[f], gd[f], gii, gij, gdj, inv_c2, rnd)
            if q + delta >= low:
                emax = max(emax, line_sq_frame(X, i, j, f))
    else:
        for f in range(i + 1, j):
            emax = max(emax, line_sq_frame(X, i, j, f))
    return emax


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _gram_row_prepare(GE, gd, i, gi, pf):
    """Copy row ``i`` of the Gram matrix into ``gi`` and set pf[f] = |X_f - X_i|^2."""
    gii = gd[i]
    for f in range(i, GE.shape[0]):
        gi[f] = GE[i, f]
        pf[f] = gd[f] - 2.0 * gi[f] + gii


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interp_term(pff, gif, gjf, c1, c2, t):
    """|X_f - lerp(X_i, X_j, t)|^2 from Gram entries: pff = |X_f - X_i|^2, gif = G[i, f],
    gjf = G[f, j], c1 = 2 G[i, j] - 2 G[i, i], c2 = |X_j - X_i|^2. Every kernel that computes
    an interpolation entry evaluates this very expression (see _config: no reassociation), so
    an entry is bitwise the same whichever kernel computed it."""
    return pff + t * (2.0 * gif - 2.0 * gjf + c1 + t * c2)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _interp_max(gi, gj, goff, pf, i, j, c1, c2):
    """max over i < f < j of |X_f - lerp(X_i, X_j, t)|^2 from Gram rows (``gj[f + goff] =
    G[f, j]``), in four chains."""
    inv = 1.0 / (j - i)
    e0 = e1 = e2 = e3 = 0.0
    f = i + 1
    while f + 3 < j:
        t = (f - i) * inv
        e0 = max(e0, interp_term(pf[f], gi[f], gj[f + goff], c1, c2, t))
        t = (f + 1 - i) * inv
        e1 = max(e1, interp_term(pf[f + 1], gi[f + 1], gj[f + 1 + goff], c1, c2, t))
        t = (f + 2 - i) * inv
        e2 = max(e2, interp_term(pf[f + 2], gi[f + 2], gj[f + 2 + goff], c1, c2, t))
        t = (f + 3 - i) * inv
        e3 = max(e3, interp_term(pf[f + 3], gi[f + 3], gj[f + 3 + goff], c1, c2, t))
        f += 4
    while f < j:
        t = (f - i) * inv
        e0 = max(e0, interp_term(pf[f], gi[f], gj[f + goff], c1, c2, t))
        f += 1
    return max(max(e0, e1), max(e2, e3))


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _gram_interval(gj, goff, X, gd, i, j, line, scale2, gi, pf, out, store):
    """Largest squared position residual over i < f < j (>= 0), from the Gram matrix; with
    ``store`` the interpolation residuals themselves go into ``out[f]`` (line error: see
    :func:`_line_max`; ``out`` is scratch).

    ``gi[f] = G[i, f]``, ``pf[f] = |X_f - X_i|^2`` and ``gj[f + goff] = G[f, j]``: a row of
    the full Gram matrix (``goff = 0``) or of a band layout. Interpolation intervals whose
    residuals are all tiny compared with the data (where the Gram form has cancelled) are
    recomputed directly from ``X``.
    """
    if line:
        return _line_max(gj, goff, X, gd, i, j, scale2, gi, pf, out)
    gii = gd[i]
    gij = gi[j]
    c2 = gii + gd[j] - 2.0 * gij  # |X_j - X_i|^2
    c1 = 2.0 * gij - 2.0 * gii
    if store:
        inv = 1.0 / (j - i)
        for f in range(i + 1, j):
            out[f] = interp_term(pf[f], gi[f], gj[f + goff], c1, c2, (f - i) * inv)
        emax = max_range(out, i + 1, j)
    else:
        emax = _interp_max(gi, gj, goff, pf, i, j, c1, c2)
    if emax <= TINY * scale2:
        interp_sq_direct(X, i, j, out)
        emax = max_range(out, i + 1, j)
    return emax


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interval_error(gj, goff, X, gd, i, j, line, scale2, gi, pf, out, has_pos, P, wr, w2, arc,
              lo, hi):
    """E[i, j]: the position part from Gram rows (see :func:`_gram_interval`) and the sphere
    parts ``P`` (weights ``wr``), combined; ``w2`` is the squared position weight."""
    has_sph = P.shape[0] > 0
    emax = 0.0
    if has_pos:
        emax = _gram_interval(gj, goff, X, gd, i, j, line, scale2, gi, pf, out, has_sph)
    if not has_sph:
        return math.sqrt(w2 * emax)
    for f in range(i + 1, j):
        out[f] = w2 * max(out[f], 0.0) if has_pos else 0.0
    return math.sqrt(sphere_interval(P, wr, i, j, out, arc, lo, hi))


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def row_scratch(M, S):
    """Per-task scratch of the table kernels for M frames and S sphere parts: (gi, pf, out,
    lo, hi, arc, gT, pT, lanes, inv, c1, c2, e); see _error_table and interp_lanes."""
    return (np.zeros((BLOCK, M)), np.zeros((BLOCK, M)), np.zeros(M), np.empty(M),
            np.empty(M), np.empty((S, 3)), np.zeros((M, BLOCK + 1)), np.zeros((M, BLOCK + 1)),
            np.arange(BLOCK).astype(np.float64), np.empty(BLOCK), np.empty(BLOCK),
            np.empty(BLOCK), np.empty(BLOCK))


# No held frames (see interp_lanes_held): the band kernels' rows.
NO_HOLD = np.zeros(0, dtype=np.int64)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interp_lanes(gj, goff, X, gd, i0, j, scale2, gT, pT, lanes, inv, c1, c2, e, w2, out):
    """:func:`interp_lanes_held` without held frames."""
    interp_lanes_held(gj, goff, X, gd, i0, j, scale2, gT, pT, lanes, inv, c1, c2, e, w2, out,
                      NO_HOLD)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interp_lanes_held(gj, goff, X, gd, i0, j, scale2, gT, pT, lanes, inv, c1, c2, e, w2, out,
                      hold):
    """e[b] = E[i0 + b, j] for the BLOCK rows of a block at once, all with i0 + BLOCK <= j.

    The lanes b are independent maxima, so the inner loop over b vectorises where a single
    max reduction over f would not. ``gj[f + goff] = G[f, j]`` (a row of the full Gram
    matrix with ``goff = 0``, or of a band layout), ``gT[f, b] = G[i0 + b, f]`` and
    ``pT[f, b] = |X_f - X_{i0+b}|^2`` hold the block's rows transposed; ``lanes[b] = b`` as
    floats. ``out`` (N,) is contiguous scratch: every array a helper gets has one layout, so
    each helper compiles once (a column of ``pT`` compiled two of them a second time).
    ``hold`` (N,) or empty: ``hold[i]`` the last frame of the run of frames equal to frame i
    (``_prepared.hold_ends``); an interval inside a run is 0, its exact value, without the
    direct recomputation below (every frame of a hold would cost O(N D) per interval).
    """
    for b in range(BLOCK):
        i = i0 + b
        gij = gT[j, b]
        inv[b] = 1.0 / (j - i)
        c2[b] = gd[i] + gd[j] - 2.0 * gij
        c1[b] = 2.0 * gij - 2.0 * gd[i]
        e[b] = 0.0
    # frames inside the block: only the lanes with i < f
    for f in range(i0 + 1, i0 + BLOCK):
        gjf = gj[f + goff]
        for b in range(f - i0):
            t = (f - i0 - b) * inv[b]
            e[b] = max(e[b], interp_term(pT[f, b], gT[f, b], gjf, c1[b], c2[b], t))
    for f in range(i0 + BLOCK, j):
        m = float(f - i0)
        gjf = gj[f + goff]
        for b in range(BLOCK):
            t = (m - lanes[b]) * inv[b]
            e[b] = max(e[b], interp_term(pT[f, b], gT[f, b], gjf, c1[b], c2[b], t))
    for b in range(BLOCK):
        i = i0 + b
        emax = e[b]
        if hold.shape[0] and hold[i] >= j:
            emax = 0.0
        elif emax <= TINY * scale2:  # cancelled: recompute directly (``out`` is scratch)
            interp_sq_direct(X, i, j, out)
            emax = max_range(out, i + 1, j)
        e[b] = math.sqrt(w2 * max(emax, 0.0))


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def error_table_task(GE, X, wp, P, wr, line, gd, scale2, task, n_tasks, count, hold):
    """Task ``task`` of ``n_tasks`` of the table: blocks ``task, task + n_tasks, ...`` of
    ``BLOCK`` rows, written into ``GE`` (the Gram matrix of ``X`` on entry, or zeros when
    D == 0); ``gd`` is the Gram diagonal and ``scale2`` its largest entry (both 0 without a
    position part). The tasks run on threads (:mod:`keyposes._tasks`): dealt round-robin, a
    few per thread, they balance the triangle. ``count`` is the task's progress counter
    ``[rows done, rows]`` (:mod:`keyposes._progress`); ``hold`` as in
    :func:`interp_lanes_held` (an interval inside a run of equal frames is 0). Afterwards
    the caller zeroes everything but the strict upper triangle (the tasks read the later
    rows' lower triangles) and ``E[i, i+1]``.

    Each later row ``GE[j]`` is read once per block rather than once per row, and
    (interpolation error on positions only) the block's rows are computed as vector lanes
    by :func:`interp_lanes`.
    """
    N = GE.shape[0]
    has_pos = X.shape[1] > 0 and wp > 0.0
    has_sph = P.shape[0] > 0
    w2 = wp * wp
    n_blocks = (N + BLOCK - 1) // BLOCK
    count[1] = len(range(task, n_blocks, n_tasks)) * BLOCK
    gi, pf, out, lo, hi, arc, gT, pT, lanes, inv, c1, c2, e = row_scratch(N, P.shape[0])
    for blk in range(task, n_blocks, n_tasks):
        i0 = blk * BLOCK
        i1 = min(i0 + BLOCK, N)
        if has_pos:
            for i in range(i0, i1):
                _gram_row_prepare(GE, gd, i, gi[i - i0], pf[i - i0])
        lanes_ok = has_pos and not has_sph and not line and i1 - i0 == BLOCK
        if lanes_ok:
            for b in range(BLOCK):
                for f in range(i0 + b, N):
                    gT[f, b] = gi[b, f]
                    pT[f, b] = pf[b, f]
        for j in range(i0 + 2, N):
            if lanes_ok and j >= i1:
                interp_lanes_held(GE[j], 0, X, gd, i0, j, scale2, gT, pT, lanes, inv, c1,
                                  c2, e, w2, out, hold)
                for b in range(BLOCK):
                    GE[i0 + b, j] = e[b]
                continue
            for i in range(i0, min(i1, j - 1)):
                if hold[i] >= j:  # inside a run of equal frames: exactly 0
                    GE[i, j] = 0.0
                    continue
                GE[i, j] = interval_error(GE[j], 0, X, gd, i, j, line, scale2, gi[i - i0],
                                     pf[i - i0], out, has_pos, P, wr, w2, arc, lo, hi)
        count[0] += BLOCK


@njit(cache=True, nogil=True, fastmath=FASTMATH, parallel=True)
def _error_table_direct(X, line):
    """Reference-speed O(N^3 D) table on positions only (for benchmarks and tests)."""
    N = X.shape[0]
    E = np.zeros((N, N))
    for i in prange(N):
        out = np.empty(N)
        for j in range(i + 2, N):
            if line:
                _line_sq_direct(X, i, j, out)
            else:
                interp_sq_direct(X, i, j, out)
            E[i, j] = math.sqrt(max_range(out, i + 1, j))
    return E
