"""The refined method for long takes: every k, small k close to the exact optimum.

Small k (up to ``REFINE_K``, and up to the segmented variant's smallest k): the exact
all-k DP on every s-th frame (s the smallest step leaving at most ``REFINE_FRAMES`` frames;
pins are kept), then each k-set is refined at full resolution: every keyframe may move
within +-s frames of its place, and an exact minimax DP over those windows (interval errors
evaluated from the curve itself) picks the best chain; windows are re-centred and the DP
repeated while a keyframe ends on a window's edge. Larger k: the segmented variant and,
where its certificate holds, the banded DP. For each k the best of the parts is kept, and
its C_k is the largest interval error of the returned set at full resolution.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from keyposes import _defaults
from keyposes._defaults import BAND, SIGMA, THRESHOLD, WINDOW
from keyposes._kernels.intervals import interval_errors
from keyposes._kernels.refine import chain_sq, window_chain
from keyposes._prepared import PreparedCurve, prepare
from keyposes._validation import (
    check_band,
    check_pins,
    check_progress,
    check_sigma,
    check_threshold,
    check_window,
)
from keyposes.methods import banded as banded_method
from keyposes.methods import exact, segmented
from keyposes.methods.result import Outcome, RefinedSelections

__all__ = ["refined", "run", "subsample_step"]

# Window DPs per level of the refinement at most (another while a keyframe ends on a
# window's edge).
PASSES = 4

Progress = Callable[[int, int], object] | None


def subsample_step(n: int, frames: int | None = None) -> int:
    """The step s of the refined method's subsampled DP: the smallest leaving at most
    ``frames`` frames of n (default ``REFINE_FRAMES``, 3,000; 1: the take is short enough
    for the exact method itself).

    >>> subsample_step(30_000), subsample_step(2_000)
    (11, 1)
    """
    frames = _defaults.REFINE_FRAMES if frames is None else frames
    return max(1, -(-(n - 1) // (frames - 1)))


def run(
    prepared: PreparedCurve,
    *,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    window: int = WINDOW,
    threshold: float = THRESHOLD,
    sigma: float = SIGMA,
    band: int = BAND,
    progress: Progress = None,
) -> Outcome:
    """The refined method on a prepared curve (parameters as in :func:`refined`)."""
    n = prepared.n_frames
    window = check_window(window)
    threshold = check_threshold(threshold)
    sigma = check_sigma(sigma)
    band = check_band(band)
    progress = check_progress(progress)
    k_max, pins, anchors = check_pins(k_max, fixed, n)
    need = anchors.size
    step = subsample_step(n)
    if step == 1:
        return exact.fallback(prepared, k_max, pins, f"the {n} frames fit the refined "
                              f"method's subsample of {_defaults.REFINE_FRAMES}")
    parts, params = {}, {"step": step, "refine_window": step}
    k_top = min(k_max, _defaults.REFINE_K)
    if k_max > _defaults.REFINE_K:
        # every k of its own (its cuts need a number of keyframes not known before it runs)
        seg = segmented.run(prepared, window=window, threshold=threshold, sigma=sigma,
                            fixed=pins).selections
        if seg.ks[0] <= k_max:
            parts["segmented"] = seg
            params.update(window=seg.window, threshold=threshold,
                          segmented_k=[int(seg.ks[0]), min(int(seg.ks[-1]), k_max)])
        k_top = min(k_max, max(_defaults.REFINE_K, int(seg.ks[0])))
        bd = banded_method.certified(prepared, band=band, k_max=k_max, pins=pins)
        if bd is not None and bd.certified.any():
            parts["banded"] = bd
            cert = np.flatnonzero(bd.certified)
            params.update(band=band, certified_k=[int(cert[0]), int(cert[-1])])
    sets, errors = _refined_sets(prepared, pins, step, need, k_top, progress)
    params["refined_k"] = [need, k_top]
    best = np.full(k_max + 1, np.nan)
    best[: errors.size] = errors[: k_max + 1]
    for name, sel in parts.items():
        theirs = np.full(k_max + 1, np.nan)
        m = min(k_max, sel.k_max) + 1
        theirs[:m] = sel.errors[:m]
        if name == "banded":  # only its proven values
            theirs[:m][~sel.certified[:m]] = np.nan
        better = np.isfinite(theirs) & ~(best <= theirs)
        best[better] = theirs[better]
    sets = {k: f for k, f in sets.items() if errors[k] == best[k]}
    return Outcome(RefinedSelections(n, k_max, pins, sets, best, parts, params))


def refined(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    window: int = WINDOW,
    threshold: float = THRESHOLD,
    sigma: float = SIGMA,
    band: int = BAND,
    progress: Progress = None,
) -> RefinedSelections:
    """Keyframes of a long take for every k from 2 to k_max, small k close to the optimum.

    For k up to 50 (and up to the segmented variant's smallest k): the exact DP on every
    s-th frame, s the smallest step leaving at most 3,000 frames (pins kept), then every
    keyframe of each set may move within +-s frames: an exact minimax DP over those windows
    at full resolution picks the best chain, re-centred while a keyframe ends on a window's
    edge. For larger k, the segmented variant (:func:`segmented`) and the banded DP's
    certified results (:func:`banded`). Each k keeps the best of these; ``error(k)`` is the
    true largest interval error of ``keyframes(k)``. A take of at most 3,000 frames runs
    the exact method (with a warning).

    Parameters
    ----------
    positions, spheres, weights, error, time_weight
        The curve, as in :func:`~keyposes.error_table`.
    k_max : int, optional
        Largest k, default N. Up to 50 only the subsampled DP and its refinement run.
    fixed : sequence of int, optional
        Frames that must be keyframes (kept in the subsample and never moved).
    window, threshold, sigma
        The segmented variant's, as in :func:`segmented`.
    band : int
        The banded DP's, as in :func:`banded` (certified results only).
    progress : callable(done, total), optional
        Called after each refined k.

    Returns
    -------
    RefinedSelections
        ``.keyframes(k)``, ``.error(k)``, ``.errors``, ``.status(k)`` (``"exact"`` for the
        fewest keyframes, the only such set; ``"certified"`` where the banded DP proved k;
        else ``"approximate"``), ``.source``, ``.parameters``.

    Raises
    ------
    ValueError, TypeError
        For a bad curve (as error_table), bad parameters, k_max out of range or below the
        keyframes the pins need, bad pins.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 60 * np.pi, 6000)
    >>> X = np.column_stack([t, np.sin(t), np.cos(0.5 * t)])
    >>> sel = keyposes.refined(X, k_max=10)
    >>> sel.parameters["step"], sel.status(3), sel.keyframes(3).size
    (3, 'approximate', 3)
    """
    prepared = prepare(positions, spheres, weights, error, time_weight)
    return run(prepared, k_max=k_max, fixed=fixed, window=window, threshold=threshold,
               sigma=sigma, band=band, progress=progress).selections


def true_errors(parts: PreparedCurve, frames: np.ndarray) -> np.ndarray:
    """The full-resolution error of each interval of the sorted keyframes ``frames``."""
    a = np.ascontiguousarray(frames[:-1], dtype=np.int64)
    b = np.ascontiguousarray(frames[1:], dtype=np.int64)
    out = np.empty(a.shape[0])
    interval_errors(parts.X, parts.wp, parts.P, parts.wr, parts.line, a, b, out)
    return parts.unscale(out)


def _subsample(parts: PreparedCurve, pins: np.ndarray, step: int):
    """(rows kept, the subsampled curve, the pins' rows in it)."""
    n = parts.n_frames
    idx = np.union1d(np.union1d(np.arange(0, n, step), [n - 1]), pins).astype(np.int64)
    sub = PreparedCurve(np.ascontiguousarray(parts.X[idx]), parts.wp,
                        np.ascontiguousarray(parts.P[:, idx]), parts.wr, parts.line,
                        parts.scale, parts.size_exponent)
    return idx, sub, np.searchsorted(idx, pins)


def _refined_sets(parts, pins, step, k_lo, k_hi, progress):
    """{k: refined frames} and errors (k_hi + 1,) for k = k_lo..k_hi; the k are refined on
    a few threads (the kernels are serial and release the GIL)."""
    idx, sub, sub_pins = _subsample(parts, pins, step)
    sel = exact.run(sub, k_max=min(k_hi, idx.size), fixed=sub_pins).selections
    errors = np.full(k_hi + 1, np.nan)
    sets = {}
    top = min(k_hi, sel.k_max)
    with ThreadPoolExecutor(max_workers=max(1, numba.get_num_threads())) as pool:
        jobs = {k: pool.submit(refine, parts, idx[sel.keyframes(k)], pins, step)
                for k in range(k_lo, top + 1)}
        for done, k in enumerate(jobs, 1):
            sets[k] = jobs[k].result()
            if progress is not None:
                progress(done, k_hi - k_lo + 1)
    for k in range(top + 1, k_hi + 1):  # more keyframes than the subsample has frames
        sets[k] = refine(parts, _spread(sets[k - 1]), pins, step)
        if progress is not None:
            progress(k - k_lo + 1, k_hi - k_lo + 1)
    for k in range(k_lo, k_hi + 1):
        errors[k] = true_errors(parts, sets[k]).max()
    return sets, errors


def _spread(frames):
    """One more keyframe: the middle of the longest interval (a seed for refine)."""
    g = int(np.argmax(np.diff(frames)))
    return np.insert(frames, g + 1, (frames[g] + frames[g + 1]) // 2)


def refine(parts: PreparedCurve, frames: np.ndarray, pins: np.ndarray, radius: int,
           passes: int = PASSES) -> np.ndarray:
    """The best chain found with each keyframe within about +-radius of ``frames`` (ends
    and pins stay): coarse to fine, every ``ceil(r / 4)``-th frame within +-r, then r = that
    stride, down to every frame; each level re-centred up to ``passes`` times while a
    keyframe ends on its window's edge."""
    frames = np.asarray(frames, dtype=np.int64)
    fixed = np.isin(frames, pins)
    fixed[[0, -1]] = True
    r = max(int(radius), 1)
    while True:
        stride = -(-r // 4)
        J = -(-r // stride)
        frames = _level(parts, frames, fixed, stride, J, passes)
        if stride == 1:
            return frames
        r = stride


def _level(parts, frames, fixed, stride, J, passes):
    """Window DPs on the grid of ``stride`` frames, +-J steps around the keyframes."""
    for _ in range(passes):
        lo, hi = _windows(frames, fixed, stride * J)
        now = math.sqrt(chain_sq(parts.X, parts.wp, parts.P, parts.wr, parts.line, frames))
        cap = now * now * (1.0 + 1e-9) if math.isfinite(now) else math.inf
        out = np.empty_like(frames)
        v = window_chain(parts.X, parts.wp, parts.P, parts.wr, parts.line, lo, hi, frames,
                          stride, J, cap, out)
        if not math.isfinite(v) or np.array_equal(out, frames):
            break
        edge = np.abs(out - frames) == stride * J
        frames = out
        if not (edge & ~fixed).any():
            break
    return frames


def _windows(c: np.ndarray, fixed: np.ndarray, r: int):
    """Disjoint windows c -+ r around the keyframes c (split at the midpoints between
    them), one frame for the fixed ones."""
    lo, hi = c - r, c + r
    mid = (c[:-1] + c[1:]) // 2
    hi[:-1] = np.minimum(hi[:-1], mid)
    lo[1:] = np.maximum(lo[1:], mid + 1)
    lo[fixed] = c[fixed]
    hi[fixed] = c[fixed]
    return np.ascontiguousarray(lo), np.ascontiguousarray(hi)
