"""The error table: how far the in-between frames of every interval stray from interpolation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from keyposes._prepared import prepare

__all__ = ["error_table"]

def error_table(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
) -> np.ndarray:
    """Error of every interval: how far its in-between frames stray from interpolation.

    ``E[i, j]`` is the largest error of a frame ``i < f < j`` when the motion between ``i``
    and ``j`` is replaced by an interpolation of those two frames (docs/definitions.md, Errors).

    Parameters
    ----------
    positions : array_like of shape (N, D) or (N,), or None, or a Curve
        Position part: one row per frame (e.g. all joint positions of a frame concatenated);
        a 1-D signal (N,) is taken as one column (N, 1), and an array with far more columns
        than rows (D > 10 N, likely transposed) gives a warning. Masked arrays with masked
        values are refused.
        Integer input is converted to float64. ``None`` when the curve has sphere parts only.
        A :class:`~keyposes.Curve` (or any object with ``positions``, ``spheres`` and
        ``weights`` attributes) supplies all three.
    spheres : sequence of array_like of shape (N, 3), optional
        Sphere parts, e.g. rotation locators: each row has the same norm ``r > 0``. They are
        interpolated by slerp and measured by geodesic arc length ``r * angle``.
    weights : array_like, optional
        One non-negative weight per part present, positions first. Default all 1.
    error : {"interp", "line", "cubic"}
        ``"interp"``: distance to the linear (positions) or spherical (spheres) interpolation
        at the frame's time, combined as the root of the weighted sum of squares.
        ``"line"``: perpendicular distance to the straight line through the two frames
        (positions only), as in the original Salient Poses tool.
        ``"cubic"``: distance to the cubic through the two frames whose end slopes are fitted
        to the in-between frames by least squares, per coordinate (positions only): what a
        keyframe reduction with broken tangents plays back. Intervals of 2 or 3 frames fit
        exactly (0). See :mod:`keyposes.values` for the registry of value functions.
    time_weight : float
        With ``error="line"``, the frame number times this weight is appended as an extra
        coordinate, as Salient Poses' own tool does. 0 (default) appends nothing.

    Returns
    -------
    E : ndarray of shape (N, N), float64
        ``E[i, j]`` for ``i < j`` in the same units as the data; zeros on and below the
        diagonal and on the first superdiagonal (no in-between frames).

    Raises
    ------
    ValueError, TypeError
        For NaN/inf, wrong shapes, fewer than 2 frames, non-real dtypes, sphere parts whose
        radius is 0 or varies by more than a relative ``SPHERE_RTOL`` = 1e-4, negative or
        misplaced weights, unknown ``error``, a non-number ``time_weight``; and a ValueError
        when the true errors exceed the float64 range (weights times extent beyond ~1e308).

    Notes
    -----
    Position parts use the Gram matrix of the detrended data, O(N^2 D + N^3) in float64
    (the cubic error: each interval's fit, O(N^2 D), and the frames' moments, 32 N^2 bytes
    while the table is computed; about 5 times the interpolation table's time);
    intervals whose residuals are tiny compared with the data are recomputed directly, so the
    table matches a direct computation to ~1e-9 of the data's extent. Sphere parts cost
    O(N^3) trigonometric evaluations each. Rows run in parallel (Numba threads).

    Any finite data scale, radius and weight works: every part is brought to unit scale by a
    power of two and a common power of two is factored out of the weights and multiplied back
    into the table (exact), so no square under- or overflows; the table is right whenever its
    values are finite floats.

    Examples
    --------
    >>> import numpy as np
    >>> import keyposes
    >>> t = np.linspace(0, np.pi, 5)
    >>> X = np.column_stack([t, np.sin(t)])      # a 2-D arc, 5 frames
    >>> E = keyposes.error_table(X)
    >>> E.shape
    (5, 5)
    >>> round(float(E[0, 4]), 6)                 # frame 2 is 1 above the chord
    1.0
    >>> float(E[1, 2])                           # no frame in between
    0.0
    >>> X = np.column_stack([t, t**3])          # a cubic in time: the cubic fits it
    >>> float(keyposes.error_table(X, error="cubic").max()) < 1e-12
    True
    """
    return prepare(positions, spheres, weights, error, time_weight).table()
