"""The Gram matrix ``X @ X.T`` of a short stretch of frames on one thread (or by row bands
on the kernel threads, :func:`gram_threads`).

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
from keyposes._tasks import n_threads, run_tasks

# The tile of G kept in the scratch array while the coordinates run (rows x columns): the
# columns are the vector lanes (measured: 4 x 128 2.3 ms, 4 x 64 3.4 ms, rows of 600 at
# once 9.2 ms for 600 x 93 on one thread).
TILE_ROWS = 4
TILE_COLS = 128


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def gram_rows(X, XT, G, T, r0, r1):
    """``G[i, j] = X_i . X_j`` for r0 <= i < r1 and j >= i (r0 a multiple of TILE_ROWS, so the
    tiles and their sums are those of the whole triangle); ``XT`` is X transposed
    (C-contiguous), ``T`` a (TILE_ROWS, TILE_COLS) scratch array."""
    n, D = X.shape
    R, Q = T.shape
    for i0 in range(r0, r1, R):
        rows = min(i0 + R, r1) - i0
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


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def mirror_lower(G):
    """The lower triangle of G from its upper one (G bitwise symmetric)."""
    n = G.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            G[j, i] = G[i, j]


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def gram_upper(X, XT, G, T):
    """``G[i, j] = X_i . X_j`` for i <= j (the lower triangle mirrored from it, so that G
    is bitwise symmetric); ``XT`` is X transposed (C-contiguous), ``T`` a (TILE_ROWS,
    TILE_COLS) scratch array."""
    gram_rows(X, XT, G, T, 0, X.shape[0])
    mirror_lower(G)


def gram_one_thread(X: np.ndarray) -> np.ndarray:
    """``X @ X.T`` (X float64 (n, D)) computed by :func:`gram_upper` in this thread."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    G = np.empty((X.shape[0], X.shape[0]))
    gram_upper(X, np.ascontiguousarray(X.T), G, np.empty((TILE_ROWS, TILE_COLS)))
    return G


def gram_threads(X: np.ndarray) -> np.ndarray:
    """:func:`gram_one_thread`'s matrix (bitwise: the same tiles) by row bands on the kernel
    threads (``_tasks.run_tasks``), for one large product with nothing else running: the
    bands cut where the triangle's work (row i: n - i entries) halves, in whole tiles."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    n = X.shape[0]
    k = max(1, min(n_threads(), n // (4 * TILE_ROWS)))
    cuts = [TILE_ROWS * round(n * (1.0 - np.sqrt(1.0 - t / k)) / TILE_ROWS) for t in range(k)]
    cuts.append(n)
    G = np.empty((n, n))
    XT = np.ascontiguousarray(X.T)
    run_tasks(gram_rows, [(X, XT, G, np.empty((TILE_ROWS, TILE_COLS)), cuts[t], cuts[t + 1])
                          for t in range(k) if cuts[t + 1] > cuts[t]])
    mirror_lower(G)
    return G
