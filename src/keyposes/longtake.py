"""Long takes: the segmented variant and the certified band-limited DP (DESIGN §4).

The exact method is cubic in the number of frames N. Two ways past it, both linear in N:

* :func:`segmented` slides a window of ``window`` frames along the take, cuts the take at an
  important key pose of each window's saliency diagram and solves each segment exactly. Cuts
  are keyframes; keyframes are allocated across segments optimally for every total k.
  Results are approximate (never better than the exact optimum).
* :func:`banded` computes the error table for intervals of at most ``band`` frames only and
  runs the exact DP over it. Every k whose banded optimum is below a lower bound on all
  longer intervals is *certified*: it equals the exact method's result.

Neither materialises a keyframe set per k: sets are composed on demand and the diagram is
accumulated per segment (the segmented variant estimates its cuts' weights from their windows).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace

import numba
import numpy as np

from keyposes._defaults import AUTO_EXACT_MAX, BANDED_K_MAX, METHODS, SIGMA
from keyposes._defaults import BAND as DEFAULT_BAND
from keyposes._defaults import THRESHOLD as DEFAULT_THRESHOLD
from keyposes._defaults import WINDOW as DEFAULT_WINDOW
from keyposes._kernels.band import (
    _band_block_bounds,
    _band_chunk,
    _band_dp,
    _band_lower_bound,
    _band_reach,
    _minmax_convolve_scan,
    _path_costs,
)
from keyposes._kernels.dp import _allocation_weights, _cut_inclusion
from keyposes._kernels.table import _error_table
from keyposes._validation import as_int, check_frames, check_k
from keyposes.diagram import _check_sigma, saliency_diagram
from keyposes.errors import _detrend, _Parts, _prepare, _unscale
from keyposes.selection import Selections, _Segment, _segment_dp, salient_poses

__all__ = ["LongTakeSelections", "banded", "segmented"]

# Certified when the banded optimum is below the bound by this relative margin, and by this
# fraction of the data's extent (the tables' documented accuracy): a bound at the rounding
# level (a hold or straight stretch longer than the band makes the true bound 0) proves nothing.
CERT_RTOL = 1e-6
CERT_ATOL = 1e-9
# Rows of the band table per chunk (each chunk is detrended on its own frames).
CHUNK = 4096
# DP levels per progress report of the banded DP.
LEVELS_PER_STEP = 64

Progress = Callable[[int, int], object] | None


class LongTakeSelections(Selections):
    """Keyframe sets of a long-take method, for every computed k.

    A :class:`~keyposes.Selections` (``keyframes(k)``, ``error(k)``, ``errors``, ``ks``) made
    of segments, with what the method can say about each k.

    Attributes
    ----------
    method : str
        ``"segmented"``, ``"banded"`` or ``"exact"`` (a fallback when the take fits one
        window or band).
    cuts : ndarray of int64
        Segment boundaries, 0 and N - 1 included: the segmented variant's cuts and any pins.
        Every set contains them.
    certified : ndarray of bool, shape (k_max + 1,)
        ``certified[k]``: the result for k is proven equal to the exact method's.
    bound : float
        Banded: the lower bound on every interval longer than the band (NaN when it does
        not apply: line error or sphere parts); NaN for the other methods.
    band, window : int or None
        The parameters that ran.
    """

    def __init__(self, segments, n_frames, k_max, fixed, *, method,
                 bound=math.nan, band=None, window=None, cut_inclusion=None, capped=False):
        super().__init__(segments, n_frames, k_max, fixed)
        self._cut_inclusion = cut_inclusion or {}
        self.method = method
        self.cuts = np.array([segments[0].start] + [s.stop for s in segments], dtype=np.int64)
        cert = np.zeros(self.k_max + 1, dtype=bool)
        if method == "exact":
            cert[:] = np.isfinite(self.errors)
        cert.flags.writeable = False
        self.certified = cert
        self.bound = float(bound)
        self.band = band
        self.window = window
        self._capped = capped  # banded: only values below the certificate's bound were kept

    def _allocate(self):
        """The exact optimal allocation across segments (as Selections), with a faster
        (max, min) convolution and compact choices: long takes have many segments."""
        n_max = self.k_max - 1
        wide = max(seg.n for seg in self._segments) >= 65536
        choices = np.zeros((len(self._segments), n_max + 1),
                           dtype=np.int32 if wide else np.uint16)
        F = None
        for s, seg in enumerate(self._segments):
            C = np.full(seg.m_max, np.inf)
            C[1:] = seg.errors[2:]
            C[~np.isfinite(C)] = np.inf
            if F is None:
                F = np.full(n_max + 1, np.inf)
                F[: min(C.shape[0], n_max + 1)] = C[: n_max + 1]
                continue
            F, ch = _minmax_convolve_scan(F, C, n_max)
            choices[s] = ch
        errors = np.full(self.k_max + 1, np.nan)
        errors[1:] = F
        return errors, choices

    def _frame_weights(self, ks: np.ndarray) -> np.ndarray:
        """As for Selections, but a cut's weight is estimated rather than counted.

        Every set contains the cuts, which would give each cut the weight of an end frame
        (sum of 1/K over all K) and a spike the exact diagram does not have. A cut instead
        gets 1/K times how often its window's own optimal sets, with as many keyframes
        before the cut, contain it (:func:`_cut_inclusion`). Pins keep their full weight.
        """
        h = super()._frame_weights(ks)
        if not self._cut_inclusion:
            return h
        ks = np.asarray(ks, dtype=np.int64)
        lens = np.array([seg.n for seg in self._segments], dtype=np.int64)
        W = _allocation_weights(self._choices, ks, lens)
        for s, q in self._cut_inclusion.items():
            m = np.arange(min(W.shape[1], q.shape[0]))
            h[self._segments[s].stop] -= float((W[s, m] * (1.0 - q[m])).sum())
        return np.maximum(h, 0.0)

    def _check_k(self, k) -> int:
        k = super()._check_k(k)
        if not np.isfinite(self.errors[k]):
            raise ValueError(f"k={k} has no result: the banded DP keeps only certified "
                             "values; pass uncertified=True for the band's optimum")
        return k

    def _fewest_k_hint(self) -> str:
        if self.method == "segmented" and self.cuts.size > 2:
            inner = self.cuts.size - 2
            return (f"; the segmented method's {inner} inner cuts (and pins) and both ends are "
                    "keyframes of every set")
        if self.method == "banded" and self._capped:
            return (f"; smaller k could not be certified with band={self.band} (a larger band "
                    "certifies smaller k), or pass uncertified=True for the band's unproven "
                    "optimum")
        if self.method == "banded":
            return f"; fewer keyframes need intervals longer than band={self.band}"
        return super()._fewest_k_hint()

    def status(self, k: int) -> str:
        """``"exact"``, ``"certified"`` or ``"approximate"`` for the result with k keyframes.

        ``"exact"``: the exact method ran. ``"certified"``: the banded DP's result is proven
        to be the exact optimum (same C_k and, by the tie rule, the same set).
        ``"approximate"``: a valid k-set whose error may exceed the optimum.
        """
        k = self._check_k(k)
        if self.method == "exact":
            return "exact"
        return "certified" if self.certified[k] else "approximate"

    def __repr__(self) -> str:
        return (f"LongTakeSelections(method={self.method!r}, n_frames={self.n_frames}, "
                f"k_max={self.k_max}, segments={len(self._segments)})")


# ----------------------------------------------------------------------------- helpers


def _local_parts(parts: _Parts, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """Frames a..b-1 of the parts, detrended (interp) or centred (line) on their own."""
    X = parts.X[a:b]
    if X.shape[1]:
        X = X - X.mean(axis=0) if parts.line else _detrend(X)
    return np.ascontiguousarray(X), np.ascontiguousarray(parts.P[:, a:b])


def _window_table(parts: _Parts, a: int, b: int) -> np.ndarray:
    """The full error table of frames a..b-1 (same kernel and numerics as error_table)."""
    X, P = _local_parts(parts, a, b)
    n = b - a
    GE = X @ X.T if X.shape[1] and parts.wp > 0 else np.zeros((n, n))
    n_tasks = min((n + 15) // 16, 8 * numba.get_num_threads())
    _error_table(GE, X, parts.wp, P, parts.wr, parts.line, n_tasks)
    return _unscale(parts, GE)


def band_table(parts: _Parts, band: int, progress: Progress = None, steps=(0, 1)):
    """Column-form band table ``Ec[j, d] = E[j - d, j]`` for 2 <= d <= band, (N, band + 1)."""
    n = parts.n_frames
    Ec = np.zeros((n, band + 1))
    n_tasks = 8 * numba.get_num_threads()
    starts = range(0, max(n - 2, 0), CHUNK)
    for q, c0 in enumerate(starts):
        c1 = min(c0 + CHUNK, n)
        X, P = _local_parts(parts, c0, min(c1 + band, n))
        _band_chunk(X, parts.wp, P, parts.wr, parts.line, c1 - c0, band, Ec, c0,
                    min(n_tasks, (c1 - c0 + 15) // 16))
        if progress is not None:
            progress(steps[0] + q + 1, steps[1])
    return _unscale(parts, Ec)


def _shift(seg: _Segment, start: int) -> _Segment:
    return replace(seg, start=seg.start + start, stop=seg.stop + start)


def _prefix_segment(win: _Segment, E: np.ndarray, cut: int, k_max: int, start: int):
    """The segment of window frames 0..cut from the window's own all-k DP (the DP runs
    forward from frame 0, so its columns up to ``cut`` are the prefix's DP; identical to
    ``_segment_dp(E, 0, cut, ...)``)."""
    m_max = min(cut + 1, k_max)
    C = _path_costs(win.offsets, E, cut, m_max)
    off = win.offsets[: m_max + 1, : cut + 1].copy()
    return _Segment(start, start + cut, C, off, 0)


def _choose_cut(values: np.ndarray, threshold: float) -> int:
    """Where to cut a window, from its blurred diagram ``values`` (local frame index).

    Looks in the window's later half, leaving out its last eighth (the window's own end is in
    every set and inflates the saliency around it). Candidates are the diagram's spikes there
    at least ``threshold`` times as high as the highest; the latest candidate wins. Without a
    spike, the most salient frame of that part.
    """
    from scipy.signal import find_peaks  # imported on first use: scipy.signal is slow

    w = values.shape[0]
    lo = w // 2
    hi = w - 1 - max(w // 8, 1)
    peaks, _ = find_peaks(values)
    peaks = peaks[(peaks >= lo) & (peaks <= hi)]
    if peaks.size == 0:
        return lo + int(np.argmax(values[lo : hi + 1]))
    heights = values[peaks]
    return int(peaks[heights >= threshold * heights.max()].max())


def _check_window(window) -> int:
    window = as_int(window, "window")
    if window < 3:
        raise ValueError(f"window must be at least 3 frames, got {window}; windows of "
                         f"{DEFAULT_WINDOW} frames (the default) suit motion capture")
    return window


def _check_threshold(threshold) -> float:
    try:
        threshold = float(threshold)
    except (TypeError, ValueError):
        raise TypeError(f"threshold must be a number in (0, 1], got {threshold!r}") from None
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1] (a fraction of the highest spike in "
                         f"the window's later half), got {threshold}")
    return threshold


def _check_band(band) -> int:
    band = as_int(band, "band")
    if band < 2:
        raise ValueError(f"band must be at least 2 frames (the longest interval computed), "
                         f"got {band}")
    return band


def _check_progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be a callable(done, total) or None, got "
                        f"{type(progress).__name__}")
    return progress


def _pieces(n: int, pins: np.ndarray) -> np.ndarray:
    return np.union1d(pins, [0, n - 1]).astype(np.int64)


def _fallback(curve, n, k_max, pins, why, **params):
    """The exact method, with a warning saying why (the take fits one window or band)."""
    from keyposes.errors import error_table

    warnings.warn(f"{why}: running the exact method instead", stacklevel=3)
    positions, spheres, weights, error, time_weight = curve
    E = error_table(positions, spheres, weights=weights, error=error, time_weight=time_weight)
    sel = salient_poses(E, k_max=k_max, fixed=pins)
    return LongTakeSelections(sel._segments, n, sel.k_max, sel.fixed, method="exact",
                              **params)


# ----------------------------------------------------------------------------- segmented


def _segmented(parts: _Parts, pins, window, threshold, sigma, k_max, progress):
    n = parts.n_frames
    anchors = _pieces(n, pins)
    n_seg_min = anchors.size - 1
    segments = []
    inclusion = {}  # segment index -> q of the cut that ends it (see _cut_inclusion)
    for a, b in zip(anchors[:-1], anchors[1:], strict=True):
        a, b = int(a), int(b)
        start = a
        while b - start + 1 > window:
            E = _window_table(parts, start, start + window)
            sel = salient_poses(E)
            cut = _choose_cut(saliency_diagram(sel, sigma=sigma).values, threshold)
            win = sel._segments[0]
            segments.append(_prefix_segment(win, E, cut, k_max, start))
            inclusion[len(segments) - 1] = _cut_inclusion(win.offsets, win.n - 1, cut, win.m_max)
            start += cut
            if progress is not None:
                progress(start, n - 1)
        E = _window_table(parts, start, b + 1)
        m = b - start + 1
        segments.append(_shift(_segment_dp(E, 0, m - 1, min(m, k_max), True), start))
        if progress is not None:
            progress(b, n - 1)
    if k_max < len(segments) + 1:
        cuts = len(segments) - n_seg_min
        raise ValueError(f"k_max={k_max} is less than the {len(segments) + 1} keyframes the "
                         f"{cuts} cut{'s' if cuts != 1 else ''} between windows, the pins and "
                         "both ends need")
    return segments, inclusion


def segmented(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    window: int = DEFAULT_WINDOW,
    threshold: float = DEFAULT_THRESHOLD,
    sigma: float = SIGMA,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    progress: Progress = None,
) -> LongTakeSelections:
    """Keyframes of a long take for every k, by the segmented variant (linear in N).

    A window of ``window`` frames slides along the take. In each window the exact method
    runs for every k, and the take is cut at a key pose of the window's saliency diagram in
    its later half (its last eighth left out: the window's own end is in every set and
    inflates the saliency near it); the next window starts at the cut, so consecutive
    windows overlap. Cuts (and pins) are keyframes. Each segment between cuts is solved
    exactly for every number of keyframes, and keyframes are allocated across segments
    optimally for every total k (the exact (max, min) convolution used for pinned frames).

    The saliency diagram counts every frame of every set with weight 1/K, except the cuts:
    every set contains them, which would give each the weight of an end frame and a spike
    the exact diagram lacks. A cut's weight is instead estimated from its window: 1/K times
    the fraction of the window's own optimal sets, with as many keyframes before the cut,
    that contain it. Pins keep their full weight.

    Parameters
    ----------
    positions, spheres, weights, error, time_weight
        The curve, as in :func:`~keyposes.error_table`.
    window : int
        Window length W in frames, >= 3. Larger windows cut less often and come closer to
        the exact optimum, at O(W^2) time per frame; W >= N runs the exact method (with a
        warning). Default 600 (5 s at 120 fps).
    threshold : float in (0, 1]
        Which spike of the window's later half to cut at: the latest whose height is at
        least ``threshold`` times the highest there. 1 cuts only at the most salient pose
        (cuts closest to the exact method's choice); smaller values allow later, less salient
        cuts (longer steps, fewer windows). Default 0.5.
    sigma : float
        Blur of the windows' diagrams (frames), as in :func:`~keyposes.saliency_diagram`.
    k_max : int, optional
        Largest total k, default N. Totals below (number of cuts + 2) have no result.
    fixed : sequence of int, optional
        Frames that must be keyframes; they are cuts too.
    progress : callable(done, total), optional
        Called after each window with the frame reached and N - 1.

    Returns
    -------
    LongTakeSelections
        ``.keyframes(k)``, ``.error(k)``, ``.errors``, ``.cuts``, ``.status(k)`` (always
        ``"approximate"``, or ``"exact"`` after a fallback).

    Raises
    ------
    ValueError, TypeError
        For a bad curve (as error_table), window < 3, threshold outside (0, 1], k_max out of
        range or below the keyframes the cuts need, bad pins.

    Notes
    -----
    Time O(N W^2) for the windows' tables and DPs, O(N W) memory for the segments'
    back-pointers, plus the allocation: for each segment a scan over the totals
    1..k_max - 1 that walks outward from the previous total's choice and stops by
    prefix-minimum bounds (exact), in practice O(k_max) per segment.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 40 * np.pi, 4000)
    >>> X = np.column_stack([t, np.sin(t), np.cos(0.5 * t)])
    >>> sel = keyposes.segmented(X, window=400)
    >>> sel.method, sel.status(100)
    ('segmented', 'approximate')
    >>> bool(np.isin(sel.cuts, sel.keyframes(100)).all())
    True
    """
    parts = _prepare(positions, spheres, weights, error, time_weight)
    n = parts.n_frames
    window = _check_window(window)
    threshold = _check_threshold(threshold)
    progress = _check_progress(progress)
    sigma = _check_sigma(sigma)
    k_max = n if k_max is None else check_k(k_max, n, "k_max")
    pins = check_frames(fixed, n, "fixed")
    need = _pieces(n, pins).size
    if k_max < need:
        raise ValueError(f"k_max={k_max} is less than the {need} keyframes the pins and both "
                         "ends need")
    if window >= n:
        return _fallback((positions, spheres, weights, error, time_weight), n, k_max, pins,
                         f"window={window} >= the {n} frames of the take", window=window)
    segments, inclusion = _segmented(parts, pins, window, threshold, sigma, k_max, progress)
    return LongTakeSelections(segments, n, k_max, pins, method="segmented", window=window,
                              cut_inclusion=inclusion)


# ----------------------------------------------------------------------------- banded


def _extent(parts: _Parts) -> float:
    """The largest weighted norm of a (detrended) position, in the table's units."""
    X = parts.X
    if not X.shape[1]:
        return 0.0
    return parts.scale * parts.wp * math.sqrt(float(np.einsum("ij,ij->i", X, X).max()))


