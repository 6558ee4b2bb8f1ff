"""Per-group squared interpolation residuals over one interval (for joint shares).

Layouts as in :mod:`keyposes._kernels.table`. ``cols`` (G_p + 1,) int64 are the column
boundaries of the position groups: group g is columns ``cols[g]:cols[g + 1]`` of ``X``. The
output ``out`` (G_p + S,) gets, for the position groups then the sphere parts, the sum over
``i < m < j`` of the group's squared weighted error at m. O((j - i) (D + S)).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._kernels.table import sphere_arcs


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def group_residuals(X, wp, P, wr, cols, i, j, out):
    """out[g] = sum over i < m < j of group g's squared weighted error at frame m."""
    out[:] = 0.0
    n_pos = cols.shape[0] - 1
    w2 = wp * wp
    inv = 1.0 / (j - i)
    for m in range(i + 1, j):
        t = (m - i) * inv
        a = 1.0 - t
        for g in range(n_pos):
            s = 0.0
            for d in range(cols[g], cols[g + 1]):
                r = X[m, d] - a * X[i, d] - t * X[j, d]
                s += r * r
            out[g] += w2 * s
    if P.shape[0] == 0:
        return
    arc = np.empty((P.shape[0], 3))
    sphere_arcs(P, i, j, arc)
    for s in range(P.shape[0]):
        w2s = wr[s] * wr[s]
        for m in range(i + 1, j):
            if arc[s, 2] == 2.0:
                out[n_pos + s] += w2s * math.pi * math.pi
                continue
            t = (m - i) * inv
            if arc[s, 2] == 0.0:
                b0 = math.sin((1.0 - t) * arc[s, 0]) / arc[s, 1]
                b1 = math.sin(t * arc[s, 0]) / arc[s, 1]
            else:
                b0 = 1.0 - t
                b1 = t
            sx = b0 * P[s, i, 0] + b1 * P[s, j, 0]
            sy = b0 * P[s, i, 1] + b1 * P[s, j, 1]
            sz = b0 * P[s, i, 2] + b1 * P[s, j, 2]
            if arc[s, 2] == 1.0:
                nrm = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
                sx, sy, sz = sx * nrm, sy * nrm, sz * nrm
            dx = P[s, m, 0] - sx
            dy = P[s, m, 1] - sy
            dz = P[s, m, 2] - sz
            ang = 2.0 * math.asin(min(0.5 * math.sqrt(dx * dx + dy * dy + dz * dz), 1.0))
            out[n_pos + s] += w2s * ang * ang
