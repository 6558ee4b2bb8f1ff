"""Gain weighting: how much each keyframe of an optimal set buys (docs/definitions.md).

For the optimal k-set ``s_0 = 0 < s_1 < ... < s_{k-1} = N - 1``, the gain of an inner
keyframe ``s_q`` is what the set would lose if it were dropped and its two intervals merged::

    g_q = max(0, E[s_{q-1}, s_{q+1}] - max(E[s_{q-1}, s_q], E[s_q, s_{q+1}]))

The ends (in every set by definition, so never dropped) have gain 0. A gain at most
``GAIN_RTOL`` times E[0, N - 1] (the take's largest error: its 2-set) counts as 0, so
rounding noise on a straight stretch buys nothing. Each k-set's weights are its gains over
their sum; a set whose gains are all 0 (k = 2, or every merge free) is weighed uniformly,
1/k on each of its frames, so every k still carries total weight 1.

Only the entries E[prev, next] and E[prev, f], E[f, next] of the optimal sets are needed;
without a table they are computed directly from the curve, O(N (D + S)) per k.
"""

from __future__ import annotations

import numpy as np

from keyposes._defaults import GAIN_RTOL
from keyposes._prepared import prepare
from keyposes._validation import as_int, check_type
from keyposes.selection import Selections

__all__ = ["keyframe_gains"]

#: What a ``selections`` argument is (for the TypeError of another object).
SELECTIONS = "Selections (from salient_poses, a long-take method or analyze(...).selections)"

# Frames of optimal sets gathered per batch (bounds the memory of the gain pass).
BATCH_FRAMES = 1 << 20


