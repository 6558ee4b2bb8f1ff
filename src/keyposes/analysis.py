"""One call from a curve to its error table, optimal keyframes and saliency diagram."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from keyposes._defaults import BAND, INTERVALS, OBJECTIVES, SIGMA, THRESHOLD, WINDOW
from keyposes._kernels.many import interp_lower
from keyposes._kernels.skeleton import FRAME_MEAN
from keyposes._prepared import prepare
from keyposes._validation import (
    check_band,
    check_choice,
    check_frame_numbers,
    check_progress,
    check_threshold,
    check_window,
)
from keyposes.diagram import SaliencyDiagram, saliency_diagram
from keyposes.methods import REGISTRY, resolve, unused_settings
from keyposes.selection import Selections, salient_poses

__all__ = ["Analysis", "analyze"]

#: The warning of a take whose every C_k is 0 up to rounding (nothing to choose between).
STILL = ("every C_k is 0 (up to rounding): the curve never leaves the line between its end "
         "poses (a still take, a steady drift, or weights of 0), so every set of frames is "
         "optimal and no frame matters more than another; the sets follow the tie rule, and "
         "any spike of the diagram comes from it or a pin, not from the motion")


@dataclass(frozen=True)
class Analysis:
    """Everything :func:`analyze` computed for one take.

    Attributes
    ----------
    table : ndarray of shape (N, N), or None
        None: no method keeps the error table (the exact method evaluates the entries it
        needs without it); :func:`~keyposes.error_table` gives it to callers who want it.
    selections : Selections
        Optimal keyframe sets for every k.
    diagram : SaliencyDiagram
        The saliency diagram.
    frames : ndarray of shape (N,), int64
        The take's own frame number of each row (``arange(N)`` for plain arrays; a Curve's
        ``frames`` when it was cut or subsampled from a file).
    method : str
        The method that ran: ``"exact"``, ``"refined"``, ``"banded"`` or ``"segmented"``.
    still : bool
        True when every C_k is 0 up to rounding (a still take, a steady drift, weights of
        0; :func:`analyze` warned): no frame matters more than another.

    Examples
    --------
    >>> import numpy as np, keyposes, warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")  # (analyze warns that every C_k is 0)
    ...     res = keyposes.analyze(np.ones((30, 3)))
    >>> res.still
    True
    """

    table: np.ndarray | None
    selections: Selections
    diagram: SaliencyDiagram
    frames: np.ndarray
    method: str = "exact"
    still: bool = False

    def status(self, k: int) -> str:
        """How good the result for k keyframes is: ``"exact"`` (the exact method ran),
        ``"certified"`` (proven equal to the exact optimum by the banded DP's bound) or
        ``"approximate"`` (a valid k-set whose largest error may exceed the optimum)."""
        return self.selections.status(k)

    @property
    def parameters(self) -> dict | None:
        """What the method ran with, when it says (the refined method: ``step``, the k
        ranges of its parts, ``window``, ``band``); None otherwise."""
        own = self.selections.parameters
        return dict(own) if own is not None else None

    def keyposes(self, n: int | None = None, *, include_ends: bool = False,
                 by: str = "height", min_distance: float | None = None) -> np.ndarray:
        """The take's frame numbers of the n most salient key poses, most salient first.

        Options as in :meth:`SaliencyDiagram.keyposes` (`min_distance` in analysed frames,
        i.e. rows of the curve; default three sigmas).
        """
        return self.frames[self.diagram.keyposes(n, include_ends=include_ends, by=by,
                                                 min_distance=min_distance)]

    def keyframes(self, k: int) -> np.ndarray:
        """The take's frame numbers of the optimal k keyframes, in time order."""
        return self.frames[self.selections.keyframes(k)]

    def __repr__(self) -> str:  # one line: the dataclass's would print every frame number
        table = "" if self.table is None else ", table=(N, N)"
        return (f"Analysis(method={self.method!r}, n_frames={self.frames.size}, frames="
                f"{self.frames[0]}..{self.frames[-1]}, selections={self.selections!r}, "
                f"diagram={self.diagram!r}{table})")


def analyze(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    sigma: float = SIGMA,
    k_range: Iterable[int] | None = None,
    weighting: str = "uniform",
    method: str = "auto",
    window: int = WINDOW,
    threshold: float = THRESHOLD,
    band: int = BAND,
    uncertified: bool = False,
    refine_k: int | None = None,
    certify: bool | None = None,
    progress: Callable[[int, int], object] | None = None,
    objective: str = "max",
    interval: str = "max",
) -> Analysis:
    """Error table, Salient Poses for every k and the saliency diagram, in one call.

    Parameters
    ----------
    positions : array_like of shape (N, D), or None, or a Curve
        As in :func:`error_table`; a :class:`~keyposes.Curve` also gives spheres, weights
        and the file's frame numbers.
    spheres, weights, error, time_weight
        As in :func:`error_table`.
    k_max, fixed
        As in :func:`salient_poses` (``fixed`` in row indices 0..N-1).
    sigma, k_range, weighting
        As in :func:`saliency_diagram` (``weighting="gain"`` reads the table, or computes
        the entries it needs from the curve when the method keeps no table).
    method : {"auto", "exact", "refined", "banded", "segmented"}
        ``"exact"``: the exact DP of :func:`salient_poses` on the error table, bitwise,
        without building the table: it evaluates the few entries (and frames of them) the
        DP needs; O(N^2) memory (8 N^2 bytes for the Gram matrix, 4 N k_max for the DP),
        refused up front, saying what it needs, when the machine lacks it.
        ``"refined"``: every k from 2 to k_max on a long take (:func:`refined`, linear in
        N): small k from the exact DP on a subsample, refined at full resolution; larger k
        from the segmented variant (and, with ``certify=True``, the banded DP's certified
        results). ``"segmented"``, ``"banded"``: the long-take methods of
        :func:`segmented` and :func:`banded` (linear in N). ``"auto"`` (default): exact
        up to 20,000 frames while the machine has the memory
        (``keyposes.methods.auto_choice``), refined beyond. A window or band that
        covers the whole take, or a take that fits the refined method's subsample, runs the
        exact method, with a warning.
    window, threshold
        The segmented variant's window length (>= 3 frames) and cut threshold (in (0, 1])
        (also the refined method's, for its larger k).
    band : int
        The banded DP's longest interval (>= 2 frames) (also the refined method's, with
        ``certify=True``).
    uncertified : bool
        Banded: also the band's optimum for the k the certificate cannot prove (status
        ``"approximate"``), as in :func:`banded`.
    refine_k, certify
        Refined: the k refined at full resolution (2..refine_k, default 50), and whether
        the banded DP certifies larger k (default False), as in :func:`refined`.
    progress : callable(done, total), optional
        Progress hook of the long-take methods (windows, table chunks, DP levels, refined
        k).
    objective : {"max", "sum"}
        ``"max"`` (default): minimise the largest interval error. ``"sum"``: minimise the
        sum of the interval errors (the additive objective of :func:`salient_poses`).
    interval : {"max", "mean"}
        An interval's error: the largest (default) or the mean of its in-between frames'
        errors (position parts with ``error="interp"``). Anything but ``objective="max",
        interval="max"`` runs the exact DP on the full error table (N^2 memory), so it needs
        the exact method.

    Returns
    -------
    Analysis
        ``.table``, ``.selections``, ``.diagram``, ``.frames``, ``.keyposes(n)``,
        ``.method``, ``.parameters`` and ``.status(k)``.

    Warns
    -----
    UserWarning
        A take of fewer than 3 frames, or one whose every C_k is 0 (a still take, a steady
        drift, weights of 0): no frame is more salient than another. A ``method`` named (not
        ``"auto"``) with a ``window``, ``threshold``, ``band`` or ``uncertified`` other than
        the default that it does not use: it is ignored.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 4 * np.pi, 200)
    >>> res = keyposes.analyze(np.column_stack([t, np.sin(t)]), sigma=2)
    >>> res.keyposes(3).tolist()
    [25, 75, 125]
    >>> res.keyframes(4).tolist()
    [0, 25, 50, 199]
    """
    prepared = prepare(positions, spheres, weights, error, time_weight)
    n = prepared.n_frames
    chosen = resolve(method, n, prepared.error)
    if method != "auto":  # (with auto, the long-take settings are for when a take is long)
        changed = {name: value for name, value, default in (
            ("window", window, WINDOW), ("threshold", threshold, THRESHOLD),
            ("band", band, BAND), ("uncertified", uncertified, False),
            ("refine_k", refine_k, None), ("certify", certify, None)) if value != default}
        for name, users in unused_settings(chosen, **changed):
            warnings.warn(f"method={method!r} does not use {name}= (a setting of the "
                          f"{' and '.join(users)} methods); it is ignored", UserWarning,
                          stacklevel=2)
    given = {"window": check_window(window), "threshold": check_threshold(threshold),
             "band": check_band(band), "progress": check_progress(progress),
             "sigma": sigma, "uncertified": uncertified, "k_max": k_max, "fixed": fixed,
             "refine_k": refine_k, "certify": certify}
    frames = getattr(positions, "frames", None)
    if frames is None or isinstance(positions, np.ndarray):
        frames = np.arange(n, dtype=np.int64)
    else:
        frames = check_frame_numbers(frames, n, "the curve's frames")
    if n < 3:
        warnings.warn(f"the take has {n} frames: no frame lies between two others, so every "
                      "error is 0 and there are no key poses", UserWarning, stacklevel=2)
    objective = check_choice(objective, "objective", OBJECTIVES)
    interval = check_choice(interval, "interval", INTERVALS)
    if objective == "max" and interval == "max":
        entry = REGISTRY[chosen]
        sel, E = entry.run(prepared, **{name: given[name] for name in entry.params})
    else:
        E = _table(prepared, interval, chosen, objective)
        sel = salient_poses(E, k_max=k_max, fixed=fixed, objective=objective)
    still = n >= 3 and prepared.negligible(float(np.max(sel.errors[sel.ks])))
    if still:
        warnings.warn(STILL, UserWarning, stacklevel=2)
    if sel.origin is None:  # the gain weighting (now or later) reads merged intervals here
        sel.origin = E if E is not None else prepared
    diag = saliency_diagram(sel, sigma=sigma, k_range=k_range, weighting=weighting)
    return Analysis(E, sel, diag, frames, sel.method, still)


def _table(prepared, interval: str, method: str, objective: str) -> np.ndarray:
    """The full error table for objective/interval other than max/max (exact method only):
    the largest in-between error (``prepared.table()``) or the mean (position parts)."""
    if method != "exact":
        raise ValueError(f"objective={objective!r}, interval={interval!r} run the exact DP on "
                         f"the full table; the take resolves to method={method!r} (too long "
                         f"for it): analyze a shorter take, or windows with analyze_many")
    if interval == "max":
        return prepared.table()
    if prepared.error != "interp" or (prepared.P.shape[0] and (prepared.wr > 0).any()):
        raise ValueError("interval='mean' works on position parts with error='interp' only "
                         f"(no sphere parts, no line or cubic error), got error="
                         f"{prepared.error!r}")
    n = prepared.n_frames
    X = np.ascontiguousarray(prepared.X)
    E = X @ X.T
    interp_lower(X, E, n, prepared.scale * prepared.wp, FRAME_MEAN)
    out = np.zeros((n, n))
    low = np.tril_indices(n, -2)
    out[low[1], low[0]] = E[low]
    return out
