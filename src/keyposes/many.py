"""Many short windows at once: every k of every window in one compiled call over the cores.

For machine-learning pipelines that score each frame of every training window by how often
it is an optimal keyframe over all numbers of keys: :func:`analyze_many` takes the windows
as one (B, T, D) array, a list of arrays of different lengths, or local quaternions of a
skeleton, and :func:`salient_poses_many` takes their error tables. Both return a
:class:`ManyAnalysis` of compact arrays. No Python runs per window
(:mod:`keyposes._kernels.many`), and each thread holds one window's table at a time.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable

import numpy as np

from keyposes._defaults import OBJECTIVES, SIGMA
from keyposes._kernels.many import (
    NEGATIVE,
    OK,
    POSITIONS,
    SKELETON,
    TABLES,
    ZERO_QUATERNION,
    many_task,
)
from keyposes._tasks import n_threads, run_tasks
from keyposes._validation import as_int, check_bool, check_choice, check_sigma
from keyposes._validation_many import as_real_array, check_ks
from keyposes.diagram import blur_matrix, blur_rows
from keyposes.skeleton import check_skeleton, modes

__all__ = ["ManyAnalysis", "analyze_many", "salient_poses_many"]

#: The longest window: back-pointers are 2 bytes (frames apart) per frame and k.
MAX_WINDOW = 65535


class ManyAnalysis:
    """Results of :func:`analyze_many` / :func:`salient_poses_many`, one row per window.

    Windows shorter than the longest are padded: NaN in ``errors`` and ``saliency``, 0 in
    ``counts`` and ``raw``, -1 in ``keyframes(k)``; a failed window's row is padding too.

    Attributes
    ----------
    lengths : ndarray of int64, shape (B,)
        Frames T of each window.
    errors : ndarray of float64, shape (B, K + 1)
        ``errors[b, k]`` = C_k of window b, as ``analyze(window).selections.error(k)`` (or
        ``salient_poses(table, objective=...).error(k)``) gives it: the optimal largest
        interval error, or with ``objective="sum"`` the optimal sum. K is the largest k
        computed; NaN for k < 2 and beyond a window's own k_max.
    counts : ndarray of int64, shape (B, T_max)
        How many k of ``k_range`` put frame f in window b's optimal k-set (the appearance
        counts of ML pipelines: long-mib's keyframe scores are
        ``counts / (T - 2)`` with ``k_range=range(3, T + 1)``).
    raw, saliency : ndarray of float64, shape (B, T_max)
        The saliency diagram of each window: raw (the mean over k of [f in S(k)] / k, each
        row summing to 1) and blurred by a Gaussian of ``sigma`` frames, as
        :func:`~keyposes.saliency_diagram` makes them.
    ks : ndarray of int64
        The k whose sets were kept (:meth:`keyframes`).
    objective : str
        ``"max"`` or ``"sum"``.
    failures : dict of int to str
        Windows that could not be analysed (NaN or inf in their data, a negative table
        entry), by index, with the reason; the others are computed.
    """

    def __init__(self, lengths, errors, sets, ks, counts, raw, saliency, objective, failures,
                 sigma):
        self.lengths = lengths
        self.errors = errors
        self._sets = sets
        self.ks = ks
        self.counts = counts
        self.raw = raw
        self.saliency = saliency
        self.objective = objective
        self.failures = failures
        self.sigma = sigma
        for a in (lengths, errors, sets, ks, counts, raw, saliency):
            a.flags.writeable = False

    @property
    def n_windows(self) -> int:
        """Number of windows B."""
        return int(self.lengths.shape[0])

    def keyframes(self, k: int) -> np.ndarray:
        """(B, k) int64: every window's optimal k-set (frame indices into the window, sorted;
        -1 for windows shorter than k or failed). ``k`` must be one of ``ks``."""
        k = as_int(k, "k")
        if k not in self.ks:
            raise ValueError(f"k={k} was not kept; pass ks=[..., {k}] (kept: "
                             f"{self.ks.tolist()})")
        q = int(np.searchsorted(self.ks, k))
        start = int(self.ks[:q].sum())
        return self._sets[:, start : start + k]

    def __repr__(self) -> str:
        lo, hi = int(self.lengths.min()), int(self.lengths.max())
        span = f"{lo}" if lo == hi else f"{lo}..{hi}"
        failed = f", {len(self.failures)} failed" if self.failures else ""
        return (f"ManyAnalysis({self.n_windows} windows of {span} frames, "
                f"objective={self.objective!r}{failed})")


def _stack(windows, what: str, item_ndim: int, shape_hint: str):
    """(rows, starts, B): the windows as stacked frame rows and where each starts."""
    if isinstance(windows, list | tuple):
        if not windows:
            raise ValueError(f"windows is empty; give at least one window {shape_hint}")
        arrays = []
        for b, w in enumerate(windows):
            a = as_real_array(w, f"windows[{b}]", shape_hint=shape_hint)
            if a.ndim != item_ndim:
                extra = (" (a stack of windows inside the list: give one stacked array or a "
                         "list of single windows, not both)" if a.ndim == item_ndim + 1 else "")
                raise ValueError(f"windows[{b}] must be one window {shape_hint}, got shape "
                                 f"{a.shape}{extra}")
            if arrays and a.shape[1:] != arrays[0].shape[1:]:
                raise ValueError(f"windows must all have the same {what}: windows[0] has "
                                 f"shape {arrays[0].shape}, windows[{b}] {a.shape}")
            arrays.append(a)
        lengths = np.array([a.shape[0] for a in arrays], dtype=np.int64)
        rows = np.concatenate(arrays, axis=0)
    else:
        a = as_real_array(windows, "windows", shape_hint=f"(B, {shape_hint[1:]}")
        if a.ndim != item_ndim + 1:
            raise ValueError(f"windows must be one array of shape (B, {shape_hint[1:]} or a "
                             f"list of windows {shape_hint}, got shape {a.shape}")
        lengths = np.full(a.shape[0], a.shape[1], dtype=np.int64)
        rows = a.reshape((-1,) + a.shape[2:])
    short = np.flatnonzero(lengths < 3)
    if short.size:
        b = int(short[0])
        raise ValueError(f"windows must have at least 3 frames (no frame lies between two "
                         f"others otherwise); window {b} has {lengths[b]}")
    long = np.flatnonzero(lengths > MAX_WINDOW)
    if long.size:
        b = int(long[0])
        raise ValueError(f"windows must be short (at most {MAX_WINDOW} frames); window {b} "
                         f"has {lengths[b]}: analyze it with keyposes.analyze")
    starts = np.zeros(lengths.size + 1, dtype=np.int64)
    np.cumsum(lengths, out=starts[1:])
    return rows, starts, lengths


def analyze_many(
    windows,
    *,
    error: str = "interp",
    objective: str = "max",
    interval: str = "max",
    offsets=None,
    parents=None,
    root_positions=None,
    joints: str = "norm",
    scalar_first: bool = False,
    k_max: int | None = None,
    ks: Iterable[int] | int | None = None,
    k_range: Iterable[int] | None = None,
    sigma: float = SIGMA,
) -> ManyAnalysis:
    """Optimal keyframes for every k, appearance counts and saliency of many short windows.

    Every window is analysed on its own, as :func:`~keyposes.analyze` would analyse it
    alone (its error table, the exact all-k DP, its saliency diagram), all in one compiled
    call spread over the cores.

    Parameters
    ----------
    windows : array_like
        ``error="interp"``: positions, one (B, T, D) array or a list of (T_b, D) arrays
        (lengths may differ); ``error="skeleton"``: local joint rotations, one (B, T, J, 4)
        array of quaternions or a list of (T_b, J, 4). Anything ``numpy.asarray`` takes
        (e.g. torch tensors: ``__array__``). Every window needs at least 3 frames.
    error : {"interp", "skeleton"}
        The interval error: interpolation of the positions (:func:`~keyposes.error_table`),
        or skeleton playback (:func:`~keyposes.skeleton_error_table`: slerped local rotations,
        lerped root, forward kinematics), with `offsets`, `parents` and `root_positions`.
    objective : {"max", "sum"}
        Minimise the largest interval error (Salient Poses) or the sum of them (the additive
        objective), as in :func:`~keyposes.salient_poses`.
    interval : {"max", "mean"}
        An interval's error: the largest or the mean of its in-between frames' errors.
    offsets, parents : array_like
        ``error="skeleton"``: the skeleton shared by all windows, (J, 3) and (J,) as in
        :func:`~keyposes.skeleton_error_table`.
    root_positions : array_like, optional
        ``error="skeleton"``: root positions, (B, T, 3) or a list of (T_b, 3); default zeros.
    joints : {"norm", "mean", "sum"}
        ``error="skeleton"``: a frame's error from its joints' distances.
    scalar_first : bool
        ``error="skeleton"``: quaternions given as ``(w, x, y, z)``.
    k_max : int, optional
        Largest k computed (>= 2); default every k up to each window's length.
    ks : int or iterable of int, optional
        The k whose optimal sets to keep (:meth:`ManyAnalysis.keyframes`).
    k_range : iterable of int, optional
        The k counted by ``counts`` and averaged by the diagrams; default every k computed.
    sigma : float
        The diagrams' blur, as in :func:`~keyposes.saliency_diagram`.

    Returns
    -------
    ManyAnalysis
        ``.errors`` (B, K + 1), ``.keyframes(k)`` (B, k), ``.counts``, ``.raw`` and
        ``.saliency`` (B, T_max), ``.failures``.

    Raises
    ------
    TypeError, ValueError
        Windows that are not real arrays, a list mixing a stack of windows with single ones
        or windows of different widths, a window of fewer than 3 frames (naming it), a
        quaternion of zero length (naming the window, frame and joint), parents that are no
        tree (naming the joint), unknown choices.

    Warns
    -----
    UserWarning
        Windows holding NaN or inf: they are named and left out (``.failures``), the others
        computed.

    Notes
    -----
    With ``error="skeleton"`` a window's table is O(T^3 J / 6) joint placements (forward
    kinematics of every in-between frame of every interval), most of the cost. With
    ``objective="sum"`` and ``interval="max"`` only the entries that can still change some
    k's optimum are evaluated, and those only as far as needed (the same results, bitwise;
    ~0.7x the CPU time on 92-frame windows of 22 joints, benchmarks/README.md).

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> X = np.cumsum(np.random.default_rng(0).standard_normal((100, 60, 3)), axis=1)
    >>> res = keyposes.analyze_many(X, ks=[5], objective="sum")
    >>> res.errors.shape, res.keyframes(5).shape, res.counts.shape
    ((100, 61), (100, 5), (100, 60))
    >>> one = keyposes.analyze(X[7], objective="sum")
    >>> bool(np.isclose(res.errors[7, 5], one.selections.error(5), rtol=1e-12))
    True
    >>> int(res.counts[7, 0]), int(res.counts[7].sum()) == sum(range(2, 61))
    (59, True)
    """
    error = check_choice(error, "error", ("interp", "skeleton"))
    if error == "interp":
        for name, value in (("offsets", offsets), ("parents", parents),
                            ("root_positions", root_positions)):
            if value is not None:
                raise ValueError(f"{name} is for error='skeleton'; with error='interp' the "
                                 f"windows are positions")
        rows, starts, lengths = _stack(windows, "number of columns D", 2, "(T, D)")
        data = dict(kind=POSITIONS, X=rows, what="positions")
        joint_mode, frame_mode = modes(interval, "norm")
    else:
        joint_mode, frame_mode = modes(interval, joints)
        rows, starts, lengths = _stack(windows, "joints", 3, "(T, J, 4)")
        if rows.shape[-1] != 4:
            raise ValueError(f"windows must be quaternions, 4 values per joint, got shape "
                             f"{rows.shape[1:]} per frame")
        skel = check_skeleton(offsets, parents, rows.shape[1])
        if root_positions is None:
            root = np.zeros((rows.shape[0], 3))
        else:
            root, rstarts, _ = _stack(root_positions, "3 columns", 2, "(T, 3)")
            if root.shape[1] != 3 or not np.array_equal(rstarts, starts):
                raise ValueError("root_positions must hold one (T, 3) position per frame of "
                                 "each window, as windows")
        data = dict(kind=SKELETON, lq=rows, root=root, offsets=skel.offsets,
                    parents=skel.parents, scalar_first=check_bool(scalar_first, "scalar_first"),
                    what="rotations or root positions")
    return _run(data, starts, lengths, objective, joint_mode, frame_mode, k_max, ks, k_range,
                sigma)


def salient_poses_many(
    tables,
    *,
    objective: str = "max",
    k_max: int | None = None,
    ks: Iterable[int] | int | None = None,
    k_range: Iterable[int] | None = None,
    sigma: float = SIGMA,
) -> ManyAnalysis:
    """:func:`~keyposes.salient_poses` on many error tables in one compiled call.

    Parameters
    ----------
    tables : array_like
        One (B, T, T) array or a list of (T_b, T_b) tables (strict upper triangles read,
        entries with j - i >= 2; finite and >= 0), e.g. a pipeline's own interval errors.
    objective, k_max, ks, k_range, sigma
        As in :func:`analyze_many`.

    Returns
    -------
    ManyAnalysis

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> E = np.triu(np.random.default_rng(1).random((20, 12, 12)), 2)
    >>> res = keyposes.salient_poses_many(E, objective="sum", ks=[4])
    >>> one = keyposes.salient_poses(E[3], objective="sum")
    >>> res.keyframes(4)[3].tolist() == one.keyframes(4).tolist()
    True
    """
    if isinstance(tables, list | tuple):
        arrays = [as_real_array(t, f"tables[{b}]") for b, t in enumerate(tables)]
        for b, t in enumerate(arrays):
            if t.ndim != 2 or t.shape[0] != t.shape[1]:
                raise ValueError(f"tables[{b}] must be a square (T, T) table, got shape "
                                 f"{t.shape}")
    else:
        a = as_real_array(tables, "tables", shape_hint="(B, T, T)")
        if a.ndim != 3 or a.shape[1] != a.shape[2]:
            raise ValueError(f"tables must be one (B, T, T) array or a list of (T, T) tables, "
                             f"got shape {a.shape}")
        arrays = list(a)
    lengths = np.array([t.shape[0] for t in arrays], dtype=np.int64)
    short = np.flatnonzero(lengths < 3)
    if short.size:
        raise ValueError(f"tables must have at least 3 frames; table {int(short[0])} has "
                         f"{lengths[short[0]]}")
    starts = np.zeros(lengths.size + 1, dtype=np.int64)
    np.cumsum(lengths, out=starts[1:])
    tstarts = np.zeros(lengths.size + 1, dtype=np.int64)
    np.cumsum(lengths * lengths, out=tstarts[1:])
    tab = np.concatenate([t.reshape(-1) for t in arrays])
    data = dict(kind=TABLES, tab=tab, tstarts=tstarts, what="table")
    return _run(data, starts, lengths, objective, 0, 0, k_max, ks, k_range, sigma)


def _run(data, starts, lengths, objective, joint_mode, frame_mode, k_max, ks, k_range,
         sigma) -> ManyAnalysis:
    """Check the selection's options, run the kernel's tasks, blur the diagrams; windows
    with bad data become ``failures`` (a zero quaternion is an error)."""
    additive = check_choice(objective, "objective", OBJECTIVES) == "sum"
    sigma = check_sigma(sigma)
    t_max = int(lengths.max())
    cap = t_max if k_max is None else as_int(k_max, "k_max")
    if cap < 2:
        raise ValueError(f"k_max must be at least 2, got {cap}")
    cap = min(cap, t_max)
    keep = check_ks(ks, cap)
    kmask = np.zeros(cap + 1, dtype=np.bool_)
    if k_range is None:
        kmask[2:] = True
    else:
        if isinstance(k_range, str | bytes) or not isinstance(k_range, Iterable):
            raise TypeError(f"k_range must be an iterable of ints, got {k_range!r}")
        for k in k_range:
            k = as_int(k, "k_range")
            if not 2 <= k <= cap:
                raise ValueError(f"k_range must hold k between 2 and {cap}, got {k}")
            kmask[k] = True
    B = lengths.size
    errors = np.full((B, cap + 1), np.nan)
    sets = np.full((B, int(keep.sum())), -1, dtype=np.int64)
    counts = np.zeros((B, t_max), dtype=np.int64)
    raw = np.zeros((B, t_max))
    status = np.zeros((B, 3), dtype=np.int64)
    saliency = np.full((B, t_max), np.nan)
    blur = blur_matrix(t_max, sigma)  # windows of the longest length are blurred inside
    args = _kernel_args(data)
    T = max(1, min(n_threads(), B))
    run_tasks(many_task, [(*args, starts, data.get("scalar_first", False), joint_mode,
                           frame_mode, additive, cap, keep, kmask, errors, sets, counts, raw,
                           blur, saliency, status, t, T) for t in range(T)])
    failures = _failures(status, data["what"], data["kind"])
    if failures:
        names = "; ".join(failures[b] for b in sorted(failures)[:5])
        more = f" (and {len(failures) - 5} more)" if len(failures) > 5 else ""
        warnings.warn(f"{len(failures)} of {B} windows left out: {names}{more}; the others "
                      f"are computed (see .failures)", UserWarning, stacklevel=3)
    done = status[:, 0] == OK
    if lengths.min() < t_max:  # the shorter windows, by length
        for n in np.unique(lengths[done & (lengths < t_max)]):
            rows = np.flatnonzero(done & (lengths == n))
            saliency[rows, :n] = blur_rows(raw[rows, :n], sigma)
    return ManyAnalysis(lengths, errors, sets, keep, counts, raw, saliency,
                        "sum" if additive else "max", failures, sigma)


def _failures(status: np.ndarray, what: str, kind: int) -> dict[int, str]:
    """The windows the kernel refused, by index, with why; a ValueError for a quaternion of
    zero length (bad input, not bad data)."""
    zero = np.flatnonzero(status[:, 0] == ZERO_QUATERNION)
    if zero.size:
        b = int(zero[0])
        raise ValueError(f"windows must be quaternions of non-zero length; window {b}, frame "
                         f"{status[b, 1]}, joint {status[b, 2]} has length 0")
    out = {}
    for b in np.flatnonzero(status[:, 0] != OK):
        code, f, j = (int(v) for v in status[b])
        if kind == TABLES:
            bad = "a negative entry" if code == NEGATIVE else "NaN or inf"
            out[int(b)] = f"table {b} holds {bad} above its diagonal (E[{f}, {j}])"
        else:
            out[int(b)] = f"window {b} holds NaN or inf in its {what} (frame {f})"
    return out


def _kernel_args(data: dict) -> tuple:
    """The kernel's data arguments, with empty arrays for the kinds not given."""
    none2 = np.zeros((0, 1))
    return (data["kind"], data.get("X", none2), data.get("lq", np.zeros((0, 1, 4))),
            data.get("root", np.zeros((0, 3))), data.get("offsets", np.zeros((1, 3))),
            data.get("parents", np.full(1, -1, dtype=np.int64)),
            data.get("tab", np.zeros(0)), data.get("tstarts", np.zeros(1, dtype=np.int64)))