class IntervalSource:
    """E[a, b] for arrays of interval ends: read from a table or computed from the curve."""

    def __init__(self, n_frames: int, table=None, curve=None):
        if table is not None and curve is not None:
            raise ValueError("give either table or curve for the gain weighting, not both")
        if table is None and curve is None:
            raise ValueError("weighting='gain' needs E at merged intervals, and these "
                             "selections do not say where their errors came from (a "
                             "method's run made them, not salient_poses or analyze): pass "
                             "table= (the error table) or curve= (the curve they came from)")
        self._table = None
        self._parts = None
        if table is not None:
            arr = np.asarray(table)
            if arr.dtype.kind not in "iuf":
                raise TypeError(f"table must be a real error table, got dtype {arr.dtype}")
            if arr.shape != (n_frames, n_frames):
                raise ValueError(f"table must be the ({n_frames}, {n_frames}) error table of "
                                 f"the selections, got shape {arr.shape}")
            self._table = np.asarray(arr, dtype=np.float64)
        else:
            parts = prepare(curve)
            if parts.n_frames != n_frames:
                raise ValueError(f"curve must have the selections' {n_frames} frames, got "
                                 f"{parts.n_frames}")
            self._parts = parts

    def __call__(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if self._table is not None:
            out = self._table[a, b]
            bad = ~((out >= 0.0) & (out < np.inf))
            if bad.any():
                q = int(np.argmax(bad))
                raise ValueError(f"table must be finite and non-negative above the diagonal; "
                                 f"table[{a[q]}, {b[q]}] is {out[q]}")
            return out
        return interval_errors(self._parts, a, b)


def interval_errors(parts, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """E[a[q], b[q]] for prepared curve parts, computed directly (no table), float64, by
    the curve's value function (:meth:`~keyposes._prepared.PreparedCurve.intervals`)."""
    return parts.intervals(a, b)


def _set_gains(source: IntervalSource, frames: np.ndarray, starts: np.ndarray,
               floor: float) -> np.ndarray:
    """Gains of the frames of several sets, concatenated (set q is frames[starts[q]:
    starts[q + 1]], each sorted with both ends)."""
    n = frames.shape[0]
    inner = np.ones(n, dtype=bool)
    inner[starts[:-1]] = False
    inner[starts[1:] - 1] = False
    q = np.flatnonzero(inner)
    gains = np.zeros(n)
    if q.size == 0:
        return gains
    prev, nxt = frames[q - 1], frames[q + 1]
    # each set's intervals once: interval (frames[p], frames[p + 1]) for p not a set's last
    p = np.flatnonzero(np.diff(np.append(frames, -1)) > 0)
    interval = np.zeros(n)
    interval[p] = source(frames[p], frames[p + 1])
    merged = source(prev, nxt)
    g = merged - np.maximum(interval[q - 1], interval[q])
    g[g <= floor] = 0.0
    gains[q] = g
    return gains


def gain_frame_weights(selections, ks: np.ndarray, source: IntervalSource) -> np.ndarray:
    """sum over k in ks of the gain weights of S*(k) (each k-set sums to 1), per frame."""
    n = selections.n_frames
    floor = GAIN_RTOL * float(source(np.array([0]), np.array([n - 1]))[0])
    h = np.zeros(n)
    ks = np.asarray(ks, dtype=np.int64)
    lo = 0
    while lo < ks.size:  # batches of sets whose frames fit BATCH_FRAMES
        hi = lo + max(1, int(np.searchsorted(np.cumsum(ks[lo:]), BATCH_FRAMES)))
        sets = [selections.keyframes(int(k)) for k in ks[lo:hi]]
        frames = np.concatenate(sets)
        starts = np.concatenate([[0], np.cumsum([s.size for s in sets])])
        gains = _set_gains(source, frames, starts, floor)
        totals = np.add.reduceat(gains, starts[:-1])
        sizes = np.diff(starts)
        flat = totals == 0.0  # no gain anywhere: uniform 1/k
        # divide (not multiply by 1 / total, which overflows for a subnormal total)
        w = gains / np.repeat(np.where(flat, 1.0, totals), sizes)
        w += np.repeat(np.where(flat, 1.0 / sizes, 0.0), sizes)
        h += np.bincount(frames, weights=w, minlength=n)
        lo = hi
    return h


def keyframe_gains(selections, k: int, *, table=None, curve=None) -> np.ndarray:
    """What each keyframe of the optimal k-set buys: the rise of the largest error of its two
    intervals when it is dropped and they are merged.

    Parameters
    ----------
    selections : Selections
        From :func:`salient_poses` or a long-take method.
    k : int
        The set, ``selections.keyframes(k)``.
    table : array_like of shape (N, N), optional
        The error table the selections came from.
    curve : Curve or array_like, optional
        Or the curve (as :func:`error_table` takes it): the entries are computed directly.

    Returns
    -------
    ndarray of float64, shape (k,)
        ``g_q = max(0, E[s_{q-1}, s_{q+1}] - max(E[s_{q-1}, s_q], E[s_q, s_{q+1}]))`` for
        each frame ``s_q`` of the set, in the table's units; 0 at both ends and where the
        gain is at most ``GAIN_RTOL`` E[0, N - 1].

    Raises
    ------
    TypeError
        `selections` that are not Selections (an Analysis: pass its ``.selections``).
    ValueError
        Neither or both of table and curve, or one whose frames differ from the selections'.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> X = np.array([[0, 0], [1, 0], [2, 3], [3, 0], [4, 0]], dtype=float)
    >>> sel = keyposes.salient_poses(keyposes.error_table(X))
    >>> sel.keyframes(3).tolist()
    [0, 2, 4]
    >>> np.round(keyposes.keyframe_gains(sel, 3, curve=X), 12).tolist()  # largest error 1.5 -> 3
    [0.0, 1.5, 0.0]
    """
    check_type(selections, Selections, "selections", SELECTIONS, part="selections")
    frames = selections.keyframes(as_int(k, "k"))
    source = IntervalSource(selections.n_frames, table, curve)
    n = selections.n_frames
    floor = GAIN_RTOL * float(source(np.array([0]), np.array([n - 1]))[0])
    return _set_gains(source, frames, np.array([0, frames.size]), floor)
