"""Salient Poses: the k keyframes that minimise the largest interval error, for every k."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from keyposes._defaults import OBJECTIVES
from keyposes._kernels.dp import (
    accumulate,
    allocation_weights,
    backtrack,
    minimax_dp,
    minmax_convolve,
    pack_columns,
)
from keyposes._validation import (
    as_int,
    check_choice,
    check_computed_ks,
    check_pins,
    check_tolerance,
)

__all__ = ["Selections", "salient_poses"]


@dataclass(frozen=True)
class Segment:
    """The all-k DP of frames ``start..stop`` (inclusive): C by k and back-pointers."""

    start: int
    stop: int
    errors: np.ndarray  # (m_max + 1,) C_m, NaN for m < 2
    offsets: np.ndarray  # (m_max + 1, n) uint16/uint32 back-pointer offsets
    iterations: int  # inner DP iterations (for benchmarks)
    additive: bool = False  # the objective: the sum of interval errors, not the largest

    @property
    def n(self) -> int:
        return self.stop - self.start + 1

    @property
    def m_max(self) -> int:
        return self.errors.shape[0] - 1


def segment_dp(E: np.ndarray, start: int, stop: int, m_max: int, prune: bool,
               additive: bool = False) -> Segment:
    """Run the DP on the sub-table of frames start..stop for 2..m_max keyframes (the sum of
    interval errors with ``additive``, else the largest)."""
    n = stop - start + 1
    T, valid = pack_columns(E, start, n)
    off = np.zeros((m_max + 1, n), dtype=np.uint16 if n < 65536 else np.uint32)
    C, iters = minimax_dp(T, valid, n, m_max, prune, off, additive)
    return Segment(start, stop, C, off, int(iters), additive)


class Selections:
    """Optimal keyframe sets for every computed number of keyframes k.

    Made by :func:`salient_poses`; answers any k without recomputation.

    Attributes
    ----------
    n_frames : int
        Number of frames N of the table.
    k_max : int
        Largest k computed.
    fixed : ndarray of int
        Pinned frames (sorted), empty if none.
    errors : ndarray of shape (k_max + 1,)
        ``errors[k]`` is the optimal largest error C_k (with ``objective="sum"``: the
        optimal sum of interval errors); NaN where not computed (k < 2, or fewer keyframes
        than the pins need).
    objective : str
        ``"max"`` (the largest interval error is minimised) or ``"sum"``.
    method : str
        The method that made the sets: ``"exact"`` here (see :class:`~keyposes.
        LongTakeSelections` for the others).
    origin : ndarray or PreparedCurve or None
        Where the errors came from: the error table (:func:`salient_poses`) or the prepared
        curve (:func:`~keyposes.analyze`); ``saliency_diagram(sel, weighting="gain")`` reads
        the errors of merged intervals from it. None for selections a method made directly.
    """

    method = "exact"
    origin = None
    source = None  # the refined method's: which part gave each k's set
    parameters = None  # what the method ran with, where it says (the refined method)

    def __init__(self, segments: Sequence[Segment], n_frames: int, k_max: int,
                 fixed: np.ndarray):
        self.n_frames = int(n_frames)
        self.k_max = int(k_max)
        self.fixed = fixed
        self._segments = list(segments)
        self.objective = "sum" if self._segments[0].additive else "max"
        if len(self._segments) == 1:
            errors = self._segments[0].errors.copy()
            self._choices = np.zeros((1, 0), dtype=np.int64)
        else:
            errors, self._choices = self._allocate()
        self.errors = np.full(self.k_max + 1, np.nan)
        m = min(errors.shape[0], self.k_max + 1)
        self.errors[:m] = errors[:m]
        self.errors[~np.isfinite(self.errors)] = np.nan
        self.errors.flags.writeable = False

    def _allocate(self):
        """(max, min) convolution of the segments' C curves ((min, +) for the additive
        objective): the exact optimal allocation."""
        n_max = self.k_max - 1  # intervals
        choices = np.zeros((len(self._segments), n_max + 1), dtype=np.int64)
        F = None
        for s, seg in enumerate(self._segments):
            C = np.full(seg.m_max, np.inf)  # by number of intervals c = m - 1
            C[1:] = seg.errors[2:]
            if F is None:
                F = np.full(n_max + 1, np.inf)
                F[: min(C.shape[0], n_max + 1)] = C[: n_max + 1]
                continue
            F, choices[s] = minmax_convolve(F, C, n_max, seg.additive)
        errors = np.full(self.k_max + 1, np.nan)
        errors[1:] = F  # k = n + 1
        return errors, choices

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The all-k DP of each piece between pins (one piece without pins), in time order."""
        return tuple(self._segments)

    @property
    def ks(self) -> np.ndarray:
        """The k values with a result, ascending."""
        return np.flatnonzero(np.isfinite(self.errors))

    def _check_k(self, k) -> int:
        k = as_int(k, "k")
        ks = self.ks
        if not ks.size:
            raise ValueError(f"k={k} has no result: no k was computed")
        if k < ks[0] or k > ks[-1]:
            extra = f" with {self.fixed.size} pinned frames" if self.fixed.size else ""
            if k < ks[0]:
                hint = self._fewest_k_hint()
            elif k > self.n_frames:
                hint = f"; a take of {self.n_frames} frames has at most {self.n_frames}"
            elif ks[-1] == self.k_max:
                hint = f"; pass a larger k_max (now {self.k_max}) for larger k"
            else:
                hint = ""
            raise ValueError(f"k must be between {ks[0]} and {ks[-1]}{extra}, got {k}{hint}")
        return k

    def _fewest_k_hint(self) -> str:
        """Why no k below ``ks[0]`` has a result ("; ..." or ""), for the k range error.
        Subclasses whose smallest k has another cause override it."""
        need = np.union1d(self.fixed, [0, self.n_frames - 1]).size
        if self.fixed.size and self.ks[0] == need:
            return f"; the {self.fixed.size} pinned frames and both ends are {need} keyframes"
        return ""

    def _allocation(self, k: int) -> list[int]:
        """Keyframes of each segment for the total k (shared pins counted in both)."""
        n = k - 1
        counts = []
        for s in range(len(self._segments) - 1, 0, -1):
            c = int(self._choices[s, n])
            counts.append(c + 1)
            n -= c
        counts.append(n + 1)
        return counts[::-1]

    def keyframes(self, k: int) -> np.ndarray:
        """The optimal set of ``k`` keyframes.

        Parameters
        ----------
        k : int
            Number of keyframes, 2 <= k <= k_max (at least the pins and both ends).

        Returns
        -------
        ndarray of int64, shape (k,)
            Sorted frame indices; always contains 0 and N - 1 and every pinned frame.

        Examples
        --------
        >>> import numpy as np, keyposes
        >>> X = np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]])
        >>> sel = keyposes.salient_poses(keyposes.error_table(X))
        >>> sel.keyframes(3).tolist()
        [0, 1, 4]
        """
        k = self._check_k(k)
        parts = []
        for seg, m in zip(self._segments, self._allocation(k), strict=True):
            frames = backtrack(seg.offsets, m, seg.n - 1) + seg.start
            parts.append(frames if not parts else frames[1:])
        return np.concatenate(parts)

    def error(self, k: int) -> float:
        """C_k: the largest interval error of the optimal k-set (their sum with
        ``objective="sum"``)."""
        return float(self.errors[self._check_k(k)])

    def k_for(self, max_error: float) -> int:
        """The fewest keyframes whose optimal largest error is within a tolerance.

        The smallest computed k with ``C_k <= max_error``. C_k is known for every k, so the
        answer is exact; C_k need not fall with k (with pins or a long-take method it can
        rise again), so this is the first k that meets the tolerance, not a bisection.

        Parameters
        ----------
        max_error : float
            The tolerance, >= 0, in the units of the error table (for a curve of joint
            positions: the file's length unit). ``0`` asks for an exact fit (at most N).

        Returns
        -------
        int
            The k; ``keyframes(k)`` gives the frames.

        Raises
        ------
        TypeError
            If `max_error` is not a real number.
        ValueError
            If `max_error` is negative, NaN or infinite, or no computed k meets it (then
            the message gives the smallest C_k there is and, when the DP stopped early, asks
            for a larger ``k_max``).

        Examples
        --------
        >>> import numpy as np, keyposes
        >>> t = np.linspace(0, 2 * np.pi, 50)
        >>> sel = keyposes.salient_poses(keyposes.error_table(np.column_stack([t, np.sin(t)])))
        >>> k = sel.k_for(0.05)
        >>> k, bool(sel.error(k) <= 0.05 < sel.error(k - 1))
        (10, True)
        >>> sel.k_for(1.0), bool(sel.error(3) > sel.error(2))    # C_k is not monotone
        (2, True)
        >>> sel.k_for(0.0)                      # C_N = 0: an exact fit always exists
        50
        """
        tol = check_tolerance(max_error, "max_error")
        ks = self.ks
        if not ks.size:
            raise ValueError("max_error: no k was computed, so no k meets any tolerance")
        hits = ks[self.errors[ks] <= tol]
        if hits.size:
            return int(hits[0])
        best = int(ks[np.argmin(self.errors[ks])])
        msg = (f"max_error={tol:g} is below every computed C_k (k = {ks[0]}..{ks[-1]}); "
               f"the smallest is C_{best} = {self.errors[best]:.6g}")
        if ks[-1] < self.n_frames:
            msg += (f"; the DP stopped at k_max={self.k_max}: pass a larger k_max "
                    f"(up to {self.n_frames}) or a larger max_error")
        raise ValueError(msg)

    def status(self, k: int) -> str:
        """How good the result for k keyframes is: ``"exact"`` (the exact optimum) here;
        long-take results may also be ``"certified"`` or ``"approximate"``."""
        self._check_k(k)
        return "exact"

    def frame_weights(self, ks) -> np.ndarray:
        """``sum over k in ks of [f in S*(k)] / k`` for every frame f, shape (N,).

        The saliency diagram's raw values before they are normalised; ``ks`` must be k
        values with a result (see :attr:`ks`): another k is a ValueError, a non-integer a
        TypeError.
        """
        ks = check_computed_ks(ks, self.ks)
        h = np.zeros(self.n_frames)
        if len(self._segments) == 1:
            seg = self._segments[0]
            accumulate(seg.offsets, seg.n - 1, ks, 1.0 / ks, h, seg.start, False)
            return h
        lens = np.array([seg.n for seg in self._segments], dtype=np.int64)
        W = allocation_weights(self._choices, ks, lens)
        for s, seg in enumerate(self._segments):
            ms = np.flatnonzero(W[s])
            accumulate(seg.offsets, seg.n - 1, ms, W[s, ms], h, seg.start, True)
        h[-1] += (1.0 / ks).sum()
        return h

    @property
    def iterations(self) -> int:
        """Inner iterations the DP ran (all segments)."""
        return sum(seg.iterations for seg in self._segments)

    def __repr__(self) -> str:
        pins = f", fixed={self.fixed.tolist()}" if self.fixed.size else ""
        return f"Selections(n_frames={self.n_frames}, k_max={self.k_max}{pins})"


