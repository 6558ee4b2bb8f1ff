"""Comparing diagrams and takes: earth mover's distance and a monotone matching of key poses.

Definitions in docs/paper.md §2. A diagram is a weight distribution over its frames' times;
two diagrams are compared on a common time axis:

* ``"frames"``: frame f at f (both diagrams must have the same length);
* ``"normalized"``: frame f of an N-frame take at f / (N - 1), so takes of different length
  both run from 0 to 1;
* ``"seconds"``: frame f at f times the take's frame time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from keyposes._defaults import DIAGRAM_AXES as AXES
from keyposes._defaults import MATCH_N, MATCH_OFFSET_FRACTION, TAKES_AXIS
from keyposes._validation import as_float_array, as_int, as_real

__all__ = ["KeyposeMatch", "diagram_distance", "match_keyposes", "nearest_takes"]



def _weights_and_frames(x, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(weights, frame numbers) of a SaliencyDiagram, an Analysis or a 1-D weight array."""
    frames = None
    if hasattr(x, "diagram") and hasattr(x, "frames"):  # an Analysis
        frames = np.asarray(x.frames, dtype=np.float64)
        x = x.diagram
    if hasattr(x, "values") and hasattr(x, "raw"):  # a SaliencyDiagram
        x = x.values
    w = as_float_array(x, name, 1, shape_hint="of per-frame weights (N,)")
    if w.shape[0] < 2:
        raise ValueError(f"{name} needs at least 2 frames, got {w.shape[0]}")
    if (w < 0).any():
        raise ValueError(f"{name} must be non-negative weights; found {w.min():g} at frame "
                         f"{int(np.argmin(w))}")
    total = w.sum()
    if not total > 0:
        raise ValueError(f"{name} has no weight (all zeros): an empty diagram has no "
                         "distance")
    if frames is None:
        frames = np.arange(w.shape[0], dtype=np.float64)
    return w / total, frames


def _frame_times(frame_time, name: str = "frame_time") -> tuple[float, float]:
    if frame_time is None:
        raise ValueError("axis='seconds' needs frame_time= (seconds per frame, one number or "
                         "one per take, e.g. anim.frame_time)")
    pair = frame_time if isinstance(frame_time, tuple | list) else (frame_time, frame_time)
    if len(pair) != 2:
        raise ValueError(f"{name} must be one number or a pair (one per take), got "
                         f"{len(pair)} values")
    out = []
    for v in pair:
        v = as_real(v, name)
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number of seconds > 0, got {v}")
        out.append(v)
    return out[0], out[1]


def _axes(fa: np.ndarray, fb: np.ndarray, axis: str, frame_time) -> tuple[np.ndarray, ...]:
    """The two diagrams' frame positions on the common axis."""
    if axis not in AXES:
        raise ValueError(f"axis must be one of {AXES}, got {axis!r}")
    if axis == "frames":
        if fa.shape != fb.shape:
            raise ValueError(f"a and b have {fa.size} and {fb.size} frames: on axis='frames' "
                             "they need the same length; pass axis='normalized' (time as a "
                             "fraction of each take) or axis='seconds' with frame_time=")
        return fa, fb
    if axis == "normalized":
        return ((fa - fa[0]) / (fa[-1] - fa[0]), (fb - fb[0]) / (fb[-1] - fb[0]))
    ta, tb = _frame_times(frame_time)
    return fa * ta, fb * tb


def wasserstein_1d(xa: np.ndarray, wa: np.ndarray, xb: np.ndarray, wb: np.ndarray) -> float:
    """W1 between weights ``wa`` at sorted ``xa`` and ``wb`` at sorted ``xb`` (each summing
    to 1): the integral of |F_a - F_b| over the merged support, exact up to rounding."""
    x = np.concatenate([xa, xb])
    order = np.argsort(x, kind="stable")
    d = np.concatenate([wa, -wb])[order]
    cdf = np.cumsum(d)[:-1]  # F_a - F_b on each gap between consecutive support points
    return float(np.abs(cdf) @ np.diff(x[order]))


def diagram_distance(a, b, *, axis: str = "frames", frame_time=None) -> float:
    """Earth mover's (1-D Wasserstein) distance between two saliency diagrams.

    Each diagram is a distribution of weight over time; the distance is the least mean
    shift of time that turns one into the other, ``integral |F_a(t) - F_b(t)| dt`` with F
    the cumulative weights, computed exactly by cumulative sums over the merged frames.
    Unlike a Euclidean distance it stays meaningful when the spikes do not overlap.

    Parameters
    ----------
    a, b : SaliencyDiagram, Analysis or array_like of shape (N,)
        Diagrams (their blurred ``values``; pass ``diag.raw`` for the unblurred), results of
        :func:`analyze` (their diagram, on their ``frames``), or non-negative weights per
        frame; normalised to sum 1.
    axis : {"frames", "normalized", "seconds"}
        The common time axis: frame numbers (same length only; the default), time as a
        fraction of each take (0 to 1), or seconds.
    frame_time : float or pair of float, optional
        Seconds per frame (one for both, or one per take), for ``axis="seconds"``.

    Returns
    -------
    float
        In frames, fractions of the take, or seconds.

    Raises
    ------
    ValueError
        Diagrams of different lengths on ``axis="frames"``, an empty or all-zero diagram,
        negative or non-finite weights, an unknown axis, ``"seconds"`` without frame_time.

    Examples
    --------
    >>> import keyposes
    >>> keyposes.diagram_distance([1, 0, 0, 0], [0, 0, 1, 0])     # 2 frames apart
    2.0
    >>> keyposes.diagram_distance([0, 1, 0], [0, 0, 0, 1, 0, 0, 0], axis="normalized")
    0.0
    >>> keyposes.diagram_distance([1, 0], [0, 0, 1], axis="seconds", frame_time=(0.5, 0.25))
    0.5
    """
    wa, fa = _weights_and_frames(a, "a")
    wb, fb = _weights_and_frames(b, "b")
    xa, xb = _axes(fa, fb, axis, frame_time)
    return wasserstein_1d(xa, wa, xb, wb)


