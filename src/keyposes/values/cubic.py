"""``error="cubic"``: each interval scored by the cubic a player draws between its two keys.

For an interval (i, j) and each coordinate, h(t) is the cubic Hermite with h(0) = X_i,
h(1) = X_j and both end slopes chosen by least squares against the in-between frames
(t = (f - i) / (j - i)); the frame error is |X_f - h(t)| over the position part (DESIGN §2,
"Errors for what plays back"). With broken tangents (each interval's two slopes its own) a
keyframe reduction that fits those cubics plays back exactly these errors, so the minimax DP
on this table is exact for the reduction's own largest error.

Decided here (docs/definitions.md):

* Position parts only: sphere parts (rotation locators) are refused with a ValueError by
  :func:`keyposes._prepared.prepare` (a cubic through unit vectors leaves the sphere; fitting
  the positions and silently dropping the locators would ignore the weights given).
* Intervals too short to determine both slopes: j - i = 2 has one in-between frame for two
  unknowns; the minimum-norm least-squares solution (any solution, in fact) passes through
  it, so E[i, i + 2] = 0; j - i = 3 has two frames for two unknowns, interpolated exactly,
  so E[i, i + 3] = 0 too. The shortest interval with an error is 4 frames long.
* Inclusion (docs/definitions.md, Exactness notes): for i <= a < b <= j, E[a, b] <=
  kappa_m E[i, j], m = b - a, proven; the factor 2 of interpolation error does not hold. The
  fit of (a, b) leaves the residual (I - P)(X - c) for any cubic c through X_a and X_b (P the
  least-squares projection onto the two slope directions at its frames); take c = the fit h
  of (i, j) plus the line through its misses rho_a, rho_b at a and b, so X_f - c_f = rho_f -
  (1 - s) rho_a - s rho_b with every |rho| <= E[i, j], and by the triangle inequality (any D)
  |r_f| <= E[i, j] (sum_g |R_fg| + |u_f| + |v_f|), R = I - P, u = R (1 - s), v = R s; kappa_m
  is the largest over f. Computed exactly per span (benchmarks/cubic_bound.py): 1.41 at
  m = 4, 2.13 at 8, 2.54 at 50, 2.628 at 1,000, below 2.6325 for every span up to 20,000
  (2.6324 there, still growing by 2e-4 a doubling); 2.5512 without u or v, when (a, b)
  shares an end with (i, j). It is the best constant: a linear programme over 1-D data
  reaches kappa_m (span 8 inside 14 frames: 2.1338; tests/test_cubic_bound.py).
* The exact method: the table-free DP (``_kernels/lazy.py``, CUBIC mode) does not rest on
  the bound (its lower bounds are partial maxima of the table's own frame values). One frame's
  residual needs its interval's whole fit; with every interval's fit kept (its record, O(D)
  an interval, :func:`lazy_parts`) and the frames' moments about themselves (O(N^2), summed
  outward from each frame, so that an interval's are two lookups), a frame costs O(1) and a
  partial maximum saves what it skips, as for the default error: bitwise the DP on this
  table (tests/test_cubic.py) with O(N^2) memory (60 N^2 bytes in all;
  :func:`keyposes.methods.exact.needs` says what it takes, up front) and, at N = 2,000
  (smooth, D = 93), 18M frame evaluations against the table's 1.3e9. The table itself
  (``error_table``) evaluates every frame (``_kernels/cubic_table.py``); the DP on it prunes
  each column where the factor 2 happens to hold (``dp.pack_columns``: every column of the
  smooth N = 2,000 curve's table and of the bundled clip's).
"""

from __future__ import annotations

import numpy as np

from keyposes._kernels.cubic import (
    LANES,
    MIN_SPAN,
    RECORD,
    TINY,
    basis_sums,
    cubic_intervals,
    fits_task,
    frame_moments,
    length_constants,
)
from keyposes._kernels.cubic_table import table_task
from keyposes._kernels.gram import gram
from keyposes._tasks import counters, run_tasks

