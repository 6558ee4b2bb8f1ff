"""The error table: how far the in-between frames of every interval stray from interpolation."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from keyposes._kernels.table import BLOCK, _error_table
from keyposes._validation import as_float_array, as_real, sphere_part

__all__ = ["error_table"]

ERRORS = ("interp", "line")
# The common power-of-two factor of the weighted parts (see _prepare) is applied to the
# finished table as a float, so its exponent is kept within the float range; a larger factor
# stays in the kernel weights, up to 2**HEADROOM (their squares must stay finite).
MAX_EXPONENT = 1023
MIN_EXPONENT = -1074
HEADROOM = 400
SMALLEST = 5e-324  # the smallest positive float (a subnormal)
# Tables multiplied back by a scale at least this large are checked for overflow.
OVERFLOW_CHECK = 2.0**900


@dataclass(frozen=True)
class _Parts:
    """Validated curve parts, ready for the kernels."""

    # E = scale * (the kernels' table of X, wp, P, wr). X is the data scaled by a power of two
    # to a largest |component| in [0.5, 1); wp and wr hold the rest of the true factors.
    X: np.ndarray  # (N, D) float64, detrended (interp) or centred (line), unit scale; D may be 0
    wp: float  # weight of the position part * data scale / scale
    P: np.ndarray  # (S, N, 3) unit vectors of the sphere parts
    wr: np.ndarray  # (S,) weight * radius / scale of each sphere part
    line: bool
    scale: float  # a power of two: the kernels' table is multiplied by it (see _unscale)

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
    if isinstance(positions, _Parts):  # prepared once by analyze() for the method it runs
        return positions
    positions, spheres, weights = _unpack_curve(positions, spheres, weights)
    if error not in ERRORS:
        raise ValueError(f"error must be one of {ERRORS}, got {error!r}")
    line = error == "line"
    time_weight = as_real(time_weight, "time_weight")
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
        shape = np.shape(positions)
        if len(shape) == 2 and shape[0] > 0 and shape[1] == 0 and len(spheres):
            raise ValueError(f"positions has no columns (shape {shape}); for a curve with "
                             "sphere parts only pass positions=None")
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

    # Every part is brought to unit scale by a power of two (exact: every rounding stays the
    # same) and its weight takes the factor: the weighted part is m * 2**e with m <= 1. The
    # largest e over the parts is factored out of all weights and multiplied back into the
    # finished table (_unscale), so no square in the kernels under- or overflows whatever
    # the data's scale, the radii or the weights.
    mags = []  # (mantissa, exponent) of each weighted part, before the common factor
    if X is None:
        X = np.zeros((n, 0))
        ws = w
    else:
        ws = w[1:]
        ex = _exponent(max(float(np.abs(X).max()), time_weight))
        X = np.ldexp(X, -ex)
        if line:
            if time_weight:
                t = np.ldexp(time_weight, -ex) * np.arange(n, dtype=np.float64)
                X = np.hstack([X, t[:, None]])
            X = X - X.mean(axis=0)
        else:
            X = _detrend(X)
        e1 = _exponent(float(np.abs(X).max(initial=0.0)))
        X = np.ascontiguousarray(np.ldexp(X, -e1))
        mp, ep = np.frexp(w[0])
        mags.append((float(mp), int(ep) + ex + e1))

    P = np.empty((len(parts), n, 3))
    for s, u in enumerate(parts):
        P[s], r, e = sphere_part(u, f"spheres[{s}]")
        mw, ew = np.frexp(ws[s])
        mags.append((float(mw) * r, int(ew) + e))
    top = max((e for m, e in mags if m > 0), default=0)
    if top > MAX_EXPONENT + HEADROOM:
        raise ValueError(_overflow_message(top))
    top = max(min(top, MAX_EXPONENT), MIN_EXPONENT)
    k = [float(np.ldexp(m, e - top)) for m, e in mags]
    if positions is not None:
        wp, wr = k[0], np.array(k[1:])
    else:
        wp, wr = 0.0, np.array(k)
    # A sphere part far below the others still counts (its weight must not become 0: the
    # long-take methods treat a zero-weight sphere part as absent).
    wr[(wr == 0) & (ws > 0)] = SMALLEST
    return _Parts(X, wp, P, wr, line, float(np.ldexp(1.0, top)))


def _exponent(x: float) -> int:
    """e with x = m * 2**e, 0.5 <= m < 1 (0 for x == 0)."""
    return int(np.frexp(x)[1]) if x > 0 else 0


def _overflow_message(top: int | None = None) -> str:
    size = f" (a weighted part's extent is about 2**{top})" if top is not None else ""
    return ("the error table overflows float64: the weights times the positions' extent or "
            f"the spheres' radii give errors above the largest float, ~1.8e308{size}; scale "
            "the data or the weights down")


def _unscale(parts: _Parts, E: np.ndarray) -> np.ndarray:
    """Multiply a finished table (or band table) from the kernels by the parts' scale, in
    place; a ValueError if a value overflows float64."""
    if parts.scale != 1.0:
        with np.errstate(over="ignore"):
            E *= parts.scale
        # Kernel values are at most ~2 sqrt(D) + pi sqrt(S) times the largest kernel weight,
        # so only scales near the top of the range can overflow.
        if parts.scale >= OVERFLOW_CHECK and not np.isfinite(E).all():
            raise ValueError(_overflow_message())
    return E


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
        radius is 0 or varies by more than a relative ``SPHERE_RTOL`` = 1e-4, negative or
        misplaced weights, unknown ``error``, a non-number ``time_weight``; and a ValueError
        when the true errors exceed the float64 range (weights times extent beyond ~1e308).

    Notes
    -----
    Position parts use the Gram matrix of the detrended data, O(N^2 D + N^3) in float64;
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
    """
    parts = _prepare(positions, spheres, weights, error, time_weight)
    n = parts.n_frames
    if parts.X.shape[1] and parts.wp > 0:
        GE = parts.X @ parts.X.T
    else:
        GE = np.zeros((n, n))
    n_tasks = min((n + BLOCK - 1) // BLOCK, 4 * numba.get_num_threads())
    _error_table(GE, parts.X, parts.wp, parts.P, parts.wr, parts.line, n_tasks)
    return _unscale(parts, GE)