@dataclass(frozen=True)
class KeyposeMatch:
    """An optimal monotone matching of two takes' key poses (see :func:`match_keyposes`).

    Attributes
    ----------
    pairs : ndarray of int64, shape (M, 2)
        Matched (frame of a, frame of b), in time order (row indices of each diagram).
    offsets : ndarray of float64, shape (M,)
        Time of b's pose minus time of a's, on the matching's axis.
    unmatched_a, unmatched_b : ndarray of int64
        Key poses of each take left without a partner, in time order.
    cost : float
        Sum of |offsets| plus ``max_offset / 2`` per unmatched key pose (the minimum).
    axis : str
    max_offset : float
    """

    pairs: np.ndarray
    offsets: np.ndarray
    unmatched_a: np.ndarray
    unmatched_b: np.ndarray
    cost: float
    axis: str
    max_offset: float


def monotone_matching(ta: np.ndarray, tb: np.ndarray, max_offset: float,
                      gap: float | None = None):
    """Monotone one-to-one matching of sorted times minimising sum |ta_i - tb_j| + gap per
    unmatched point (default ``max_offset / 2``); pairs farther apart than max_offset are
    not allowed. Returns (pairs as (i, j) index tuples, cost). O(n_a n_b).

    Ties: a step that leaves a's point unmatched wins over one that leaves b's, and both
    over a match (so equal-cost alternatives resolve the same way every time)."""
    na, nb = ta.size, tb.size
    gap = 0.5 * max_offset if gap is None else gap
    D = np.zeros((na + 1, nb + 1))
    D[:, 0] = gap * np.arange(na + 1)
    D[0, :] = gap * np.arange(nb + 1)
    move = np.zeros((na + 1, nb + 1), dtype=np.int8)  # 0 skip a, 1 skip b, 2 match
    move[0, 1:] = 1
    for i in range(1, na + 1):
        for j in range(1, nb + 1):
            best, how = D[i - 1, j] + gap, 0
            if D[i, j - 1] + gap < best:
                best, how = D[i, j - 1] + gap, 1
            d = abs(ta[i - 1] - tb[j - 1])
            if d <= max_offset and D[i - 1, j - 1] + d < best:
                best, how = D[i - 1, j - 1] + d, 2
            D[i, j] = best
            move[i, j] = how
    pairs = []
    i, j = na, nb
    while i > 0 or j > 0:
        how = move[i, j]
        if how == 2:
            pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif how == 0:
            i -= 1
        else:
            j -= 1
    return pairs[::-1], float(D[na, nb])


