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
* The table-free DP's pruning rests on the inclusion bound E[a, b] <= 2 E[i, j]. It is not
  known to hold for the least-squares fit: the sub-interval's residual is the projection of
  a through-the-ends residual of max norm <= 2 E[i, j] off the two slope directions, and that
  projection is not a contraction in the max norm (searches found ratios up to 1.75, not 2;
  no proof). So the exact method builds this table (O(N^2) memory, O(N^3 / 6) frame
  evaluations) and runs the DP on it (:func:`keyposes.methods.exact.needs` says what that
  takes, up front).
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
    from keyposes._prepared import gram, n_tasks

    n = X.shape[0]
    if not X.shape[1] or parts.wp == 0 or n < MIN_SPAN + 1:
        return np.zeros((n, n))
    GE = gram(X)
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