def _as_table(E) -> np.ndarray:
    arr = np.asarray(E)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"E must be a real error table (float dtype), got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise ValueError(f"E must be a square (N, N) error table, got shape {arr.shape}")
    if arr.shape[0] < 2:
        raise ValueError(f"E needs at least 2 frames, got shape {arr.shape}")
    arr = np.asarray(arr, dtype=np.float64)
    # Fast path: two reductions; min >= 0 and max < inf also rule out NaN (min would be NaN).
    lo, hi = arr.min(), arr.max()
    if not (lo >= 0.0 and hi < np.inf):  # only the strict upper triangle is read: by rows
        for i in range(arr.shape[0] - 1):
            row = arr[i, i + 1 :]
            if row.min() >= 0.0 and row.max() < np.inf:
                continue
            j = i + 1 + int(np.argmax(~((row >= 0.0) & (row < np.inf))))
            if not np.isfinite(arr[i, j]):
                raise ValueError(f"E must be finite above the diagonal; E[{i}, {j}] is "
                                 f"{arr[i, j]}")
            raise ValueError(f"E must be non-negative above the diagonal (an error table "
                             f"holds distances); E[{i}, {j}] is {arr[i, j]:g}")
    return arr


def check_sum_fits(E: np.ndarray) -> None:
    """A ValueError when a sum of N - 1 table values could overflow float64."""
    n = E.shape[0]
    if n > 2 and float(np.triu(E, 2).max()) * (n - 1) >= np.finfo(np.float64).max:
        raise ValueError(f"E's values are too large to add up (the largest times {n - 1} "
                         f"intervals overflows float64); scale the table down for "
                         f"objective='sum'")


