"""Single error-table entries, computed directly from the prepared curve (no table).

Layouts as in :mod:`keyposes._kernels.table`: ``X`` (N, D) float64 detrended or centred,
``wp`` the position weight, ``P`` (S, N, 3) unit vectors with weights ``wr``. ``a``, ``b``
are int64 arrays of interval ends (a < b). O(sum of (b - a) (D + S)) work.
"""

import math

import numpy as np
from numba import njit, prange

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._kernels.table import sphere_arcs, sphere_exact


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def frame_sq(X, wp, P, wr, line, i, j, f, vv, arc):
    """The squared combined error of frame f against the interval (i, j) (kernel units)."""
    D = X.shape[1]
    s = 0.0
    if D and wp > 0.0:
        if line:
            uv = 0.0
            for d in range(D):
                uv += (X[f, d] - X[i, d]) * (X[j, d] - X[i, d])
            c = uv / vv if vv > 0.0 else 0.0
            for d in range(D):
                r = (X[f, d] - X[i, d]) - c * (X[j, d] - X[i, d])
                s += r * r
        else:
            t = (f - i) / (j - i)
            a = 1.0 - t
            for d in range(D):
                r = X[f, d] - a * X[i, d] - t * X[j, d]
                s += r * r
        s *= wp * wp
    if P.shape[0] > 0:
        s += sphere_exact(P, wr, i, j, f, arc)
    return s


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _one_interval(X, wp, P, wr, line, i, j, arc):
    """E[i, j] in kernel units: the largest combined frame error over i < f < j."""
    D = X.shape[1]
    has_sph = P.shape[0] > 0
    if has_sph:
        sphere_arcs(P, i, j, arc)
    vv = 0.0
    if line:
        for d in range(D):
            v = X[j, d] - X[i, d]
            vv += v * v
    emax = 0.0
    for f in range(i + 1, j):
        emax = max(emax, frame_sq(X, wp, P, wr, line, i, j, f, vv, arc))
    return math.sqrt(emax)


@njit(cache=True, nogil=True, fastmath=FASTMATH, parallel=True)
def interval_errors(X, wp, P, wr, line, a, b, out):
    """out[q] = E[a[q], b[q]] (kernel units; 0 when b[q] - a[q] < 2). Parallel over q."""
    for q in prange(a.shape[0]):
        arc = np.empty((P.shape[0], 3))
        out[q] = _one_interval(X, wp, P, wr, line, a[q], b[q], arc)
