"""The error table: how far the in-between frames of every interval stray from interpolation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from keyposes._kernels.table import BLOCK, _error_table
from keyposes._validation import as_float_array

__all__ = ["error_table"]

ERRORS = ("interp", "line")
# Sphere parts may vary in radius along the take by this much (relative) before being refused.
RADIUS_RTOL = 1e-4


@dataclass(frozen=True)
class _Parts:
    """Validated curve parts, ready for the kernels."""

    X: np.ndarray  # (N, D) float64, detrended (interp) or centred (line); D may be 0
    wp: float  # weight of the position part
    P: np.ndarray  # (S, N, 3) unit vectors of the sphere parts
    wr: np.ndarray  # (S,) weight * radius of each sphere part
    line: bool
    scale: float  # a power of two: X and wr are divided by it, the table multiplied back

    @property
    def n_frames(self) -> int:
        return self.X.shape[0]


def _unpack_curve(positions, spheres, weights):
    """Accept a Curve-like object (``positions``, ``spheres``, ``weights`` attributes)."""
    if isinstance(positions, np.ndarray) or not hasattr(positions, "spheres"):
        return positions, spheres, weights
    if spheres is not None:
        raise ValueError("spheres must not be given together with a Curve; the Curve has them")
    curve_weights = getattr(positions, "weights", None)
    if weights is None:
        weights = curve_weights
    return positions.positions, positions.spheres, weights


def _prepare(positions, spheres=None, weights=None, error="interp", time_weight=0.0) -> _Parts:
    positions, spheres, weights = _unpack_curve(positions, spheres, weights)
    if error not in ERRORS:
        raise ValueError(f"error must be one of {ERRORS}, got {error!r}")
    line = error == "line"
    time_weight = float(time_weight)
    if not np.isfinite(time_weight) or time_weight < 0:
        raise ValueError(f"time_weight must be a finite number >= 0, got {time_weight}")
    if time_weight and not line:
        raise ValueError("time_weight applies to error='line' only (interpolation error is "
                         "unchanged by a time coordinate); drop it or use error='line'")
    if spheres is None:
        spheres = []
    elif isinstance(spheres, np.ndarray) and spheres.ndim == 2:
        raise TypeError("spheres must be a sequence of (N, 3) arrays; wrap a single part in a "
                        "list: spheres=[part]")
    elif not isinstance(spheres, Sequence | np.ndarray):
        raise TypeError(f"spheres must be a sequence of (N, 3) arrays, got "
                        f"{type(spheres).__name__}")
    if line and len(spheres):
        raise ValueError("error='line' works on position parts only; sphere parts need "
                         "error='interp'")
    if positions is None and not len(spheres):
        raise ValueError("positions is None and no spheres were given: nothing to measure")

    X = None
    if positions is not None:
        X = as_float_array(positions, "positions", 2, shape_hint="of shape (N, D)")
    parts = [as_float_array(u, f"spheres[{s}]", 2, shape_hint="of shape (N, 3)")
             for s, u in enumerate(spheres)]
    n = X.shape[0] if X is not None else parts[0].shape[0]
    for s, u in enumerate(parts):
        if u.shape != (n, 3):
            raise ValueError(f"spheres[{s}] must have shape (N, 3) = ({n}, 3) to match the "
                             f"other parts, got {u.shape}")
    if n < 2:
        name, shape = ("positions", X.shape) if X is not None else ("spheres[0]", parts[0].shape)
        raise ValueError(f"{name} must have at least 2 frames (rows), got shape {shape}")

    n_parts = (X is not None) + len(parts)
    if weights is None:
        w = np.ones(n_parts)
    else:
        w = np.asarray(weights)
        if w.dtype.kind not in "iuf":
            raise TypeError(f"weights must be real numbers, got dtype {w.dtype}")
        w = w.astype(np.float64).reshape(-1)
        if w.shape != (n_parts,):
            raise ValueError(f"weights needs one value per part ({n_parts}: "
                             f"{'positions, ' if X is not None else ''}{len(parts)} spheres), "
                             f"got {w.size}")
        if not np.isfinite(w).all() or (w < 0).any():
            raise ValueError(f"weights must be finite and non-negative, got {w}")

    if X is None:
        X = np.zeros((n, 0))
        wp = 0.0
        ws = w
    else:
        wp = float(w[0])
        ws = w[1:]
        if line:
            if time_weight:
                X = np.hstack([X, time_weight * np.arange(n, dtype=np.float64)[:, None]])
            X = X - X.mean(axis=0)
        else:
            X = _detrend(X)
        X = np.ascontiguousarray(X)

    P = np.empty((len(parts), n, 3))
    wr = np.empty(len(parts))
    for s, u in enumerate(parts):
        norms = np.sqrt(np.einsum("ij,ij->i", u, u))
        r = float(norms.mean())
        if norms.min() <= 0 or r == 0:
            raise ValueError(f"spheres[{s}] has radius 0 at frame {int(norms.argmin())}; a "
                             "sphere part needs rows of one positive norm")
        spread = float(norms.max() - norms.min()) / r
        if spread > RADIUS_RTOL:
            raise ValueError(f"spheres[{s}] rows must all have the same norm (radius); it "
                             f"varies by a relative {spread:.2g} > {RADIUS_RTOL:g} along the "
                             "take. Pass such data as a position part instead")
        P[s] = u / norms[:, None]
        wr[s] = ws[s] * r
    # Work at unit scale so squares neither underflow nor overflow; a power of two keeps
    # every rounding the same.
    big = max(float(np.abs(X).max(initial=0.0)) * (wp > 0), float(wr.max(initial=0.0)))
    scale = 2.0 ** np.frexp(big)[1] if big > 0 else 1.0
    return _Parts(X / scale, wp, P, wr / scale, line, scale)


def _detrend(X: np.ndarray) -> np.ndarray:
    """X minus its least-squares line in time; interpolation error does not change."""
    f = np.arange(X.shape[0], dtype=np.float64)
    f -= f.mean()
    slope = (f @ X) / (f @ f)
    return X - X.mean(axis=0) - np.outer(f, slope)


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
    and ``j`` is replaced by an interpolation of those two frames (DESIGN §2).

    Parameters
    ----------
    positions : array_like of shape (N, D), or None, or a Curve
        Position part: one row per frame (e.g. all joint positions of a frame concatenated).
        Integer input is converted to float64. ``None`` when the curve has sphere parts only.
        A :class:`~keyposes.Curve` (or any object with ``positions``, ``spheres`` and
        ``weights`` attributes) supplies all three.
    spheres : sequence of array_like of shape (N, 3), optional
        Sphere parts, e.g. rotation locators: each row has the same norm ``r > 0``. They are
        interpolated by slerp and measured by geodesic arc length ``r * angle``.
    weights : array_like, optional
        One non-negative weight per part present, positions first. Default all 1.
    error : {"interp", "line"}
        ``"interp"``: distance to the linear (positions) or spherical (spheres) interpolation
        at the frame's time, combined as the root of the weighted sum of squares.
        ``"line"``: perpendicular distance to the straight line through the two frames
        (positions only), as in the original Salient Poses tool.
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
        radius is 0 or varies, negative or misplaced weights, unknown ``error``.

    Notes
    -----
    Position parts use the Gram matrix of the detrended data, O(N^2 D + N^3) in float64;
    intervals whose residuals are tiny compared with the data are recomputed directly, so the
    table matches a direct computation to ~1e-9 of the data's extent. Sphere parts cost
    O(N^3) trigonometric evaluations each. Rows run in parallel (Numba threads).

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
    """
    parts = _prepare(positions, spheres, weights, error, time_weight)
    n = parts.n_frames
    if parts.X.shape[1] and parts.wp > 0:
        GE = parts.X @ parts.X.T
    else:
        GE = np.zeros((n, n))
    n_tasks = min((n + BLOCK - 1) // BLOCK, 4 * numba.get_num_threads())
    _error_table(GE, parts.X, parts.wp, parts.P, parts.wr, parts.line, n_tasks)
    if parts.scale != 1.0:
        GE *= parts.scale
    return GE
