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


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _capped_sq(X, wp, P, wr, line, i, j, cap, arc):
    """max over i < f < j of the squared frame error, exactly when it is below ``cap``;
    otherwise some partial maximum >= cap (the scan stops there)."""
    if j - i < 2:
        return 0.0
    if P.shape[0] > 0:
        sphere_arcs(P, i, j, arc)
    vv = 0.0
    if line:
        for d in range(X.shape[1]):
            v = X[j, d] - X[i, d]
            vv += v * v
    emax = 0.0
    lo, hi = i + 1, j  # frames scanned first: all, or around the samples' largest
    if j - i - 1 > 2 * SAMPLES:
        top = i + 1
        for q in range(1, SAMPLES + 1):
            f = i + (q * (j - i)) // (SAMPLES + 1)
            e = frame_sq(X, wp, P, wr, line, i, j, f, vv, arc)
            if e > emax:
                emax = e
                top = f
        if emax >= cap:
            return emax
        gap = (j - i) // (SAMPLES + 1) + 1
        lo, hi = max(i + 1, top - gap), min(j, top + gap + 1)
    for f in range(lo, hi):
        emax = max(emax, frame_sq(X, wp, P, wr, line, i, j, f, vv, arc))
        if emax >= cap:
            return emax
    for f in range(i + 1, lo):
        emax = max(emax, frame_sq(X, wp, P, wr, line, i, j, f, vv, arc))
        if emax >= cap:
            return emax
    for f in range(hi, j):
        emax = max(emax, frame_sq(X, wp, P, wr, line, i, j, f, vv, arc))
        if emax >= cap:
            return emax
    return emax


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def window_chain(X, wp, P, wr, line, lo, hi, ctr, stride, J, cap, frames):
    """The best chain with keyframe i at a frame ``ctr[i] + stride * (q - J)``, q = 0..2J,
    inside ``lo[i]..hi[i]`` (i = 0..K-1; the windows are disjoint and ascending).

    ``cap`` is a squared value any useful chain stays at or below (an incumbent's). Writes
    the chain to ``frames`` and returns its squared value, or inf when no chain stays within
    ``cap``. Each keyframe's predecessor is first tried shifted as the keyframe is.
    """
    K = lo.shape[0]
    W = 2 * J + 1
    val = np.full((K, W), np.inf)
    back = np.zeros((K, W), dtype=np.int64)
    val[0, J] = 0.0
    arc = np.empty((P.shape[0], 3))
    for i in range(1, K):
        for qb in range(W):
            b = ctr[i] + stride * (qb - J)
            if b < lo[i] or b > hi[i]:
                continue
            q0 = min(max(qb, 0), W - 1)
            best = cap
            arg = -1
            for r in range(W):
                qa = q0 if r == 0 else (r - 1 if r <= q0 else r)
                v = val[i - 1, qa]
                if not (v < best or (arg < 0 and v <= best)):
                    continue  # max(v, E) cannot beat the best so far (or v is no frame)
                a = ctr[i - 1] + stride * (qa - J)
                e = _capped_sq(X, wp, P, wr, line, a, b, best, arc)
                c = max(v, e)
                if c < best or (arg < 0 and c <= best):
                    best = c
                    arg = qa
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
def chain_sq(X, wp, P, wr, line, frames):
    """The largest squared interval error of the chain ``frames`` (kernel units), serial."""
    arc = np.empty((P.shape[0], 3))
    worst = 0.0
    for i in range(frames.shape[0] - 1):
        worst = max(worst, _capped_sq(X, wp, P, wr, line, frames[i], frames[i + 1], np.inf,
                                      arc))
    return worst
