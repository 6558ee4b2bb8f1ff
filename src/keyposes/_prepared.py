"""The prepared curve: a curve validated, scaled and detrended once, asked for tables.

Every method starts from a :class:`PreparedCurve` (ruptures' ``cost.fit(signal)`` once, then
``cost.error(start, end)``): :func:`prepare` checks the curve's parts and weights, brings
every part to unit scale by a power of two, detrends the position part, and keeps the common
power-of-two factor apart. The object then gives the full error table (:meth:`~PreparedCurve.
table`), the table of a window of frames detrended on its own (:meth:`~PreparedCurve.
window_table`) and the band table of the banded DP (:meth:`~PreparedCurve.band_table`), all
from the same kernels and numerics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from keyposes._kernels.band import band_chunk_task, band_gram_cols, band_gram_rows
from keyposes._kernels.gram import gram
from keyposes._kernels.intervals import interval_errors
from keyposes._kernels.table import BLOCK, error_table_task
from keyposes._tasks import counters, n_threads, run_tasks
from keyposes._validation import as_float_array, as_positions, as_real, sphere_part
from keyposes.values import REGISTRY as VALUES
from keyposes.values import get as value_function

__all__ = ["PreparedCurve", "gram_intervals", "gram_table", "prepare"]

# The common power-of-two factor of the weighted parts is applied to a finished table as a
# float, so its exponent is kept within the float range; a larger factor stays in the kernel
# weights, up to 2**HEADROOM (their squares must stay finite).
MAX_EXPONENT = 1023
MIN_EXPONENT = -1074
HEADROOM = 400
SMALLEST = 5e-324  # the smallest positive float (a subnormal)
# A table value below 2**-ROUNDING_BITS of the data's size is rounding (PreparedCurve.
# negligible): about 1e-12, some 8,000 roundings of float64 (2**-53).
ROUNDING_BITS = 40
# Tables multiplied back by a scale at least this large are checked for overflow.
OVERFLOW_CHECK = 2.0**900
# Rows of the band table per chunk (each chunk is detrended on its own frames).
CHUNK = 4096

Progress = Callable[[int, int], object] | None


@dataclass(frozen=True)
class PreparedCurve:
    """A validated curve in the kernels' units; made by :func:`prepare`.

    ``E = scale * (the kernels' table of X, wp, P, wr)``. ``X`` is the position part scaled
    by a power of two to a largest |component| in [0.5, 1) and detrended (interpolation and
    cubic error) or centred (line error); ``wp`` and ``wr`` hold the rest of the true
    factors. ``error`` names the value function (:mod:`keyposes.values`).
    """

    X: np.ndarray  # (N, D) float64; D may be 0
    wp: float  # weight of the position part * its data scale / scale
    P: np.ndarray  # (S, N, 3) unit vectors of the sphere parts
    wr: np.ndarray  # (S,) weight * radius / scale of each sphere part
    error: str  # the value function's name (keyposes.values.REGISTRY)
    scale: float  # a power of two multiplied into every finished table
    # e with every weighted part's largest |value| (position, before detrending, or
    # radius) below 2**e, in the table's units; None when every part weighs 0.
    size_exponent: int | None = None
    # hold[i]: the last frame of the run of frames equal to frame i in every part, before
    # scaling and detrending (hold_ends); None: no frame equals the next
    hold: np.ndarray | None = None

    @property
    def line(self) -> bool:
        """Line error (the Gram kernels' flag: line rather than interpolation error)."""
        return self.error == "line"

    @property
    def n_frames(self) -> int:
        """Number of frames N."""
        return self.X.shape[0]

    @property
    def extent(self) -> float:
        """The largest weighted norm of a (detrended) position, in the table's units.

        0.0 without a position part. The tables are accurate to about 1e-9 of it.
        """
        if not self.X.shape[1]:
            return 0.0
        return self.scale * self.wp * math.sqrt(float(np.einsum("ij,ij->i", self.X, self.X).max()))

    def negligible(self, value: float) -> bool:
        """Whether a table value is 0 up to rounding: below 2**-ROUNDING_BITS of the
        weighted parts' size (their largest |position| or radius), as every entry of a
        still take, a steady drift or weights of 0 is (detrending leaves rounding noise)."""
        if value == 0:
            return True
        if self.size_exponent is None:
            return False
        return int(np.frexp(value)[1]) <= self.size_exponent - ROUNDING_BITS

    @property
    def bound_holds(self) -> bool:
        """Whether the inclusion bound E[a, b] <= 2 E[i, j] (a <= i < j <= b) holds: for a
        value function whose registry entry says so (interpolation error) on position parts
        only (no sphere part of positive weight)."""
        return VALUES[self.error].bound and not (self.P.shape[0] and (self.wr > 0).any())

    def local_parts(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Frames a..b-1 of the parts, detrended or centred (as the value function's entry
        says) on their own."""
        X = self.X[a:b]
        if X.shape[1]:
            X = X - X.mean(axis=0) if VALUES[self.error].centre == "centre" else detrend(X)
        return np.ascontiguousarray(X), np.ascontiguousarray(self.P[:, a:b])

    def holds(self, a: int = 0, b: int | None = None) -> np.ndarray:
        """``hold_ends`` of frames a..b-1 (local indices): an interval inside a run of
        equal frames has error 0, which the kernels give it without computing it."""
        b = self.n_frames if b is None else b
        if self.hold is None:
            return np.arange(b - a, dtype=np.int64)
        return np.minimum(self.hold[a:b], b - 1) - a

    def table(self) -> np.ndarray:
        """The full error table (N, N): ``E[i, j]`` for i < j, zeros elsewhere."""
        return self._table(self.X, self.P, self.holds())

    def window_table(self, a: int, b: int) -> np.ndarray:
        """The full error table of frames a..b-1 (same kernel and numerics as :meth:`table`)."""
        return self._table(*self.local_parts(a, b), self.holds(a, b))

    @property
    def n_band_chunks(self) -> int:
        """How many chunks :meth:`band_table` computes (one progress step each)."""
        return len(range(0, max(self.n_frames - 2, 0), CHUNK))

    def band_table(self, band: int, progress: Progress = None, steps=(0, 1)) -> np.ndarray:
        """Column-form band table ``Ec[j, d] = E[j - d, j]`` for 2 <= d <= band, (N, band + 1).

        Computed in chunks of ``CHUNK`` rows, each detrended on its own frames; ``progress``
        (if given) is called after each chunk with ``(steps[0] + chunks done, steps[1])``.
        """
        n = self.n_frames
        Ec = np.zeros((n, band + 1))
        for q, c0 in enumerate(range(0, max(n - 2, 0), CHUNK)):
            c1 = min(c0 + CHUNK, n)
            X, P = self.local_parts(c0, min(c1 + band, n))
            Gb, Gr, gd, scale2 = self._band_gram(X, band)
            T = n_tasks(c1 - c0, 16)
            counts = counters(T)
            run_tasks(band_chunk_task, [(X, self.wp, P, self.wr, self.line, c1 - c0, band, Ec,
                                          c0, Gb, Gr, gd, scale2, t, T, counts[t])
                                         for t in range(T)],
                      counts=counts, progress=progress,
                      span=(steps[0] + q, steps[0] + q + 1), total=steps[1])
            if progress is not None:
                progress(steps[0] + q + 1, steps[1])
        return self.unscale(Ec)

    def _band_gram(self, X: np.ndarray, band: int):
        """(Gb, Gr, gd, scale2): a chunk's Gram band by rows and by columns, its diagonal and
        largest diagonal entry (zeros without a position part)."""
        M = X.shape[0]
        Gb = np.zeros((M, band + 1))
        Gr = np.zeros((M, band + 1))
        if X.shape[1] and self.wp > 0:
            T = min(M, 4 * n_threads())
            cuts = np.linspace(0, M, T + 1).astype(np.int64)
            run_tasks(band_gram_rows, [(X, band, Gb, cuts[t], cuts[t + 1]) for t in range(T)])
            run_tasks(band_gram_cols, [(Gb, band, Gr, cuts[t], cuts[t + 1]) for t in range(T)])
        gd = Gb[:, 0].copy()
        return Gb, Gr, gd, float(gd.max(initial=0.0))

    def unscale(self, E: np.ndarray) -> np.ndarray:
        """Multiply a finished table (or band table) from the kernels by the scale, in place;
        a ValueError if a value overflows float64."""
        if self.scale != 1.0:
            with np.errstate(over="ignore"):
                E *= self.scale
            # Kernel values are at most ~2 sqrt(D) + pi sqrt(S) times the largest kernel
            # weight, so only scales near the top of the range can overflow.
            if self.scale >= OVERFLOW_CHECK and not np.isfinite(E).all():
                raise ValueError(overflow_message())
        return E

    def intervals(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``E[a[q], b[q]]`` for arrays of interval ends (a < b), computed directly (no
        table), float64, in the table's units."""
        a = np.ascontiguousarray(a, dtype=np.int64)
        b = np.ascontiguousarray(b, dtype=np.int64)
        return VALUES[self.error].entry("intervals")(self, a, b)

    def _table(self, X: np.ndarray, P: np.ndarray, hold: np.ndarray) -> np.ndarray:
        return self.unscale(VALUES[self.error].entry("table")(self, X, P, hold))


def gram_table(parts: PreparedCurve, X: np.ndarray, P: np.ndarray,
               hold: np.ndarray) -> np.ndarray:
    """The table of position part X and sphere parts P (a prepared curve's or a
    window's; ``hold`` their runs of equal frames, :meth:`PreparedCurve.holds`) by the Gram
    kernels of ``_kernels/table.py`` (interpolation and line error), in the kernels'
    units."""
    n = X.shape[0]
    has_pos = X.shape[1] and parts.wp > 0
    GE = gram(X, spread=True) if has_pos else np.zeros((n, n))
    gd = np.diagonal(GE).copy() if has_pos else np.zeros(n)
    scale2 = float(gd.max(initial=0.0))
    T = n_tasks(n, BLOCK)
    counts = counters(T)
    run_tasks(error_table_task, [(GE, X, parts.wp, P, parts.wr, parts.line, gd, scale2, t,
                                   T, counts[t], hold) for t in range(T)])
    for i in range(n):  # only the strict upper triangle is the table; E[i, i+1] = 0
        GE[i, : i + 2] = 0.0
    return GE


def gram_intervals(parts: PreparedCurve, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """E[a[q], b[q]] by the direct kernels of ``_kernels/intervals.py`` (interpolation and
    line error), in the table's units."""
    out = np.empty(a.shape[0])
    interval_errors(parts.X, parts.wp, parts.P, parts.wr, parts.line, a, b, out)
    return out * parts.scale


def hold_ends(parts: Sequence[np.ndarray]) -> np.ndarray | None:
    """(N,) int64: for each frame the last frame of the run of frames equal to it in every
    part (arrays (N, ...)); None where no frame equals the next.

    Examples
    --------
    >>> hold_ends([np.array([[0.0], [1.0], [1.0], [1.0], [2.0]])]).tolist()
    [0, 3, 3, 3, 4]
    """
    n = parts[0].shape[0]
    same = np.ones(max(n - 1, 0), dtype=bool)
    for u in parts:
        same &= (u[1:] == u[:-1]).reshape(n - 1, -1).all(axis=1)
    if not same.any():
        return None
    breaks = np.append(np.flatnonzero(~same), n - 1)  # frame f differs from f + 1
    return breaks[np.searchsorted(breaks, np.arange(n))]


def n_tasks(n_rows: int, block: int) -> int:
    """Parallel tasks for ``n_rows`` rows in blocks of ``block``: a few per thread."""
    return max(1, min(-(-n_rows // block), 4 * n_threads()))


def detrend(X: np.ndarray) -> np.ndarray:
    """X minus its least-squares line in time; interpolation error does not change."""
    f = np.arange(X.shape[0], dtype=np.float64)
    f -= f.mean()
    slope = (f @ X) / (f @ f)
    return X - X.mean(axis=0) - np.outer(f, slope)


def overflow_message(top: int | None = None) -> str:
    size = f" (a weighted part's extent is about 2**{top})" if top is not None else ""
    return ("the error table overflows float64: the weights times the positions' extent or "
            f"the spheres' radii give errors above the largest float, ~1.8e308{size}; scale "
            "the data or the weights down")


def _unpack_curve(positions, spheres, weights):
    """Accept a Curve-like object (``positions``, ``spheres``, ``weights`` attributes).

    Returns the parts and whether they came as arrays (a Curve's rows are its frames: no
    transposition guess for it).
    """
    if isinstance(positions, np.ndarray) or not hasattr(positions, "spheres"):
        return positions, spheres, weights, True
    if spheres is not None:
        raise ValueError("spheres must not be given together with a Curve; the Curve has them")
    if weights is None:
        weights = getattr(positions, "weights", None)
    return positions.positions, positions.spheres, weights, False


def prepare(positions, spheres=None, weights=None, error="interp",
            time_weight=0.0) -> PreparedCurve:
    """Validate a curve (arrays or a Curve) once and bring it to the kernels' units.

    Arguments as in :func:`keyposes.error_table`; a PreparedCurve is returned as it is.
    Raises TypeError/ValueError naming the argument (see :func:`keyposes.error_table`).
    """
    if isinstance(positions, PreparedCurve):
        return positions
    positions, spheres, weights, guess = _unpack_curve(positions, spheres, weights)
    vf = value_function(error)
    time_weight = as_real(time_weight, "time_weight")
    if not np.isfinite(time_weight) or time_weight < 0:
        raise ValueError(f"time_weight must be a finite number >= 0, got {time_weight}")
    if time_weight and not vf.time_weight:
        takes = [v.name for v in VALUES.values() if v.time_weight]
        raise ValueError(f"time_weight applies to error={takes[0]!r} only ({error} error is "
                         f"unchanged by a time coordinate); drop it or use error={takes[0]!r}")
    X, parts = _check_parts(positions, spheres, vf, guess)
    n = X.shape[0] if X is not None else parts[0].shape[0]
    w = _check_weights(weights, X is not None, len(parts))
    return _scaled(X, parts, w, vf, time_weight, n)


def _check_parts(positions, spheres, vf, guess=True):
    if spheres is None:
        spheres = []
    elif isinstance(spheres, np.ndarray) and spheres.ndim == 2:
        raise TypeError("spheres must be a sequence of (N, 3) arrays; wrap a single part in a "
                        "list: spheres=[part]")
    elif not isinstance(spheres, Sequence | np.ndarray):
        raise TypeError(f"spheres must be a sequence of (N, 3) arrays, got "
                        f"{type(spheres).__name__}")
    if not vf.spheres and len(spheres):
        raise ValueError(f"error={vf.name!r} works on position parts only; sphere parts "
                         "(rotation locators) need error='interp'")
    if positions is None and not len(spheres):
        raise ValueError("positions is None and no spheres were given: nothing to measure")
    X = None
    if positions is not None:
        shape = np.shape(positions)
        if len(shape) == 2 and shape[0] > 0 and shape[1] == 0 and len(spheres):
            raise ValueError(f"positions has no columns (shape {shape}); for a curve with "
                             "sphere parts only pass positions=None")
        X = as_positions(positions, guess=guess)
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
    return X, parts


def _check_weights(weights, has_positions: bool, n_spheres: int) -> np.ndarray:
    n_parts = has_positions + n_spheres
    if weights is None:
        return np.ones(n_parts)
    w = np.asarray(weights)
    if w.dtype.kind not in "iuf":
        raise TypeError(f"weights must be real numbers, got dtype {w.dtype}")
    w = w.astype(np.float64).reshape(-1)
    if w.shape != (n_parts,):
        raise ValueError(f"weights needs one value per part ({n_parts}: "
                         f"{'positions, ' if has_positions else ''}{n_spheres} spheres), "
                         f"got {w.size}")
    if not np.isfinite(w).all() or (w < 0).any():
        raise ValueError(f"weights must be finite and non-negative, got {w}")
    return w


def _scaled(X, parts, w, vf, time_weight, n) -> PreparedCurve:
    # Every part is brought to unit scale by a power of two (exact: every rounding stays the
    # same) and its weight takes the factor: the weighted part is m * 2**e with m <= 1. The
    # largest e over the parts is factored out of all weights and multiplied back into the
    # finished table (unscale), so no square in the kernels under- or overflows whatever
    # the data's scale, the radii or the weights.
    has_positions = X is not None
    hold = hold_ends(([X] if has_positions else []) + list(parts))
    mags = []  # (mantissa, exponent) of each weighted part, before the common factor
    sizes = []  # e of each weighted part's size (< 2**e) before detrending, if above 0
    if X is None:
        X = np.zeros((n, 0))
        ws = w
    else:
        ws = w[1:]
        biggest = max(float(np.abs(X).max()), time_weight)
        ex = _exponent(biggest)
        X = np.ldexp(X, -ex)
        if vf.centre == "centre":
            if time_weight:
                t = np.ldexp(time_weight, -ex) * np.arange(n, dtype=np.float64)
                X = np.hstack([X, t[:, None]])
            X = X - X.mean(axis=0)
        else:
            X = detrend(X)
        e1 = _exponent(float(np.abs(X).max(initial=0.0)))
        X = np.ascontiguousarray(np.ldexp(X, -e1))
        mp, ep = np.frexp(w[0])
        mags.append((float(mp), int(ep) + ex + e1))
        if w[0] > 0 and biggest > 0:
            sizes.append(int(ep) + ex)
    P = np.empty((len(parts), n, 3))
    for s, u in enumerate(parts):
        P[s], r, e = sphere_part(u, f"spheres[{s}]")
        mw, ew = np.frexp(ws[s])
        mags.append((float(mw) * r, int(ew) + e))
        if mw > 0:
            sizes.append(int(np.frexp(float(mw) * r)[1]) + int(ew) + e)
    top = max((e for m, e in mags if m > 0), default=0)
    if top > MAX_EXPONENT + HEADROOM:
        raise ValueError(overflow_message(top))
    top = max(min(top, MAX_EXPONENT), MIN_EXPONENT)
    k = [float(np.ldexp(m, e - top)) for m, e in mags]
    wp, wr = (k[0], np.array(k[1:])) if has_positions else (0.0, np.array(k))
    # A sphere part far below the others still counts (its weight must not become 0: the
    # long-take methods treat a zero-weight sphere part as absent).
    wr[(wr == 0) & (ws > 0)] = SMALLEST
    return PreparedCurve(X, wp, P, wr, vf.name, float(np.ldexp(1.0, top)),
                         max(sizes) if sizes else None, hold)


def _exponent(x: float) -> int:
    """e with x = m * 2**e, 0.5 <= m < 1 (0 for x == 0)."""
    return int(np.frexp(x)[1]) if x > 0 else 0