def match_keyposes(a, b, *, n: int | None = MATCH_N, axis: str = TAKES_AXIS,
                   frame_time=None, max_offset: float | None = None) -> KeyposeMatch:
    """Which key pose of one take corresponds to which of another: an optimal monotone
    matching of their spikes in time.

    The n most salient spikes of each diagram are put in time order; the matching pairs
    them one-to-one without crossing (a pose earlier in a matches one earlier in b) and
    minimises the sum of the pairs' time offsets plus ``max_offset / 2`` for each spike
    left unmatched, by dynamic programming (O(n^2)). Pairs farther apart than
    ``max_offset`` are never made, and a pair within it never costs more than leaving
    both spikes out.

    Parameters
    ----------
    a, b : SaliencyDiagram or Analysis
        The two takes' diagrams (an Analysis also gives its frames).
    n : int or None
        Key poses per take (the most salient); None: every spike. Default 10.
    axis : {"normalized", "seconds", "frames"}
        The common time axis, as in :func:`diagram_distance` (default: fraction of the take).
    frame_time : float or pair of float, optional
        For ``axis="seconds"``.
    max_offset : float, optional
        Largest offset of a matched pair, in the axis' units. Default a tenth of the longer
        take's span on the axis.

    Returns
    -------
    KeyposeMatch
        ``.pairs`` (frames of a and b), ``.offsets``, ``.unmatched_a``, ``.unmatched_b``.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 4 * np.pi, 200)
    >>> a = keyposes.analyze(np.column_stack([t, np.sin(t)])).diagram
    >>> b = keyposes.analyze(np.column_stack([t[:150], np.sin(t[:150] + 0.2)])).diagram
    >>> m = keyposes.match_keyposes(a, b, n=4, axis="frames", max_offset=10)
    >>> m.pairs.tolist()                       # b leads a by about 3 frames
    [[25, 22], [75, 71], [125, 122]]
    >>> m.unmatched_a.tolist()
    [174]
    """
    for x, name in ((a, "a"), (b, "b")):
        if not hasattr(x, "keyposes"):
            raise TypeError(f"{name} must be a SaliencyDiagram or an Analysis (it has "
                            f"key poses), got {type(x).__name__}")
    diag_a = getattr(a, "diagram", a)
    diag_b = getattr(b, "diagram", b)
    _, fa = _weights_and_frames(a, "a")
    _, fb = _weights_and_frames(b, "b")
    if axis == "frames":  # unlike a distance, a matching on frames needs no equal length
        xa, xb = fa, fb
    else:
        xa, xb = _axes(fa, fb, axis, frame_time)
    ka = np.sort(diag_a.keyposes(n))
    kb = np.sort(diag_b.keyposes(n))
    if max_offset is None:
        max_offset = MATCH_OFFSET_FRACTION * max(xa[-1] - xa[0], xb[-1] - xb[0])
    else:
        max_offset = as_real(max_offset, "max_offset")
        if not (np.isfinite(max_offset) and max_offset >= 0):
            raise ValueError(f"max_offset must be a finite number >= 0, got {max_offset}")
    ta, tb = xa[ka], xb[kb]
    pairs, cost = monotone_matching(ta, tb, max_offset)
    ia = np.array([p[0] for p in pairs], dtype=np.int64)
    ib = np.array([p[1] for p in pairs], dtype=np.int64)
    return KeyposeMatch(
        pairs=np.column_stack([ka[ia], kb[ib]]).astype(np.int64).reshape(-1, 2),
        offsets=tb[ib] - ta[ia],
        unmatched_a=np.delete(ka, ia).astype(np.int64),
        unmatched_b=np.delete(kb, ib).astype(np.int64),
        cost=cost,
        axis=axis,
        max_offset=float(max_offset),
    )


def nearest_takes(results, take, *, n: int = 5, axis: str = TAKES_AXIS
                  ) -> list[tuple[str, float]]:
    """The takes of a batch store whose diagrams are nearest to one take's.

    Parameters
    ----------
    results : mapping of path to result
        :func:`load_batch`'s results (or any mapping of names to results with ``diagram``
        and ``frames``, e.g. Analysis objects; ``axis="seconds"`` also needs ``frame_time``,
        which Analysis objects lack).
    take : str
        A key of ``results`` (for a store: the take's path; a unique file name or path
        ending also works).
    n : int
        How many, nearest first.
    axis : {"normalized", "seconds"}
        Time as a fraction of each take, or seconds (each take's own frame time).

    Returns
    -------
    list of (str, float)
        (take, :func:`diagram_distance`) pairs, nearest first, without ``take`` itself.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 4 * np.pi, 120)
    >>> res = {name: keyposes.analyze(np.column_stack([t, np.sin(t + s)]))
    ...        for name, s in (("a", 0.0), ("b", 0.1), ("c", 1.5))}
    >>> [name for name, _ in keyposes.nearest_takes(res, "a", n=2)]
    ['b', 'c']
    """
    n = as_int(n, "n")
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if axis not in ("normalized", "seconds"):
        raise ValueError(f"axis must be 'normalized' or 'seconds' (takes differ in length), "
                         f"got {axis!r}")
    keys = list(results)
    if not isinstance(take, str | bytes) and not any(take is k for k in keys):
        raise TypeError(f"take must be a key of results (a take's path or name), got "
                        f"{type(take).__name__}")
    if not keys:
        raise ValueError(f"results must hold takes, got none (no take {take!r} to compare)")
    if take not in results:
        hits = [k for k in keys if str(k).endswith(str(take))]
        if len(hits) != 1:
            what = "matches several takes" if hits else "is not a take of the results"
            raise ValueError(f"take {take!r} {what}; the takes are "
                             f"{', '.join(map(str, keys[:8]))}{', ...' if len(keys) > 8 else ''}")
        take = hits[0]
    ref = results[take]
    if axis == "seconds":  # no frame time: the seconds would silently be frames
        lacking = [k for k in keys if getattr(results[k], "frame_time", None) is None]
        if lacking:
            raise ValueError(f"axis='seconds' needs each result's frame_time (load_batch's "
                             f"results have it), but {lacking[0]!r} "
                             f"({type(results[lacking[0]]).__name__}) has none; use "
                             "axis='normalized' or diagram_distance(..., frame_time=...)")
    out = []
    for k in keys:
        if k == take:
            continue
        other = results[k]
        ft = None
        if axis == "seconds":
            ft = (float(ref.frame_time), float(other.frame_time))
        out.append((k, diagram_distance(ref, other, axis=axis, frame_time=ft)))
    out.sort(key=lambda kv: (kv[1], str(kv[0])))
    return out[:n]