def _bound_applies(parts: _Parts) -> bool:
    """The inclusion bound holds for interpolation error on position parts only."""
    return not parts.line and not (parts.P.shape[0] and (parts.wr > 0).any())


def _banded(parts: _Parts, pins, band, k_max, uncertified, progress):
    n = parts.n_frames
    n_chunks = len(range(0, max(n - 2, 0), CHUNK))
    anchors = _pieces(n, pins)
    n_seg = anchors.size - 1
    m_cap = k_max - n_seg + 1
    m_caps = [min(int(b - a + 1), m_cap) for a, b in zip(anchors[:-1], anchors[1:],
                                                         strict=True)]
    n_steps = n_chunks + sum(-(-(m - 1) // LEVELS_PER_STEP) for m in m_caps)
    Ec = band_table(parts, band, progress, (0, n_steps))
    bound = float(_band_lower_bound(Ec, band)) if _bound_applies(parts) else math.nan
    # Results below `proof` are certified; without `uncertified` the DP keeps only those.
    proof = bound * (1.0 - CERT_RTOL) - CERT_ATOL * _extent(parts)
    if np.isfinite(bound) and proof <= 0.0 and not uncertified:
        raise ValueError(f"nothing can be certified with band={band}: the bound on longer "
                         f"intervals ({bound:.3g}) is at the table's rounding level (a hold or "
                         f"straight stretch longer than {band} frames); raise band, or pass "
                         "uncertified=True for the band's unproven optimum")
    cap = proof if np.isfinite(bound) and not uncertified else np.inf
    step = n_chunks
    segments = []
    for (a, b), m_max in zip(zip(anchors[:-1], anchors[1:], strict=True), m_caps,
                             strict=True):
        a, b = int(a), int(b)
        m = b - a + 1
        off = np.zeros((m_max + 1, m), dtype=np.uint16)
        C = np.full(m_max + 1, np.nan)
        prev = np.full(m, np.inf)
        prev[0] = 0.0
        iters = 0
        reach = _band_reach(Ec, a, m, band, cap)
        Emin, Emax, Tail = _band_block_bounds(Ec, a, m, band)
        for m0 in range(2, m_max + 1, LEVELS_PER_STEP):
            m1 = min(m0 + LEVELS_PER_STEP, m_max + 1)
            iters += _band_dp(Ec, a, m, band, m0, m1, m_max, cap, reach, Emin, Emax, Tail, prev,
                              C, off)
            step += 1
            if progress is not None:
                progress(step, n_steps)
        segments.append(_Segment(a, b, C, off, int(iters)))
    del Ec
    sel = LongTakeSelections(segments, n, k_max, pins, method="banded", bound=bound,
                             band=band, capped=bool(np.isfinite(cap)))
    if np.isfinite(cap) and not np.isfinite(sel.errors).any():
        # With pins, every piece between them needs a certified value for some total k.
        raise ValueError(f"no k up to k_max={k_max} could be certified with band={band} "
                         f"(bound {bound:.4g}); raise k_max or band, or pass "
                         "uncertified=True for the band's unproven optimum")
    if np.isfinite(bound):
        cert = np.isfinite(sel.errors) & (np.nan_to_num(sel.errors, nan=np.inf) < proof)
        cert.flags.writeable = False
        sel.certified = cert
    return sel


def banded(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    band: int = DEFAULT_BAND,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    uncertified: bool = False,
    progress: Progress = None,
) -> LongTakeSelections:
    """Keyframes of a long take for every k by the band-limited DP, certified where proven.

    The error table is computed for intervals of at most ``band`` frames only, and the exact
    minimax DP runs over it. By the inclusion bound (E[a, b] <= 2 E[i, j] inside [i, j]),
    every interval longer than the band has error >= ``bound`` = half the smallest maximum
    of the band over a window of band + 1 frames. Every k whose banded optimum C_k is below
    ``bound`` is therefore the exact optimum, with the same set (tie rule included):
    ``status(k) == "certified"``. To allow for rounding, "below" means by a relative 1e-6
    of the bound and by 1e-9 of the data's extent (the tables' accuracy): a take with a hold
    or straight stretch longer than the band (true bound 0) certifies nothing. The bound
    holds for interpolation error on position parts only; with sphere parts or line error
    nothing is certified and every k the band can reach gets the band's optimum
    (``"approximate"``).

    Where the bound applies, the DP keeps only values below it, which proves the same k and
    skips the columns no such value reaches: k that cannot be certified then have no result
    (unless ``uncertified=True``).

    Parameters
    ----------
    positions, spheres, weights, error, time_weight
        The curve, as in :func:`~keyposes.error_table`.
    band : int
        Longest interval L in frames, >= 2; L >= N - 1 runs the exact method (with a
        warning). Larger bands certify more k (smaller k) at O(N L^2) time and 8 N L bytes.
        Default 300.
    k_max : int, optional
        Largest k. Default min(N, max(2000, 6 k_min)) with k_min = ceil((N - 1) / L) + 1,
        the fewest keyframes the band can reach. The DP costs O(k_max N) column steps of
        O(1) typical work each (exact block bounds pick the few predecessors worth a look)
        and 2 N k_max bytes of back-pointers.
    fixed : sequence of int, optional
        Frames that must be keyframes (exact allocation across the pieces between them).
    uncertified : bool
        Also give the band's optimum for the k the certificate cannot prove (status
        ``"approximate"``).
    progress : callable(done, total), optional
        Called after each chunk of the table and each block of DP levels.

    Returns
    -------
    LongTakeSelections
        ``.keyframes(k)``, ``.error(k)``, ``.errors``, ``.certified``, ``.bound``,
        ``.status(k)`` (``"certified"`` or ``"approximate"``).

    Raises
    ------
    ValueError, TypeError
        For a bad curve (as error_table), band < 2, k_max out of range, bad pins.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 40 * np.pi, 4000)
    >>> X = np.column_stack([t, np.sin(t), np.cos(0.5 * t)])
    >>> sel = keyposes.banded(X, band=300, k_max=200)
    >>> sel.status(200)
    'certified'
    """
    parts = _prepare(positions, spheres, weights, error, time_weight)
    n = parts.n_frames
    band = _check_band(band)
    progress = _check_progress(progress)
    pins = check_frames(fixed, n, "fixed")
    anchors = _pieces(n, pins)
    k_min = anchors.size + sum(-(-int(b - a) // band) - 1
                               for a, b in zip(anchors[:-1], anchors[1:], strict=True))
    if k_max is None:
        k_max = min(n, max(BANDED_K_MAX, 6 * k_min))
    else:
        k_max = check_k(k_max, n, "k_max")
    if band >= n - 1:
        return _fallback((positions, spheres, weights, error, time_weight), n, k_max, pins,
                         f"band={band} >= the {n - 1} frame steps of the take", band=band)
    if k_max < k_min:
        raise ValueError(f"k_max={k_max} is too small: with band={band} (and the pins) no set "
                         f"has fewer than {k_min} keyframes; raise k_max or band")
    if not isinstance(uncertified, bool | np.bool_):
        raise TypeError(f"uncertified must be True or False, got {uncertified!r}")
    return _banded(parts, pins, band, k_max, bool(uncertified), progress)


# ----------------------------------------------------------------------------- dispatch


def _resolve_method(method, n: int) -> str:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if method == "auto":
        return "exact" if n <= AUTO_EXACT_MAX else "segmented"
    return method
