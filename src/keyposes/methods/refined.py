"""The refined method for long takes: every k, small k close to the exact optimum.

Small k (up to ``REFINE_K``, and up to the segmented variant's smallest k): the exact
all-k DP on every s-th frame (s the smallest step leaving at most ``REFINE_FRAMES`` frames;
pins are kept), then each k-set is refined at full resolution: every keyframe may move
within +-s frames of its place, and an exact minimax DP over those windows (interval errors
evaluated from the curve itself) picks the best chain, coarse to fine. Larger k: the
segmented variant and,
where its certificate holds, the banded DP. For each k the best of the parts is kept, and
its C_k is the largest interval error of the returned set at full resolution.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from keyposes import _defaults
from keyposes._defaults import BAND, SIGMA, THRESHOLD, WINDOW
from keyposes._kernels.intervals import interval_errors
from keyposes._prepared import PreparedCurve, prepare
from keyposes._validation import (
    check_band,
    check_bool,
    check_int,
    check_pins,
    check_progress,
    check_sigma,
    check_threshold,
    check_window,
)
from keyposes.exceptions import ParameterWarning
from keyposes.methods import REGISTRY, check_runs, exact, refine_cost, segmented
from keyposes.methods import banded as banded_method
from keyposes.methods.refinement import chain_value, refine, scan_arrays
from keyposes.methods.result import Outcome, RefinedSelections

__all__ = ["refined", "run", "subsample_step"]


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
    refine_k: int | None = None,
    certify: bool | None = None,
    progress: Progress = None,
) -> Outcome:
    """The refined method on a prepared curve (parameters as in :func:`refined`)."""
    check_runs("refined", prepared.error)
    n = prepared.n_frames
    window = check_window(window)
    threshold = check_threshold(threshold)
    sigma = check_sigma(sigma)
    band = check_band(band)
    refine_k = _defaults.REFINE_K if refine_k is None else check_int(refine_k, "refine_k", 0)
    certify = _defaults.REFINE_CERTIFY if certify is None else check_bool(certify, "certify")
    progress = check_progress(progress)
    k_max, pins, anchors = check_pins(k_max, fixed, n)
    if band != BAND and not certify:
        warnings.warn(ParameterWarning("{band} is a setting of the refined method's "
                                       "certificate ({certify:set}); it is ignored",
                                       kind="band_unused", band=band, certify=True),
                      stacklevel=3)
    need = anchors.size
    step = subsample_step(n)
    if step == 1:
        return exact.fallback(prepared, k_max, pins, f"the {n} frames fit the refined "
                              f"method's subsample of {_defaults.REFINE_FRAMES}")
    parts, params = {}, {"step": step, "refine_window": step}
    small = max(_defaults.REFINE_K, refine_k)
    # the segmented variant gives no k below (the fewest windows that cover the take) + 1:
    # without it, the subsampled DP gives every k
    run_seg = k_max > small and k_max >= -(-(n - 1) // (window - 1)) + 1
    run_band = run_seg and certify and prepared.bound_holds
    idx, sub, sub_pins = _subsample(prepared, pins, step)
    # the subsampled DP's largest k: up to the segmented variant's smallest, at most (its
    # windows advance by at least half their length) the pieces between pins + 2 N / W
    k_sub = min(k_max, max(small, (n - 1) // (window // 2) + need + 1) if run_seg else k_max)
    k_sub = min(k_sub, idx.size)
    stages = _Stages(progress, {
        "segmented": REGISTRY["segmented"].estimate(n, window=window) if run_seg else 0.0,
        "banded": 3.0 * REGISTRY["banded"].estimate(n, band=band) if run_band else 0.0,
        "subsample": REGISTRY["exact"].estimate(idx.size, k_max=k_sub),
        "refine": refine_cost(n, max(0, min(refine_k, k_max) - need + 1)),
    })
    # The small k run on the pool's threads while the segmented variant runs on this one;
    # each part holds one of the cores' slots while it computes, so that the segmented
    # variant (the longest serial part) keeps a core of its own and the refinement gets
    # the rest (on 2 cores: one k at a time beside it, two once it is done).
    with _Workers(max(1, numba.get_num_threads())) as pool:
        small_job = pool.submit(_small_sets, prepared, pins, step, sub, sub_pins,
                                idx, need, k_sub, min(refine_k, small), stages, pool,
                                slot=False)
        k_top = k_max
        with pool.slot:
            if run_seg:
                # every k of its own (its cuts need a number of keyframes not known before)
                seg = segmented.run(prepared, window=window, threshold=threshold,
                                    sigma=sigma, fixed=pins,
                                    progress=stages.hook("segmented")).selections
                if seg.ks[0] <= k_max:
                    parts["segmented"] = seg
                    params.update(window=seg.window, threshold=threshold,
                                  segmented_k=[int(seg.ks[0]), min(int(seg.ks[-1]), k_max)])
                k_top = min(k_max, max(small, int(seg.ks[0])))
            if run_band:
                bd = banded_method.certified(prepared, band=band, k_max=k_max, pins=pins,
                                             progress=stages.hook("banded"))
                if bd is not None and bd.certified.any():
                    parts["banded"] = bd
                    cert = np.flatnonzero(bd.certified)
                    params.update(band=band, certified_k=[int(cert[0]), int(cert[-1])])
        sel, scans, sets, errors = small_job.result()
        _more_sets(prepared, scans, pins, step, sel, idx, refine_k, sets, errors, k_top, pool)
    del scans
    top = min(refine_k, k_top)
    if top >= need:
        params["refined_k"] = [need, top]
    if k_top > max(top, need - 1):
        params["subsample_k"] = [max(top + 1, need), k_top]
    ks = np.array(sorted(errors), dtype=np.int64)
    errors_k = prepared.unscale(np.sqrt(np.array([errors[k] for k in ks])))
    errors = np.full(k_max + 1, np.nan)
    errors[ks] = errors_k
    best = errors.copy()
    for name, sel in parts.items():
        theirs = np.full(k_max + 1, np.nan)
        m = min(k_max, sel.k_max) + 1
        theirs[:m] = sel.errors[:m]
        if name == "banded":  # only its proven values
            theirs[:m][~sel.certified[:m]] = np.nan
        better = np.isfinite(theirs) & ~(best <= theirs)
        best[better] = theirs[better]
    sets = {k: f for k, f in sets.items() if errors[k] == best[k]}
    stages.finish()
    return Outcome(RefinedSelections(n, k_max, pins, sets, best, parts, params))


class _Workers(ThreadPoolExecutor):
    """A thread pool whose jobs each hold one of ``cores`` slots while they run (``slot``,
    a semaphore the caller may hold too): at most ``cores`` parts compute at once, however
    many wait. ``submit(..., slot=False)`` for a job that only waits on others."""

    def __init__(self, cores: int):
        super().__init__(max_workers=cores + 1)
        self.slot = threading.BoundedSemaphore(cores)

    def submit(self, fn, /, *args, slot: bool = True, **kwargs):
        if not slot:
            return super().submit(fn, *args, **kwargs)

        def held():
            with self.slot:
                return fn(*args, **kwargs)

        return super().submit(held)


class _Stages:
    """One progress hook over the method's parts, which may run at the same time: each
    part's share of the bar is set by its estimated cost, and ``hook(name)`` is that part's
    own ``progress(done, total)``; the bar shows the sum of the parts' done shares."""

    UNITS = 10_000

    def __init__(self, progress, costs):
        self.progress = progress
        total = sum(costs.values()) or 1.0
        self.share = {name: c / total for name, c in costs.items()}
        self.done = dict.fromkeys(costs, 0.0)
        self.last = 0
        self.lock = threading.Lock()
        if progress is not None:
            progress(0, self.UNITS)

    def hook(self, name):
        if self.progress is None:
            return None

        def report(done, total):
            if total:
                self.report(name, min(done / total, 1.0))

        return report

    def report(self, name, fraction):
        with self.lock:
            self.done[name] = max(self.done[name], fraction)
            units = int(self.UNITS * min(sum(self.share[p] * f for p, f in self.done.items()),
                                         1.0))
            if units <= self.last:  # the bar never goes back
                return
            self.last = units
        self.progress(units, self.UNITS)

    def finish(self):
        if self.progress is not None:
            with self.lock:
                self.last = self.UNITS
            self.progress(self.UNITS, self.UNITS)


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
    refine_k: int | None = None,
    certify: bool | None = None,
    progress: Progress = None,
) -> RefinedSelections:
    """Keyframes of a long take for every k from 2 to k_max, small k close to the optimum.

    Small k: the exact DP on every s-th frame, s the smallest step leaving at most 3,000
    frames (pins kept). For k up to ``refine_k`` (50) every keyframe of its set may then
    move within +-s frames: exact minimax DPs over those windows, coarse to fine (every
    ceil(s / 4)-th frame within +-s, the interval errors measured on that grid, then finer
    grids around the result, the last one on every frame, exact). The k above
    ``refine_k``, up to the segmented
    variant's smallest k, keep the subsampled DP's sets as they are. Larger k: the
    segmented variant (:func:`segmented`) and, with ``certify=True``, the banded DP's
    certified results (:func:`banded`). Each k keeps the best of these; ``error(k)`` is
    the true largest interval error of ``keyframes(k)``. Linear in N. A take of at most
    3,000 frames runs the exact method (with a warning).

    Parameters
    ----------
    positions, spheres, weights, error, time_weight
        The curve, as in :func:`~keyposes.error_table`.
    k_max : int, optional
        Largest k, default N. Up to 50 (``refine_k`` if larger) only the subsampled DP and
        its refinement run.
    fixed : sequence of int, optional
        Frames that must be keyframes (kept in the subsample and never moved).
    window, threshold, sigma
        The segmented variant's, as in :func:`segmented`.
    band : int
        The banded DP's, as in :func:`banded` (with ``certify=True``).
    refine_k : int >= 0, optional
        The k refined at full resolution: 2 .. refine_k (default 50,
        ``_defaults.REFINE_K``; 0: none). Each refined k costs about 10 to 15 passes of
        the take's frame errors (~0.06 s per 100,000 frames of D = 93 on this project's
        machine), a k left unrefined one; refined, the small k of bench_smallk's 30,000-frame
        takes are within 0.6% of the optimum at the median (worst 2.2%), unrefined within
        about 1% (worst 3.5%), and the gap grows with s (about 1.7% more at the median at
        100,000 frames). Values above 50 refine more k (up to the segmented variant's
        smallest), at that cost each.
    certify : bool, optional
        Also run the banded DP (``band``) and keep its certified results: those k are then
        ``"certified"`` (proven optimal). Default False (``_defaults.REFINE_CERTIFY``): it
        costs about as much as the rest of the method again (10 s at 100,000 frames) and
        changes C_k for a few large k by a fraction of a percent at most.
    progress : callable(done, total), optional
        Called as the parts run (the segmented variant's windows, the banded DP, the
        subsampled DP, each refined k), ``done`` of ``total`` units shared by their
        estimated costs.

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
               sigma=sigma, band=band, refine_k=refine_k, certify=certify,
               progress=progress).selections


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
                        np.ascontiguousarray(parts.P[:, idx]), parts.wr, parts.error,
                        parts.scale, parts.size_exponent)
    return idx, sub, np.searchsorted(idx, pins)


def _small_sets(parts, pins, step, sub, sub_pins, idx, k_lo, k_sub, top, stages, pool):
    """(the subsampled DP's selections for k up to k_sub, the refinement's scan arrays,
    {k: frames}, {k: squared true error in kernel units}) with the DP's sets for k =
    k_lo..top refined on the pool's threads (the kernels are serial and release the
    GIL)."""
    with pool.slot:
        scans = scan_arrays(parts, step, True)
        sel = exact.run(sub, k_max=k_sub, fixed=sub_pins,
                        progress=stages.hook("subsample")).selections
    tick = stages.hook("refine")
    jobs = {k: pool.submit(_one, parts, scans, idx[sel.keyframes(k)], pins, step, True)
            for k in range(k_lo, min(top, sel.k_max) + 1)}
    sets, errors = {}, {}
    for done, (k, job) in enumerate(jobs.items(), 1):
        sets[k], errors[k] = job.result()
        if tick is not None:
            tick(done, len(jobs))
    return sel, scans, sets, errors


def _one(parts, scans, frames, pins, step, refine_it):
    """(frames, refined if asked; their squared true error in kernel units)."""
    if refine_it:
        return refine(parts, frames, pins, step, scans=scans)
    return frames, chain_value(parts, scans, 1, frames)


def _more_sets(parts, scans, pins, step, sel, idx, refine_k, sets, errors, k_top, pool):
    """Fill ``sets`` and ``errors`` (as :func:`_small_sets`) up to k_top: the subsampled
    DP's sets (refined up to ``refine_k``), and beyond the k it computed, one more keyframe
    at a time in the middle of the longest interval."""
    first = max(sets, default=int(sel.ks[0]) - 1) + 1
    jobs = {k: pool.submit(_one, parts, scans, idx[sel.keyframes(k)], pins, step,
                           k <= refine_k)
            for k in range(first, min(k_top, sel.k_max) + 1)}
    for k, job in jobs.items():
        sets[k], errors[k] = job.result()
    for k in range(max(sets) + 1, k_top + 1):  # more keyframes than the subsample has
        sets[k], errors[k] = _one(parts, scans, _spread(sets[k - 1]), pins, step,
                                  k <= refine_k)


def _spread(frames):
    """One more keyframe: the middle of the longest interval (a seed for refine)."""
    g = int(np.argmax(np.diff(frames)))
    return np.insert(frames, g + 1, (frames[g] + frames[g + 1]) // 2)
