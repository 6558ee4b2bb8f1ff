"""The refined method's kernel: the exact minimax DP over keyframes confined to windows.

Keyframe i of a chain may only sit in frames ``lo[i]..hi[i]`` (the windows are disjoint and
ascending; an end or pin has a window of one frame). The DP finds the chain of those
windows with the smallest largest interval error, evaluating interval errors directly from
the prepared curve (layouts as in :mod:`keyposes._kernels.table`), and lazily: an interval
whose partial maximum over a few sampled frames already reaches the best value so far for
its end is dropped without a full scan. Values are squared, in kernel units.
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._kernels.intervals import frame_sq
from keyposes._kernels.table import sphere_arcs

# Frames sampled before the full scan of an interval (a lower bound that drops most pairs).
SAMPLES = 24
# A predecessor a of a keyframe position b is free (its value v stands for max(v, E[a, b]),
# no scan) when (sqrt(E[a0, b1]) + max(d_a, d_b))^2 (1 + FREE_REL) + FREE_ABS wp^2 D <= v:
# (a0, b1) the outer interval of the two windows, d the distance of a and b to its chord. The
# residual of a frame against the chord (a, b) differs from its residual against (a0, b1)
# by an affine function of the frame, largest at a or b. Interpolation error on positions
# at full resolution only; the margins cover the scans' rounding.
FREE_REL = 1e-9
FREE_ABS = 1e-13
# Frames per block of a full scan on the transposed positions (vector lanes over frames; the
# cap is tested after each block).
SCAN_BLOCK = 128


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _block_max(X, XT, res, w2, i, j, f0, f1, cap, buf):
    """(max, its frame) over the frames f = g * res in f0 <= f < f1 (inside i < f < j) of
    the squared interpolation error of f against (i, j); ``XT[d, g] = X[g * res, d]`` (the
    positions transposed, every ``res``-th frame). In blocks of SCAN_BLOCK frames with the
    coordinates outermost, so that the frames are vector lanes; each frame's sum over the
    coordinates runs in the order of ``intervals.frame_sq``. Stops once the maximum reaches
    ``cap``. (0, -1) for no frame."""
    D = XT.shape[0]
    s, a, t = buf[0], buf[1], buf[2]
    inv = 1.0 / (j - i)
    g0 = -(-f0 // res)
    g1 = -(-f1 // res)
    emax = 0.0
    arg = -1
    for b0 in range(g0, g1, SCAN_BLOCK):
        m = min(SCAN_BLOCK, g1 - b0)
        for q in range(m):
            tq = ((b0 + q) * res - i) * inv
            t[q] = tq
            a[q] = 1.0 - tq
            s[q] = 0.0
        for d in range(D):
            xi = X[i, d]
            xj = X[j, d]
            row = XT[d, b0 : b0 + m]
            for q in range(m):
                r = row[q] - a[q] * xi - t[q] * xj
                s[q] += r * r
        for q in range(m):
            e = s[q] * w2
            if e > emax:
                emax = e
                arg = (b0 + q) * res
        if emax >= cap:
            return emax, arg
    return emax, arg


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _line_vv(X, line, i, j):
    vv = 0.0
    if line:
        for d in range(X.shape[1]):
            v = X[j, d] - X[i, d]
            vv += v * v
    return vv


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _sampled(X, wp, P, wr, line, i, j, hint, arc):
    """(a lower bound on the squared error of (i, j), the frame that gave it): the frame
    ``hint`` (if inside) and SAMPLES frames spread over the interval; (0, -1) for an
    interval too short to sample (it is scanned whole)."""
    if j - i - 1 <= 2 * SAMPLES:
        return 0.0, -1
    if P.shape[0] > 0:
        sphere_arcs(P, i, j, arc)
    vv = _line_vv(X, line, i, j)
    emax = 0.0
    top = -1
    if i < hint < j:
        emax = frame_sq(X, wp, P, wr, line, i, j, hint, vv, arc)
        top = hint
    for q in range(1, SAMPLES + 1):
        f = i + (q * (j - i)) // (SAMPLES + 1)
        e = frame_sq(X, wp, P, wr, line, i, j, f, vv, arc)
        if e > emax or top < 0:
            emax = e
            top = f
    return emax, top


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _scan_from(X, XT, res, wp, P, wr, line, i, j, cap, emax, top, arc, buf):
    """(max over i < f < j of the squared frame error, its frame), exactly when it is below
    ``cap``; otherwise some partial maximum >= cap (the scan stops there). ``emax``, ``top``:
    a lower bound from :func:`_sampled` and its frame; the frames around ``top`` go first.
    ``XT``: the positions transposed for the vectorised scans (interpolation error on
    positions only; every ``res``-th frame, see ``_block_max``: then a lower bound, the
    maximum over those frames and the samples), else an empty array (every frame, one by
    one)."""
    if j - i < 2:
        return 0.0, -1
    if emax >= cap:
        return emax, top
    lo, hi = i + 1, j  # frames scanned first: all, or around the samples' largest
    if top >= 0:
        gap = (j - i) // (SAMPLES + 1) + 1
        lo, hi = max(i + 1, top - gap), min(j, top + gap + 1)
    if XT.shape[1] > 0:
        w2 = wp * wp
        for part in range(3):
            f0, f1 = (lo, hi) if part == 0 else ((i + 1, lo) if part == 1 else (hi, j))
            e, f = _block_max(X, XT, res, w2, i, j, f0, f1, cap, buf)
            if e > emax:
                emax = e
                top = f
            if emax >= cap:
                break
        return emax, top
    if P.shape[0] > 0:
        sphere_arcs(P, i, j, arc)
    vv = _line_vv(X, line, i, j)
    for part in range(3):
        f0, f1 = (lo, hi) if part == 0 else ((i + 1, lo) if part == 1 else (hi, j))
        for f in range(f0, f1):
            e = frame_sq(X, wp, P, wr, line, i, j, f, vv, arc)
            if e > emax:
                emax = e
                top = f
            if emax >= cap:
                return emax, top
    return emax, top


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _capped_sq(X, XT, res, wp, P, wr, line, i, j, cap, arc, buf):
    """The squared error of (i, j) exactly when it is below ``cap``, else some partial
    maximum >= cap (see :func:`_scan_from`)."""
    emax, top = _sampled(X, wp, P, wr, line, i, j, -1, arc)
    return _scan_from(X, XT, res, wp, P, wr, line, i, j, cap, emax, top, arc, buf)[0]


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _outer(X, XT, res, wp, P, wr, line, lo, hi, ctr, stride, J, prev, cap, i, da, db, arc,
           buf):
    """sqrt of the error of the outer interval (a0, b1) of keyframe window i (a0 the first
    live position of keyframe i - 1, b1 the last of keyframe i), and in ``da`` / ``db`` the
    distance of each position of either window to that interval's chord (sqrt of its frame
    error against it); -1 where this bound does not apply (see :data:`FREE_REL`)."""
    if XT.shape[1] == 0 or res != 1:
        return -1.0
    W = 2 * J + 1
    a0 = -1
    for qa in range(W):
        a = ctr[i - 1] + stride * (qa - J)
        if prev[qa] <= cap and a >= lo[i - 1] and a <= hi[i - 1]:
            a0 = a
            break
    b1 = -1
    for qb in range(W - 1, -1, -1):
        b = ctr[i] + stride * (qb - J)
        if b >= lo[i] and b <= hi[i]:
            b1 = b
            break
    if a0 < 0 or b1 <= a0:
        return -1.0
    e, f = _sampled(X, wp, P, wr, line, a0, b1, -1, arc)
    e, f = _scan_from(X, XT, res, wp, P, wr, line, a0, b1, math.inf, e, f, arc, buf)
    for q in range(W):
        a = min(max(ctr[i - 1] + stride * (q - J), a0), b1)
        da[q] = math.sqrt(frame_sq(X, wp, P, wr, line, a0, b1, a, 0.0, arc))
        b = min(max(ctr[i] + stride * (q - J), a0), b1)
        db[q] = math.sqrt(frame_sq(X, wp, P, wr, line, a0, b1, b, 0.0, arc))
    return math.sqrt(e)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def window_chain(X, XT, res, wp, P, wr, line, lo, hi, ctr, stride, J, cap, frames):
    """The best chain with keyframe i at a frame ``ctr[i] + stride * (q - J)``, q = 0..2J,
    inside ``lo[i]..hi[i]`` (i = 0..K-1; the windows are disjoint and ascending).

    ``cap`` is a squared value any useful chain stays at or below (an incumbent's). Writes
    the chain to ``frames`` and returns its squared value, or inf when no chain stays within
    ``cap``. For each keyframe position, every predecessor first gets a lower bound (its
    value, and a few frames of the interval: the samples and the frame where the last
    interval scanned in full to this keyframe window peaked); they are then scanned in the
    order of their bounds, smallest first, until a bound reaches the best so far.
    """
    K = lo.shape[0]
    W = 2 * J + 1
    val = np.full((K, W), np.inf)
    back = np.zeros((K, W), dtype=np.int64)
    val[0, J] = 0.0
    arc = np.empty((P.shape[0], 3))
    buf = np.empty((3, SCAN_BLOCK))
    order = np.empty(W, dtype=np.int64)
    bound = np.empty(W)
    part = np.empty(W)
    tops = np.empty(W, dtype=np.int64)
    da = np.zeros(W)
    db = np.zeros(W)
    w2 = wp * wp
    slack = FREE_ABS * w2 * X.shape[1]
    for i in range(1, K):
        hint = -1
        so = _outer(X, XT, res, wp, P, wr, line, lo, hi, ctr, stride, J, val[i - 1], cap, i,
                    da, db, arc, buf)
        for qb in range(W):
            b = ctr[i] + stride * (qb - J)
            if b < lo[i] or b > hi[i]:
                continue
            best = cap
            arg = -1
            if so >= 0.0:  # predecessors whose interval provably stays within their value
                for qa in range(W):
                    v = val[i - 1, qa]
                    if not v <= cap:
                        continue
                    u = so + max(da[qa], db[qb])
                    if u * u * (1.0 + FREE_REL) + slack <= v and (
                            v < best or (arg < 0 and v <= best)):
                        best = v
                        arg = qa
            n_live = 0
            for qa in range(W):
                v = val[i - 1, qa]
                if not (v < best or (arg < 0 and v <= best)):
                    continue  # max(v, E) cannot beat the best so far
                a = ctr[i - 1] + stride * (qa - J)
                e, f = _sampled(X, wp, P, wr, line, a, b, hint, arc)
                part[qa] = e
                tops[qa] = f
                bound[qa] = max(v, e)
                p = n_live  # insertion sort by bound (ties by index)
                while p > 0 and bound[order[p - 1]] > bound[qa]:
                    order[p] = order[p - 1]
                    p -= 1
                order[p] = qa
                n_live += 1
            for r in range(n_live):
                qa = order[r]
                if not (bound[qa] < best or (arg < 0 and bound[qa] <= best)):
                    break  # max(v, E) cannot beat the best so far, nor can any later one
                v = val[i - 1, qa]
                a = ctr[i - 1] + stride * (qa - J)
                e, f = _scan_from(X, XT, res, wp, P, wr, line, a, b, best, part[qa],
                                  tops[qa], arc, buf)
                c = max(v, e)
                if c < best or (arg < 0 and c <= best):
                    best = c
                    arg = qa
                    hint = f
            if arg >= 0:
                val[i, qb] = best
                back[i, qb] = arg
    total = val[K - 1, J]
    if not total < np.inf:
        return math.inf
    q = J
    for i in range(K - 1, -1, -1):
        frames[i] = ctr[i] + stride * (q - J)
        q = back[i, q]
    return total


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def chain_sq(X, XT, res, wp, P, wr, line, frames, cap):
    """The largest squared interval error of the chain ``frames`` (kernel units), serial
    (with ``res`` > 1 and ``XT`` every res-th frame: over those frames and a few samples),
    exactly when it is below ``cap``; else some partial maximum >= cap (it stops there)."""
    arc = np.empty((P.shape[0], 3))
    buf = np.empty((3, SCAN_BLOCK))
    worst = 0.0
    for i in range(frames.shape[0] - 1):
        worst = max(worst, _capped_sq(X, XT, res, wp, P, wr, line, frames[i], frames[i + 1],
                                      cap, arc, buf))
        if worst >= cap:
            return worst
    return worst
