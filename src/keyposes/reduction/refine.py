"""Keys moved to where the reduction itself plays best: a corridor DP on its own error.

The keys :func:`keyposes.reduce` is given are usually chosen by an error on joint positions
(``analyze(..., error="cubic")``: a cubic through each interval's joint positions), but the
reduction plays something else: each joint's local rotation as a normalised quaternion cubic
(or Euler cubics), the root's position as a cubic, through forward kinematics. With broken
tangents each interval's curves depend on its two keys only, so the reduced motion's error on
the frames strictly between keys a < b is a function ``e(a, b)`` of the interval alone
(:func:`keyposes._kernels.playback.interval_errors`), its max error is the largest ``e`` over
its intervals (the keys themselves are played exactly, up to rounding) and its summed error
the sum of the intervals' sums.

:func:`refine_rows` (``keyposes.reduce(..., refine=W)``) therefore runs the minimax DP over key
sets restricted to a *corridor*: key i may move to any frame within ``window`` frames of where
it is (first and last key fixed, keys strictly increasing), with ``e`` computed for every
interval the corridor allows (about K (2 window + 1)^2 of them). That is exact within the
corridor, and the current keys are one of its sets, so the result is never worse than them; the
corridor is re-centred on the new keys and the DP repeated while the max error strictly drops.
Then, with the max held at that value C*, the same corridor DP with the additive objective (the
sum of the intervals' summed errors, only intervals with ``e <= C*`` allowed) lowers the mean
error, again repeated while it strictly drops. Ties go to the smallest predecessor frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from keyposes._kernels.playback import interval_errors
from keyposes._tasks import n_threads, run_tasks
from keyposes.animation import CHANNELS
from keyposes.reduction.rotations import filtered_channels, quaternion_joints

__all__ = ["Playback", "Refinement", "fewest_within", "refine_rows"]

#: Rounds of each phase at most (each round strictly improves; this only bounds the work).
MAX_ROUNDS = 100
#: Intervals per thread at least (fewer run in the calling thread).
PER_TASK = 2000


@dataclass(frozen=True)
class Refinement:
    """What :func:`refine_rows` did: the keys (rows), the max error before and after, the summed
    error before and after, and the rounds of each phase."""

    keys: np.ndarray
    seed_max: float
    max_error: float
    seed_sum: float
    sum_error: float
    rounds: tuple[int, int]


class Playback:
    """The interval errors of one reduction setting, memoised: ``errors(a, b)`` for arrays of
    rows (a < b) gives (emax, esum) arrays."""

    def __init__(self, animation, values: np.ndarray, quats, original: np.ndarray):
        cols, kept, pcol, qcol, estart, ecol, eaxis = _layout(animation, quats)
        dense = [values[:, cols]] + [quats[i][3] for i in kept]
        self.Y = np.ascontiguousarray(np.concatenate(dense, axis=1))
        self.args = (pcol, qcol, estart, ecol, eaxis,
                     np.asarray(animation.parents, dtype=np.int64),
                     np.ascontiguousarray(animation.offsets, dtype=np.float64),
                     np.ascontiguousarray(original, dtype=np.float64))
        self.memo: dict[int, tuple[float, float]] = {}
        self.m = values.shape[0]

    @classmethod
    def of(cls, animation, first: int, last: int, rotations: str = "quaternion") -> Playback:
        """The playback of `animation`'s frames `first..last` as :func:`keyposes.reduce`
        fits them (rows 0 .. last - first)."""
        values = filtered_channels(animation, animation.motion[first:last + 1])
        quats = quaternion_joints(animation, values) if rotations == "quaternion" else []
        return cls(animation, values, quats, animation.positions[first:last + 1])

    def errors(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = a * self.m + b
        new = np.unique(key[[k not in self.memo for k in key.tolist()]]) if key.size else key
        if new.size:
            emax, esum = np.empty(new.size), np.empty(new.size)
            a_rows, b_rows = new // self.m, new % self.m
            # the intervals split in contiguous runs, one per thread (each writes its own)
            cuts = np.linspace(0, new.size, min(n_threads(), 1 + new.size // PER_TASK) + 1)
            cuts = cuts.astype(np.int64)
            run_tasks(interval_errors, [(self.Y, *self.args, a_rows[c0:c1], b_rows[c0:c1],
                                         emax[c0:c1], esum[c0:c1])
                                        for c0, c1 in zip(cuts[:-1], cuts[1:], strict=True)])
            self.memo.update(zip(new.tolist(), zip(emax.tolist(), esum.tolist(), strict=True),
                                 strict=True))
        got = [self.memo[k] for k in key.tolist()]
        return (np.array([g[0] for g in got], dtype=np.float64),
                np.array([g[1] for g in got], dtype=np.float64))

    def path(self, keys: np.ndarray) -> tuple[float, float]:
        """(max, sum) of the intervals between consecutive keys, the sum added in order."""
        emax, esum = self.errors(keys[:-1], keys[1:])
        total = 0.0
        for s in esum.tolist():
            total += s
        return float(emax.max()) if emax.size else 0.0, total


def _layout(animation, quats):
    """The kernel's column layout: the file columns it fits (position channels, Euler joints'
    rotation channels), then four columns per quaternion joint. A joint without child joints
    keeps the identity: its rotation moves no joint position (only end sites, which are not
    measured), so its channels are not fitted."""
    n_j = len(animation.channels)
    parents = np.asarray(animation.parents)
    leaf = np.ones(n_j, dtype=bool)
    leaf[parents[parents >= 0]] = False
    quat_joints = {j: i for i, (j, _c, _a, _q) in enumerate(quats)}
    pcol = np.full((n_j, 3), -1, dtype=np.int64)
    qcol = np.full(n_j, -1, dtype=np.int64)
    estart = np.zeros(n_j + 1, dtype=np.int64)
    ecol, eaxis, cols = [], [], []
    col = 0
    for j, chans in enumerate(animation.channels):
        for c in chans:
            kind, axis = CHANNELS[c.lower()]
            if kind == "pos":
                pcol[j, axis] = len(cols)
                cols.append(col)
            elif j not in quat_joints and not leaf[j]:
                ecol.append(len(cols))
                eaxis.append(axis)
                cols.append(col)
            col += 1
        estart[j + 1] = len(ecol)
    kept = [i for i, (j, _c, _a, _q) in enumerate(quats) if not leaf[j]]
    for slot, i in enumerate(kept):
        qcol[quats[i][0]] = len(cols) + 4 * slot
    return (np.array(cols, dtype=np.int64), kept, pcol, qcol, estart,
            np.array(ecol, dtype=np.int64), np.array(eaxis, dtype=np.int64))


def corridor(keys: np.ndarray, window: int, m: int) -> list[np.ndarray]:
    """Candidate rows of each key: within `window` of it, inside (0, m - 1); the first and
    last key fixed."""
    out = [keys[:1].copy()]
    for f in keys[1:-1].tolist():
        out.append(np.arange(max(f - window, 1), min(f + window, m - 2) + 1, dtype=np.int64))
    out.append(keys[-1:].copy())
    return out


def corridor_dp(play: Playback, cands: list[np.ndarray], objective: str,
                cap: float = np.inf) -> tuple[np.ndarray, float]:
    """The best key set with key i in ``cands[i]`` (strictly increasing): the smallest max of
    the interval errors (``objective="max"``), or the smallest sum of the intervals' summed
    errors among intervals with error <= cap (``"sum"``). Ties: the smallest predecessor."""
    value = np.zeros(1)
    back = []
    for i in range(1, len(cands)):
        lo, hi = cands[i - 1], cands[i]
        a = np.repeat(lo, hi.size)
        b = np.tile(hi, lo.size)
        ok = a < b
        emax = np.full(a.size, np.inf)
        esum = np.full(a.size, np.inf)
        if ok.any():
            emax[ok], esum[ok] = play.errors(a[ok], b[ok])
        emax = emax.reshape(lo.size, hi.size)
        esum = esum.reshape(lo.size, hi.size)
        if objective == "max":
            cost = np.maximum(value[:, None], emax)
        else:
            cost = np.where(emax <= cap, value[:, None] + esum, np.inf)
        best = np.argmin(cost, axis=0)  # first minimum: the smallest predecessor
        back.append(best)
        value = cost[best, np.arange(hi.size)]
    keys = np.empty(len(cands), dtype=np.int64)
    at = 0
    keys[-1] = cands[-1][0]
    for i in range(len(cands) - 1, 0, -1):
        at = back[i - 1][at]
        keys[i - 1] = cands[i - 1][at]
    return keys, float(value[0])


def refine_rows(play: Playback, keys: np.ndarray, window: int, mean: bool = True,
                rounds: int = MAX_ROUNDS) -> Refinement:
    """Corridor DP rounds on the max error, then (`mean`) on the summed error under the max
    (see the module), at most `rounds` rounds each. `keys` are rows, first and last fixed."""
    keys = np.asarray(keys, dtype=np.int64)
    seed_max, seed_sum = play.path(keys)
    best, best_sum = seed_max, seed_sum
    limit, rounds = rounds, [0, 0]
    if window > 0 and keys.size > 2:
        for _ in range(limit):
            cands = corridor(keys, window, play.m)
            _, value = corridor_dp(play, cands, "max")
            if not value < best:
                break
            # of the sets with that max in this corridor, the smallest summed error
            keys, _ = corridor_dp(play, cands, "sum", cap=value)
            best, best_sum = play.path(keys)
            rounds[0] += 1
        for _ in range(limit if mean else 0):
            new, _ = corridor_dp(play, corridor(keys, window, play.m), "sum", cap=best)
            new_max, new_sum = play.path(new)
            if not new_sum < best_sum:
                break
            keys, best_sum, rounds[1] = new, new_sum, rounds[1] + 1
            best = new_max
    return Refinement(keys, seed_max, best, seed_sum, best_sum, tuple(rounds))


def fewest_within(play: Playback, keysets, ks, tol: float, window: int) -> int | None:
    """A small k of the increasing `ks` whose keys ``keysets(k)`` (rows of `play`, the same
    first and last row for every k), refined on the max (:func:`refine_rows`), play within
    `tol`: a bisection between the smallest and the largest k (the refined max need not fall
    with k, so this is a k within `tol`, not always the fewest). Each k is scored by one
    round of the corridor DP on the max: the full refinement starts with that round and only
    lowers the max after it, so the k found plays within `tol` refined. None when the
    largest k's one round misses `tol`."""
    ks = [int(k) for k in ks]

    def within(k):
        play.memo.clear()  # each k its own intervals: bound the memo
        return refine_rows(play, keysets(k), window, mean=False, rounds=1).max_error <= tol

    if not ks or not within(ks[-1]):
        return None
    lo, hi = 0, len(ks) - 1  # ks[hi] is within tol
    if within(ks[lo]):
        return ks[lo]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if within(ks[mid]):
            hi = mid
        else:
            lo = mid
    return ks[hi]
