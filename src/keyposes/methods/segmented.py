"""The segmented variant for long takes (docs/definitions.md, Long takes): exact windows,
cuts, exact allocation.

A window of ``window`` frames slides along the take, the take is cut at an important key pose
of each window's saliency diagram and each segment is solved exactly; cuts are keyframes and
keyframes are allocated across segments optimally for every total k. Results are approximate
(never better than the exact optimum). Linear in N.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from keyposes._defaults import SIGMA, THRESHOLD, WINDOW
from keyposes._kernels.dp import cut_inclusion
from keyposes._lazy import column_values, lazy_salient_poses
from keyposes._prepared import PreparedCurve, prepare
from keyposes._validation import (
    check_pins,
    check_progress,
    check_sigma,
    check_threshold,
    check_window,
)
from keyposes.diagram import saliency_diagram
from keyposes.exceptions import ParameterError
from keyposes.methods.exact import fallback, pieces
from keyposes.methods.result import LongTakeSelections, Outcome
from keyposes.selection import Segment

__all__ = ["run", "segmented"]

Progress = Callable[[int, int], object] | None


def run(
    prepared: PreparedCurve,
    *,
    window: int = WINDOW,
    threshold: float = THRESHOLD,
    sigma: float = SIGMA,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    progress: Progress = None,
) -> Outcome:
    """The segmented variant on a prepared curve (parameters as in :func:`segmented`)."""
    n = prepared.n_frames
    window = check_window(window)
    threshold = check_threshold(threshold)
    progress = check_progress(progress)
    sigma = check_sigma(sigma)
    k_max, pins, _ = check_pins(k_max, fixed, n)
    if window >= n:
        return fallback(prepared, k_max, pins, f"{{window}} >= the {n} frames of the take",
                        window=window)
    segments, inclusion = _segmented(prepared, pins, window, threshold, sigma, k_max, progress)
    sel = LongTakeSelections(segments, n, k_max, pins, method="segmented", window=window,
                             cut_inclusion=inclusion)
    return Outcome(sel)


def segmented(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    window: int = WINDOW,
    threshold: float = THRESHOLD,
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
    Time O(N W^2) for the windows' DPs (the exact method's table-free DP on each window),
    O(N W) memory
    for the segments' back-pointers, plus the allocation: for each segment a scan over the totals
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
    prepared = prepare(positions, spheres, weights, error, time_weight)
    return run(prepared, window=window, threshold=threshold, sigma=sigma, k_max=k_max,
               fixed=fixed, progress=progress).selections


def _segmented(parts: PreparedCurve, pins, window, threshold, sigma, k_max, progress):
    n = parts.n_frames
    anchors = pieces(n, pins)
    n_seg_min = anchors.size - 1
    segments = []
    inclusion = {}  # segment index -> q of the cut that ends it (see cut_inclusion)
    for a, b in zip(anchors[:-1], anchors[1:], strict=True):
        a, b = int(a), int(b)
        start = a
        while b - start + 1 > window:
            sel, prefix = _window_dp(parts, start, start + window)
            cut = _choose_cut(saliency_diagram(sel, sigma=sigma).values, threshold)
            win = sel.segments[0]
            segments.append(_prefix_segment(win, prefix, cut, k_max, start))
            inclusion[len(segments) - 1] = cut_inclusion(win.offsets, win.n - 1, cut, win.m_max)
            start += cut
            if progress is not None:
                progress(start, n - 1)
        m = b - start + 1
        sel, _ = _window_dp(parts, start, b + 1, min(m, k_max))
        segments.append(_shift(sel.segments[0], start))
        if progress is not None:
            progress(b, n - 1)
    if k_max < len(segments) + 1:
        cuts = len(segments) - n_seg_min
        raise ParameterError(f"{{k_max}} is less than the {len(segments) + 1} keyframes the "
                             f"{cuts} cut{'s' if cuts != 1 else ''} between windows, the pins "
                             "and both ends need", kind="segmented_cuts", k_max=k_max)
    return segments, inclusion


def _shift(seg: Segment, start: int) -> Segment:
    return replace(seg, start=seg.start + start, stop=seg.stop + start)


def _prefix_segment(win: Segment, prefix, cut: int, k_max: int, start: int) -> Segment:
    """The segment of window frames 0..cut (from ``start`` in the take) from the window's
    own all-k DP ``win`` and its ``prefix`` C curves (see :func:`_window_dp`)."""
    m_max = min(cut + 1, k_max)
    off = win.offsets[: m_max + 1, : cut + 1].copy()
    return Segment(start, start + cut, prefix(cut, m_max), off, 0)


def _window_dp(parts: PreparedCurve, a: int, b: int, k_max: int | None = None):
    """(the all-k DP of frames a..b-1 detrended on their own, as Selections; prefix(cut,
    m_max): the C curve of the window's frames 0..cut, m = 2..m_max). The DP runs forward
    from frame 0, so its values and back-pointers up to ``cut`` are the prefix's own DP:
    identical to ``segment_dp`` on the prefix. The lazy exact DP on the window's own
    prepared curve (bitwise the DP on its table, in about 2/3 of the time at 600 frames;
    the table is never built)."""
    X, P = parts.local_parts(a, b)
    hold = None if parts.hold is None else parts.holds(a, b)
    local = PreparedCurve(X, parts.wp, P, parts.wr, parts.error, parts.scale,
                          parts.size_exponent, hold)
    sel = lazy_salient_poses(local, k_max=k_max, keep_values=True)
    return sel, lambda cut, m_max: column_values(sel.values[0], cut, m_max)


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
