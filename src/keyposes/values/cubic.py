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
* Why the table: the table-free DP (``_kernels/lazy.py``) does not rest on the bound (its
  lower bounds are partial maxima of the table's own frame values), but one frame's cubic
  residual needs the interval's whole fit, which the table gets from frame moments updated
  row by row (O(n) per interval); a partial maximum saves nothing. Pruning at the proven
  factor saves no table either (benchmarks/cubic_reach.py, N = 2,000 smooth and the bundled
  clip): the minimax DP's column scans stopped at kappa reach 97-98% of each column, and the
  rows they read cost 94-100% of the table; a DP that evaluated only the entries whose value
  decides something would need 11% / 15% of the table's row work with exact lower bounds,
  16% / 30% with bounds within 1%, 62% with bounds within 10% (smooth). So the exact method
  builds this table (O(N^2) memory, O(N^3 / 6) frame evaluations;
  :func:`keyposes.methods.exact.needs` says what that takes, up front) and runs the DP on
  it, whose column check (``dp.pack_columns``: the factor 2 checked on the table) prunes
  each column where 2 happens to hold (every column of the smooth N = 2,000 curve's table and
  of the bundled clip's).
"""

from __future__ import annotations

import numpy as np

from keyposes._kernels.cubic import (
    LANES,
    MIN_SPAN,
    basis_sums,
    cubic_intervals,
    cubic_table_task,
)
from keyposes._kernels.gram import gram
from keyposes._tasks import counters, run_tasks

__all__ = ["MIN_SPAN", "intervals", "table"]


def table(parts, X: np.ndarray, P: np.ndarray, hold=None) -> np.ndarray:
    """The cubic table (N, N) of the prepared curve's position part ``X`` (the curve's, or a
    window's detrended on its own), in the kernels' units; ``P`` (no sphere parts) and
    ``hold`` unused (an interval inside a run of equal frames fits them exactly; its tiny
    Gram value is recomputed directly, giving 0).

    The Gram matrix ``X @ X.T`` is computed into the result and overwritten by the table
    (the kernel reads only its lower triangle once a row's own copy is taken), so the table
    costs 8 N^2 bytes besides the kernel's per-task scratch (4 N LANES floats each).
    """
    # (deferred: _prepared imports this package's registry)
    from keyposes._prepared import n_tasks

    n = X.shape[0]
    if not X.shape[1] or parts.wp == 0 or n < MIN_SPAN + 1:
        return np.zeros((n, n))
    GE = gram(X, spread=True)
    gd = np.diagonal(GE).copy()
    sums = basis_sums(n)
    T = n_tasks(n, LANES)
    counts = counters(T)
    run_tasks(cubic_table_task, [(GE, gd, X, float(gd.max()), sums, GE, parts.wp, t, T,
                                  counts[t]) for t in range(T)])
    for i in range(n):  # the strict upper triangle from j = i + 4 is the table
        GE[i, : min(i + MIN_SPAN, n)] = 0.0
    return GE


def intervals(parts, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """E[a[q], b[q]] of the cubic fit, straight from the positions, in the table's units."""
    out = np.zeros(a.shape[0])
    if parts.X.shape[1] and parts.wp > 0:
        cubic_intervals(parts.X, a, b, out)
    return out * (parts.wp * parts.scale)

