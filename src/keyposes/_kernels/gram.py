"""The Gram matrix ``X @ X.T`` (:func:`gram`): of a short stretch of frames on one thread, or by
row bands on the kernel threads (:func:`gram_threads`), OpenBLAS beyond.

OpenBLAS runs a product of this size on every core and its threads then spin for a while
after the call returns; the segmented variant makes one Gram matrix per window, a few
hundred in a row, so those spinning threads held a core against the method's other work
(see :func:`gram`). This kernel computes the same sums in the calling thread: tiles of
``TILE_ROWS`` rows by ``TILE_COLS`` columns kept in a small scratch array while the
coordinates run, each entry the sum over the coordinates in order (as the BLAS kernels sum
them; measured bitwise equal on this project's machine).
"""

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._tasks import n_threads, run_tasks

# The Gram matrix of more rows than this is computed in row blocks of this many: OpenBLAS's
# one-call ``X @ X.T`` (syrk) segfaults on large matrices (measured at 30,000 x 93 on 2
# threads; numpy issue #19685). Up to it, the one call (so small takes round as before).
GRAM_BLOCK = 4096
MIRROR_TILE = 128
# From 2 up to this many rows the Gram matrix is computed in the calling thread
# (``_kernels/gram.py``; bitwise OpenBLAS's product on every shape tried): OpenBLAS runs such a
# product on every core and its threads spin on after it, and the segmented variant makes a
# few hundred of them in a row (its windows): at 100,000 frames they cost 3-4 s of CPU in 7
# and held a core against the refined method's other work.
GRAM_ONE_THREAD = 2048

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
    threads (``_tasks.run_tasks``, as the tables' rows that follow it): the bands cut where
    the triangle's work (row i: n - i entries) halves, in whole tiles."""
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


def gram(X: np.ndarray, spread: bool = False) -> np.ndarray:
    """``X @ X.T``, bitwise symmetric: in this thread up to GRAM_ONE_THREAD rows, one
    product up to GRAM_BLOCK rows, beyond it the upper triangle by row blocks (each
    ``X[a:b] @ X[a:].T``) mirrored into the lower one (as fast as the one call, measured at
    9,000 frames). ``spread``: for a caller that runs its next kernel on the kernel threads
    (a table, ``_tasks.run_tasks``), the same one-thread matrix by row bands on those threads
    (:func:`gram_threads`).

    Examples
    --------
    >>> X = np.arange(12.0).reshape(6, 2)
    >>> bool(np.array_equal(gram(X), X @ X.T))
    True
    """
    n = X.shape[0]
    if 2 <= n <= GRAM_ONE_THREAD:
        return gram_threads(X) if spread else gram_one_thread(X)
    if n <= GRAM_BLOCK:
        return X @ X.T
    G = np.empty((n, n))
    for a in range(0, n, GRAM_BLOCK):
        b = min(a + GRAM_BLOCK, n)
        np.matmul(X[a:b], X[a:].T, out=G[a:b, a:])
    T = MIRROR_TILE  # the lower triangle tile by tile (a strip at once is 2x slower)
    for r in range(0, n, T):
        tile = G[r : r + T, r : r + T]
        low = np.tril_indices(tile.shape[0], -1)
        tile[low] = tile.T[low]
        for c in range(r + T, n, T):
            G[c : c + T, r : r + T] = G[r : r + T, c : c + T].T
    return G
