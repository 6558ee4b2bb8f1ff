"""The Gram matrix ``X @ X.T`` of a short stretch of frames on one thread.

OpenBLAS runs a product of this size on every core and its threads then spin for a while
after the call returns; the segmented variant makes one Gram matrix per window, a few
hundred in a row, so those spinning threads held a core against the method's other work
(see ``_prepared.gram``). This kernel computes the same sums in the calling thread: tiles of
``TILE_ROWS`` rows by ``TILE_COLS`` columns kept in a small scratch array while the
coordinates run, each entry the sum over the coordinates in order (as the BLAS kernels sum
them; measured bitwise equal on this project's machine).
"""

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH

# The tile of G kept in the scratch array while the coordinates run (rows x columns): the
# columns are the vector lanes (measured: 4 x 128 2.3 ms, 4 x 64 3.4 ms, rows of 600 at
# once 9.2 ms for 600 x 93 on one thread).
TILE_ROWS = 4
TILE_COLS = 128


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def gram_upper(X, XT, G, T):
    """``G[i, j] = X_i . X_j`` for i <= j (the lower triangle mirrored from it, so that G
    is bitwise symmetric); ``XT`` is X transposed (C-contiguous), ``T`` a (TILE_ROWS,
    TILE_COLS) scratch array."""
    n, D = X.shape
    R, Q = T.shape
    for i0 in range(0, n, R):
        rows = min(i0 + R, n) - i0
        for j0 in range(i0, n, Q):
            m = min(j0 + Q, n) - j0
            for r in range(rows):
                for q in range(m):
                    T[r, q] = 0.0
            for d in range(D):
                xr = XT[d, j0 : j0 + m]
                for r in range(rows):
                    x = X[i0 + r, d]
                    tr = T[r]
                    for q in range(m):
                        tr[q] += x * xr[q]
            for r in range(rows):
                for q in range(m):
                    G[i0 + r, j0 + q] = T[r, q]
    for i in range(n):
        for j in range(i + 1, n):
            G[j, i] = G[i, j]


def gram_one_thread(X: np.ndarray) -> np.ndarray:
    """``X @ X.T`` (X float64 (n, D)) computed by :func:`gram_upper` in this thread."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    G = np.empty((X.shape[0], X.shape[0]))
    gram_upper(X, np.ascontiguousarray(X.T), G, np.empty((TILE_ROWS, TILE_COLS)))
    return G