# (lazy_parts, lazy_args, no_lazy_parts, moments: the lazy DP's set-up, for keyposes._lazy)
__all__ = ["MIN_SPAN", "intervals", "table"]


def moments(G: np.ndarray) -> np.ndarray:
    """The frame moments (N, N, 4) of a Gram matrix, by frame (``_kernels.cubic.
    frame_moments``, its two halves on two threads): 32 N^2 bytes."""
    n = G.shape[0]
    Am = np.empty((n, n, 4))
    run_tasks(frame_moments, [(G, Am, 0, True), (G, Am, 1, True)])
    return Am


def lazy_parts(parts, G: np.ndarray, gd: np.ndarray):
    """(shared, allowance): what the lazy DP's CUBIC mode reads (``_kernels/lazy.py``): the
    frame moments of ``G`` (the take's Gram matrix, as the table has it), every interval's
    record packed by columns (``_kernels.cubic.fits_task``, on the threads), the length
    constants and the position weight (each kernel call adds its own scratch, see
    :func:`lazy_args`); and the squared residual below which the table recomputes an
    interval directly, per frame of its length (TINY scale2). 52 N^2 bytes besides the Gram
    matrix."""
    from keyposes._prepared import n_tasks

    X = parts.X
    n = X.shape[0]
    Am = moments(G)
    F = np.empty((n * (n - 1) // 2, RECORD))
    sums = basis_sums(n)
    T = n_tasks(n, LANES)
    run_tasks(fits_task, [(G, gd, X, sums, F, t, T) for t in range(T)])
    return (Am, F, length_constants(n), float(parts.wp)), TINY * float(gd.max(initial=0.0))


def no_lazy_parts():
    """Placeholders of :func:`lazy_parts`'s arrays for the other entry modes."""
    return np.zeros((1, 1, 4)), np.zeros((1, RECORD)), np.zeros((1, 10)), 0.0


def lazy_args(shared, D: int):
    """One kernel call's ``cub`` argument: the shared parts and its own (2, D) scratch for
    the direct fit."""
    Am, F, nk, wp = shared
    return Am, F, nk, np.zeros((2, max(D, 1))), wp


def table(parts, X: np.ndarray, P: np.ndarray, hold=None) -> np.ndarray:
    """The cubic table (N, N) of the prepared curve's position part ``X`` (the curve's, or a
    window's detrended on its own), in the kernels' units; ``P`` (no sphere parts) and
    ``hold`` unused (an interval inside a run of equal frames fits them exactly; its tiny
    Gram value is recomputed directly).

    The Gram matrix ``X @ X.T`` is computed into the result and overwritten by the table
    (the kernel reads only its lower triangle once a row's own copy is taken); the left half
    of the frame moments takes 16 N^2 bytes more while it runs, and each task LANES rows'
    records (64 LANES N bytes).
    """
    # (deferred: _prepared imports this package's registry)
    from keyposes._prepared import n_tasks

    n = X.shape[0]
    if not X.shape[1] or parts.wp == 0 or n < MIN_SPAN + 1:
        return np.zeros((n, n))
    GE = gram(X, spread=True)
    gd = np.diagonal(GE).copy()
    Am = np.empty((n, 4, n))  # (the left half only: its pages are the only ones touched)
    frame_moments(GE, Am, 1, False)
    nk = length_constants(n)
    sums = basis_sums(n)
    T = n_tasks(n, LANES)
    counts = counters(T)
    run_tasks(table_task, [(GE, gd, X, Am, nk, sums, float(gd.max()), GE, parts.wp, t, T,
                            counts[t]) for t in range(T)])
    del Am
    for i in range(n):  # the strict upper triangle from j = i + 4 is the table
        GE[i, : min(i + MIN_SPAN, n)] = 0.0
    return GE


def intervals(parts, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """E[a[q], b[q]] of the cubic fit, straight from the positions, in the table's units."""
    out = np.zeros(a.shape[0])
    if parts.X.shape[1] and parts.wp > 0:
        cubic_intervals(parts.X, a, b, out)
    return out * (parts.wp * parts.scale)

