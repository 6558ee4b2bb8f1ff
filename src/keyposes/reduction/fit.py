"""Piecewise cubic Hermite curves through chosen keys, tangents fitted by least squares.

Between two keys at frames a < b (h = b - a, s = (f - a) / h) a channel is the cubic Hermite

    p(f) = H00(s) y_a + h H10(s) m_a + H01(s) y_b + h H11(s) m_b

with H00 = 2s^3 - 3s^2 + 1, H10 = s^3 - 2s^2 + s, H01 = 3s^2 - 2s^3, H11 = s^3 - s^2: it passes
through the key values y_a, y_b exactly and leaves a with slope m_a and enters b with slope
m_b (value per frame). The key values are the samples themselves; only the slopes are free,
and p(f) is linear in them, so choosing them to minimise the squared misfit to the samples in
between is a linear least-squares problem with a design that depends on the key frames only,
the same for every channel:

* ``"continuous"`` tangents (one slope per key, shared by both sides): the normal equations
  are tridiagonal (each segment couples its two keys), K x K, solved once by a banded
  Cholesky factorisation for all channels at once, O(K + N C).
* ``"broken"`` tangents (an out-slope and an in-slope per segment, independent): one 2 x 2
  system per segment.

Slopes the samples cannot determine get a sensible, documented value instead of a singular
solve (see :func:`fit_keys`); everything else is the exact least-squares optimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solveh_banded

from keyposes._defaults import TANGENTS
from keyposes._validation import as_float_array, as_real, check_keyframes

__all__ = ["KeyCurves", "check_tangents", "fit_keys"]


def check_tangents(tangents) -> str:
    """One of TANGENTS; a ValueError naming them otherwise."""
    if not (isinstance(tangents, str) and tangents in TANGENTS):
        raise ValueError(f"tangents must be 'continuous', 'broken' or 'linear', got "
                         f"{tangents!r}")
    return tangents


def _basis(s: np.ndarray):
    """H01, H10, H11 at s in [0, 1] (H00 = 1 - H01 is never formed: see :func:`_blend`)."""
    s2 = s * s
    s3 = s2 * s
    return 3 * s2 - 2 * s3, s3 - 2 * s2 + s, s3 - s2


def _blend(ya: np.ndarray, yb: np.ndarray, w: np.ndarray) -> np.ndarray:
    """H00 ya + H01 yb with w = H01 (rows), exact where it matters: ya at w = 0, yb at
    w = 1, and ya itself when ya == yb (a channel that never moves stays bit-for-bit still)."""
    d = yb - ya
    w = w[:, None]
    return np.where(w < 0.5, ya + w * d, yb - (1.0 - w) * d)


@dataclass(frozen=True, eq=False)
class KeyCurves:
    """Piecewise cubic Hermite curves for C channels through K keys.

    Made by :func:`fit_keys`. Slopes are in value per frame; a key's in-slope is the slope
    with which the curve arrives at it, its out-slope the one it leaves with. With continuous
    tangents the two are equal; the first key's in-slope is its out-slope and the last key's
    out-slope its in-slope (nothing is fitted beyond the ends).

    Attributes
    ----------
    frames : ndarray of float64, shape (K,)
        Key times in frames, increasing (``first_frame + keyframes``).
    values : ndarray of float64, shape (K, C)
        Key values (the samples at the keys).
    in_slopes, out_slopes : ndarray of float64, shape (K, C)
        Slopes, value per frame.
    tangents : str
        ``"continuous"`` or ``"broken"``.
    """

    frames: np.ndarray
    values: np.ndarray
    in_slopes: np.ndarray
    out_slopes: np.ndarray
    tangents: str

    @property
    def n_keys(self) -> int:
        """Number of keys K."""
        return int(self.frames.shape[0])

    @property
    def n_channels(self) -> int:
        """Number of channels C."""
        return int(self.values.shape[1])

    def evaluate(self, frames) -> np.ndarray:
        """The curves at the given frames.

        Parameters
        ----------
        frames : array_like of float, shape (M,) or scalar
            Times in frames, within ``frames[0] .. frames[-1]`` (fractions allowed).

        Returns
        -------
        ndarray of float64, shape (M, C)
            One row per time; exactly the key values at the keys.

        Raises
        ------
        ValueError
            If a time is not finite or lies outside the keys (no extrapolation).
        """
        scalar = np.ndim(frames) == 0
        t = self._times(frames)
        seg = self._segment(t)
        a, b = self.frames[seg], self.frames[seg + 1]
        h = (b - a)[:, None]
        h01, h10, h11 = _basis((t - a) / (b - a))
        slopes = h10[:, None] * self.out_slopes[seg] + h11[:, None] * self.in_slopes[seg + 1]
        out = _blend(self.values[seg], self.values[seg + 1], h01) + h * slopes
        return out[0] if scalar else out

    def slopes(self, frames) -> tuple[np.ndarray, np.ndarray]:
        """The curves' derivatives (value per frame) arriving at and leaving each time.

        The two differ only at keys with broken tangents; at the first key the arriving
        slope is the leaving one and at the last key the other way round.

        Parameters
        ----------
        frames : array_like of float, shape (M,)
            Times within the keys.

        Returns
        -------
        arriving, leaving : ndarray of float64, shape (M, C)
        """
        t = self._times(frames)
        seg = self._segment(t)
        a, b = self.frames[seg], self.frames[seg + 1]
        h = (b - a)[:, None]
        s = ((t - a) / (b - a))[:, None]
        d = ((6 * s - 6 * s**2) * (self.values[seg + 1] - self.values[seg]) / h
             + (3 * s**2 - 4 * s + 1) * self.out_slopes[seg]
             + (3 * s**2 - 2 * s) * self.in_slopes[seg + 1])
        arriving, leaving = d.copy(), d.copy()
        i = np.searchsorted(self.frames, t)
        at_key = (i < self.n_keys) & (self.frames[np.minimum(i, self.n_keys - 1)] == t)
        arriving[at_key] = self.in_slopes[i[at_key]]
        leaving[at_key] = self.out_slopes[i[at_key]]
        return arriving, leaving

    def _times(self, frames) -> np.ndarray:
        t = as_float_array(frames, "frames").reshape(-1)
        lo, hi = self.frames[0], self.frames[-1]
        bad = (t < lo) | (t > hi)
        if bad.any():
            raise ValueError(f"frames must lie within the keys, {lo:g}..{hi:g}, got "
                             f"{t[bad][0]:g}")
        return t

    def _segment(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.frames, t, side="right") - 1, 0, self.n_keys - 2)

    def bezier_handles(self) -> tuple[np.ndarray, np.ndarray]:
        """The same curves as cubic Bezier handles, as DCC tools key them.

        A Hermite segment from (a, y_a) with slope m_a to (b, y_b) with slope m_b is the
        Bezier with inner control points (a + h/3, y_a + m_a h/3) and (b - h/3, y_b - m_b h/3).

        Returns
        -------
        left, right : ndarray of float64, shape (K, C, 2)
            Each key's left (incoming) and right (outgoing) handle as (frame, value). The
            first key's left and the last key's right handle mirror the other one.

        Examples
        --------
        >>> import numpy as np
        >>> curves = fit_keys(np.arange(7.0)[:, None] ** 2, [0, 3, 6])
        >>> left, right = curves.bezier_handles()
        >>> right[0, 0].round(9).tolist(), left[1, 0].round(9).tolist()   # y = f^2
        ([1.0, 0.0], [2.0, 3.0])
        """
        h = np.diff(self.frames)
        h_in = np.concatenate([h[:1], h])[:, None] / 3.0
        h_out = np.concatenate([h, h[-1:]])[:, None] / 3.0
        t = np.broadcast_to(self.frames[:, None], self.values.shape)
        left = np.stack([t - h_in, self.values - self.in_slopes * h_in], axis=-1)
        right = np.stack([t + h_out, self.values + self.out_slopes * h_out], axis=-1)
        return left, right

    def __repr__(self) -> str:
        return (f"KeyCurves({self.n_keys} keys, {self.n_channels} channels, frames "
                f"{self.frames[0]:g}..{self.frames[-1]:g}, tangents={self.tangents!r})")


def fit_keys(values, keyframes, *, tangents: str = "continuous",
             first_frame: float = 0.0) -> KeyCurves:
    """Cubic curves through the samples at the keys, tangents fitted to the samples between.

    Every channel (column of `values`) is a piecewise cubic Hermite curve through its own
    samples at `keyframes`; the slopes at the keys minimise the sum of squared differences to
    the samples between the keys (the exact linear least-squares optimum, per channel).

    Parameters
    ----------
    values : array_like of float, shape (N,) or (N, C)
        Dense samples, one row per frame (e.g. a sampled F-curve, or BVH channel values).
        Angles should be unwrapped first (``numpy.unwrap(..., period=360)``).
    keyframes : array_like of int, shape (K,)
        Rows of `values` to key, 0 <= keyframes < N, strictly increasing, K >= 2. Rows
        before the first and after the last key are not fitted.
    tangents : {"continuous", "broken", "linear"}
        ``"continuous"`` (default): one slope per key shared by both sides (a smooth curve,
        what an animator's "auto-clamped"/"aligned" handles give). ``"broken"``: independent
        in- and out-slopes, fitted per segment (closer fit, kinks at keys). ``"linear"``:
        each segment's chord slope on both its sides, which makes the cubic the straight
        line between the keys (nothing fitted: linear keys).
    first_frame : float
        The frame number of row 0: key times are ``first_frame + keyframes``.

    Returns
    -------
    KeyCurves
        ``.frames``, ``.values``, ``.in_slopes``, ``.out_slopes`` (value per frame),
        ``.evaluate(frames)``, ``.bezier_handles()``.

    Raises
    ------
    TypeError, ValueError
        For values that are not a finite real (N,) or (N, C) array, keyframes that are not
        strictly increasing integer rows of it (or fewer than 2), an unknown `tangents`.

    Notes
    -----
    Slopes the samples cannot determine are set, not solved for: a segment without samples
    between its keys (adjacent keys) says nothing about its slopes, and one with a single
    sample fixes only one combination of its two. Then (continuous) a key whose slope no
    sample sees takes the central difference of the samples at it, ``(y[f+1] - y[f-1]) / 2``
    (one-sided at the ends), and a chain of one-sample segments takes that value at its
    first key, the rest following exactly; (broken) an empty segment takes the chord slope
    ``(y_b - y_a) / h`` on both sides, a one-sample segment that chord as its out-slope.
    In all these cases the samples between keys are still matched as closely as the free
    slopes allow (exactly, where a sample exists).

    Cost: O(N C) to assemble, O(K C) to solve (a tridiagonal Cholesky factorisation shared
    by all channels).

    Examples
    --------
    >>> import numpy as np
    >>> f = np.arange(11.0)
    >>> y = np.column_stack([f ** 3 - 10 * f ** 2, np.full(11, 4.0)])   # a cubic, a constant
    >>> curves = fit_keys(y, [0, 5, 10])
    >>> curves.values[:, 0].tolist(), curves.out_slopes[:, 1].tolist()
    ([0.0, -125.0, 0.0], [0.0, 0.0, 0.0])
    >>> bool(np.allclose(curves.evaluate(f), y))                      # reproduced exactly
    True
    >>> (curves.out_slopes[:, 0].round(6) + 0.0).tolist()             # 3 f^2 - 20 f
    [0.0, -25.0, 100.0]
    """
    y = as_float_array(values, "values", shape_hint="(N,) or (N, C)")
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2:
        raise ValueError(f"values must be a 1-D or 2-D array (N,) or (N, C), got shape "
                         f"{y.shape}")
    n = y.shape[0]
    keys = check_keyframes(keyframes, n, "keyframes")
    check_tangents(tangents)
    start = as_real(first_frame, "first_frame")
    if not np.isfinite(start):
        raise ValueError(f"first_frame must be finite, got {start}")
    fit = {"continuous": _fit_continuous, "broken": _fit_broken,
           "linear": _fit_linear}[tangents]
    m_in, m_out = fit(y, keys)
    return KeyCurves(start + keys.astype(np.float64), y[keys].copy(), m_in, m_out, tangents)


@dataclass
class _Design:
    """Per-segment sums of the least-squares design, shared by all channels.

    For the samples strictly inside each segment, with p = h H10(s), q = h H11(s) (the
    coefficients of the out- and in-slope) and t = y - H00 y_a - H01 y_b (the part of the
    sample the slopes must explain): ``pp, pq, qq`` (S,) and ``pt, qt`` (S, C).
    """

    count: np.ndarray
    pp: np.ndarray
    pq: np.ndarray
    qq: np.ndarray
    pt: np.ndarray
    qt: np.ndarray


def _design(y: np.ndarray, keys: np.ndarray) -> _Design:
    n_seg = keys.size - 1
    h = np.diff(keys)
    count = h - 1
    inner = np.ones(y.shape[0], dtype=bool)
    inner[keys] = False
    inner[: keys[0]] = inner[keys[-1] + 1 :] = False
    f = np.flatnonzero(inner)
    seg = np.searchsorted(keys, f) - 1
    a, b = keys[seg], keys[seg + 1]
    hh = (b - a).astype(np.float64)
    h01, h10, h11 = _basis((f - a) / hh)
    p, q = hh * h10, hh * h11
    t = y[f] - _blend(y[a], y[b], h01)

    def per_segment(w):
        return np.bincount(seg, weights=w, minlength=n_seg)

    pt = np.zeros((n_seg, y.shape[1]))
    qt = np.zeros((n_seg, y.shape[1]))
    if f.size:  # samples are grouped by segment in order: sum each group
        full = np.flatnonzero(count > 0)
        starts = np.concatenate([[0], np.cumsum(count[full])[:-1]])
        pt[full] = np.add.reduceat(p[:, None] * t, starts, axis=0)
        qt[full] = np.add.reduceat(q[:, None] * t, starts, axis=0)
    return _Design(count, per_segment(p * p), per_segment(p * q), per_segment(q * q), pt, qt)


def _central_slopes(y: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """(y[f+1] - y[f-1]) / 2 at each key f, one-sided at the first and last row."""
    n = y.shape[0]
    lo = np.maximum(keys - 1, 0)
    hi = np.minimum(keys + 1, n - 1)
    return (y[hi] - y[lo]) / (hi - lo)[:, None]


def _fit_continuous(y: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = _design(y, keys)
    k = keys.size
    diag = np.zeros(k)
    diag[:-1] += d.pp
    diag[1:] += d.qq
    off = d.pq.copy()  # A[i, i + 1]
    rhs = np.zeros((k, y.shape[1]))
    rhs[:-1] += d.pt
    rhs[1:] += d.qt
    # Keys whose slope the samples leave free: no sample sees them, or the first key of a
    # run of keys linked only by one-sample segments (the run is short by one equation).
    seen = np.zeros(k, dtype=bool)
    seen[:-1] |= d.count > 0
    seen[1:] |= d.count > 0
    pinned = ~seen
    one = d.count == 1
    run_start = one & ~np.concatenate([[False], one[:-1]])  # first segment of a run of ones
    for s in np.flatnonzero(run_start):
        e = s
        while e < one.size and one[e]:
            e += 1
        # keys s..e are linked by one-sample segments; pin key s unless a segment with two or
        # more samples touches the run (which then determines it)
        left_ok = s > 0 and d.count[s - 1] >= 2
        right_ok = e < one.size and d.count[e] >= 2
        if not (left_ok or right_ok):
            pinned[s] = True
    fixed = _central_slopes(y, keys)
    if pinned.any():
        # Row and column of each pinned slope become the identity; its value moves to the
        # right-hand side, so the matrix stays symmetric (and positive definite).
        rows = np.flatnonzero(pinned)
        below = rows[rows < k - 1]
        above = rows[rows > 0]
        rhs[below + 1] -= off[below, None] * fixed[below]
        rhs[above - 1] -= off[above - 1, None] * fixed[above]
        off[below] = 0.0
        off[above - 1] = 0.0
        diag[rows] = 1.0
        rhs[rows] = fixed[rows]
    banded = np.zeros((2, k))
    banded[0, 1:] = off
    banded[1] = diag
    m = solveh_banded(banded, rhs, lower=False, check_finite=False)
    return m, m.copy()


def _fit_broken(y: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = _design(y, keys)
    h = np.diff(keys).astype(np.float64)
    chord = (y[keys[1:]] - y[keys[:-1]]) / h[:, None]
    m_out = chord.copy()  # segment s: slope leaving key s
    m_in = chord.copy()  # segment s: slope arriving at key s + 1
    two = d.count >= 2
    det = d.pp[two] * d.qq[two] - d.pq[two] ** 2
    m_out[two] = (d.qq[two, None] * d.pt[two] - d.pq[two, None] * d.qt[two]) / det[:, None]
    m_in[two] = (d.pp[two, None] * d.qt[two] - d.pq[two, None] * d.pt[two]) / det[:, None]
    one = d.count == 1  # out-slope = chord, in-slope matches the sample exactly
    m_in[one] = (d.qt[one] - d.pq[one, None] * m_out[one]) / d.qq[one, None]
    k = keys.size
    slopes_in = np.empty((k, y.shape[1]))
    slopes_out = np.empty((k, y.shape[1]))
    slopes_out[:-1] = m_out
    slopes_in[1:] = m_in
    slopes_in[0] = slopes_out[0]
    slopes_out[-1] = slopes_in[-1]
    return slopes_in, slopes_out


def _fit_linear(y: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chord slopes: the Hermite cubic with m_a = m_b = (y_b - y_a) / h is the line."""
    h = np.diff(keys).astype(np.float64)
    chord = (y[keys[1:]] - y[keys[:-1]]) / h[:, None]
    slopes_in = np.concatenate([chord[:1], chord])
    slopes_out = np.concatenate([chord, chord[-1:]])
    return slopes_in, slopes_out