def salient_poses(
    E,
    *,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    prune: bool = True,
    objective: str = "max",
) -> Selections:
    """Optimal keyframes for every number of keyframes k, in one pass.

    For each k, finds the set of k frames containing 0 and N - 1 that minimises
    ``C_k = max over consecutive keyframes (a, b) of E[a, b]`` (docs/definitions.md,
    Selections), or with ``objective="sum"`` their sum, by a dynamic programme over all k at
    once. Among equally good predecessors (bitwise-equal values) the smallest frame wins, for
    either objective.

    Parameters
    ----------
    E : array_like of shape (N, N)
        Error table; only the strict upper triangle is read (see :func:`error_table`).
    k_max : int, optional
        Largest number of keyframes to compute, 2 <= k_max <= N. Default N.
    fixed : sequence of int, optional
        Frames that must be keyframes. The result is the exact constrained optimum: each
        segment between pins is solved for every k, and keyframes are allocated across
        segments optimally by a (max, min) convolution.
    prune : bool
        Stop scanning predecessors early by the inclusion bound E[a, b] <= 2 E[i, j]. The
        bound is verified per column of the table in O(N^2) and only used where it holds, so
        the result is identical to ``prune=False``; only the speed differs.
    objective : {"max", "sum"}
        ``"max"`` (default): minimise the largest interval error (Salient Poses).
        ``"sum"``: minimise the sum of the interval errors (the additive objective, C_m[j] =
        min over i of C_{m-1}[i] + E[i, j]), as machine-learning pipelines score their
        training windows; exact for every k, pins allocated by a (min, +) convolution.

    Returns
    -------
    Selections
        ``.keyframes(k)``, ``.error(k)``, ``.errors`` for every computed k.

    Raises
    ------
    ValueError, TypeError
        For a table that is not square, has fewer than 2 frames, or is not finite or has a
        negative entry above the diagonal (naming the first such (i, j)); k_max
        outside 2..N; pinned frames out of range or repeated.

    Notes
    -----
    O(k_max N^2) time in the worst case (much less with pruning), O(N^2 / 2) memory for the
    packed table plus ``k_max * N`` back-pointers (2 bytes each when N < 65,536).

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 2 * np.pi, 50)
    >>> E = keyposes.error_table(np.column_stack([t, np.sin(t)]))
    >>> sel = keyposes.salient_poses(E)
    >>> sel.keyframes(4).tolist()               # the two extremes of the sine
    [0, 12, 37, 49]
    >>> bool(sel.error(4) < sel.error(3))
    True
    """
    additive = check_choice(objective, "objective", OBJECTIVES) == "sum"
    E = _as_table(E)
    n = E.shape[0]
    if additive:
        check_sum_fits(E)
    k_max, pins, anchors = check_pins(k_max, fixed, n)
    n_seg = anchors.size - 1
    m_cap = k_max - n_seg + 1  # most keyframes one segment can take
    segments = [
        segment_dp(E, int(a), int(b), min(int(b - a + 1), m_cap), bool(prune), additive)
        for a, b in zip(anchors[:-1], anchors[1:], strict=True)
    ]
    sel = Selections(segments, n, k_max, pins)
    sel.origin = E  # for the gain weighting's merged intervals
    return sel
