"""The exact method: the exact all-k minimax DP (docs/definitions.md, Selections), without
the error table.

The lazy DP (``keyposes._lazy``, kernel ``_kernels/lazy.py``) evaluates only the entries, and
the frames of them, that the DP's decisions need, and gives bitwise the result of
``salient_poses(error_table(...))`` (C_k for every k, every back-pointer, the tie rule).
O(N^2) memory: the Gram matrix (8 N^2 bytes) and the DP values of every level, and for a
value function whose frame values need each interval's fit (its registry entry's ``fits``:
``error="cubic"``, values/cubic.py) the fits and the frames' moments, 52 N^2 bytes more; a
take too large for the machine's memory is refused up front, saying what it would need
(:func:`needs`).

Examples
--------
>>> from keyposes.methods.exact import needs
>>> nbytes, seconds = needs(10_000)
>>> round(nbytes / 2**30, 1)  # the Gram matrix alone is 0.75 GiB
1.5
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np

from keyposes._lazy import lazy_salient_poses
from keyposes._memory import available_memory
from keyposes._prepared import PreparedCurve
from keyposes._tasks import n_threads
from keyposes._validation import check_int, check_k, check_progress
from keyposes.exceptions import ParameterWarning
from keyposes.methods import MEMORY_SHARE, duration, gib
from keyposes.methods.result import LongTakeSelections, Outcome
from keyposes.values import get as value_function

__all__ = ["check_fits", "fallback", "needs", "pieces", "run"]


def run(
    prepared: PreparedCurve,
    *,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    progress: Callable[[int, int], object] | None = None,
) -> Outcome:
    """Optimal keyframe sets for every k of a prepared curve (no table is built).

    Parameters
    ----------
    prepared : PreparedCurve
        From :func:`keyposes._prepared.prepare`.
    k_max, fixed
        As in :func:`keyposes.salient_poses`.
    progress : callable(done, total), optional
        Progress hook, called from the calling thread a few times a second while the lazy
        DP runs in a worker thread (``done`` counts the DP's columns weighted by their
        length; the kernel reports them itself).

    Returns
    -------
    Outcome
        ``.selections`` (a :class:`~keyposes.Selections`, bitwise those of
        ``salient_poses(error_table(...))``) and ``.table`` None.

    Raises
    ------
    ValueError
        As salient_poses for k_max and pins; and up front when the machine lacks the
        memory the take needs (the message says how much, and how long it would take).
    """
    progress = check_progress(progress)
    check_fits(prepared.n_frames, k_max, prepared.X.shape[1], error=prepared.error)
    return Outcome(lazy_salient_poses(prepared, k_max=k_max, fixed=fixed, progress=progress),
                   None)


def fallback(prepared: PreparedCurve, k_max: int, pins: np.ndarray, why: str,
             **params) -> Outcome:
    """The exact method for a long-take call whose window or band covers the take, with a
    warning saying why; the selections are a LongTakeSelections of method "exact" that
    records ``params`` (``window=`` or ``band=``); ``why`` names them as fields (a
    :class:`~keyposes.exceptions.ParameterWarning` template)."""
    warnings.warn(ParameterWarning(f"{why}: running the exact method instead",
                                   kind="covers_take", **params), stacklevel=4)
    sel, E = run(prepared, k_max=k_max, fixed=pins)
    return Outcome(LongTakeSelections.from_exact(sel, **params), E)


def pieces(n: int, pins: np.ndarray) -> np.ndarray:
    """The anchors of a take of n frames with pinned frames: 0, the pins, N - 1 (sorted)."""
    return np.union1d(pins, [0, n - 1]).astype(np.int64)


# The time model of needs(), fit to benchmarks/bench_lazy.py on this project's 2-core machine
# (synthetic D = 93 curves, one thread for the DP): the DP's seconds grow like N^DP_EXPONENT
# from DP_SECONDS_AT_10000, and a largest k below N saves a share of them (level 2 and the
# first levels are most of the work): the factor K_FLOOR + (1 - K_FLOOR) (k / N)^(1/4).
# Measured quiet on 2026-12-22, wall seconds of one thread, the Gram product apart: all k
# 1.5 s at N = 5,000, 6.9 s at 10,000, 33.8 s at 20,000; at 10,000, k_max = 4 / 50 / 500 /
# 2,500 take 0.38 / 0.60 / 0.67 / 0.82 of all k (the model: 0.45 / 0.56 / 0.68 / 0.82). The
# constant is 1.5x the quiet reading, for a busy machine (session 5, busy: 20.8 s at 10,000);
# two threads, with a core to spare, take 0.8-0.9x the wall time. The Gram product X @ X.T
# (BLAS, two threads) takes GRAM_SECONDS_PER_FLOP per multiply-add (N^2 D of them; measured
# 0.8 s at N = 10,000, D = 93, 2.6 s at 20,000).
DP_SECONDS_AT_10000 = 10.0
DP_EXPONENT = 2.3
K_FLOOR = 0.4
GRAM_SECONDS_PER_FLOP = 1.0e-10
#: D assumed by needs() when not given: a 31-joint take's joint positions.
DEFAULT_D = 93
# A value function with fits (error="cubic"): the lazy DP's seconds are FIT_DP_FACTOR times the
# model's, and the fits take FIT_SECONDS_PER_FLOP per interval and coordinate on one core
# (measured at N = 2,000, D = 93, smooth motion, 2026-12-24: the lazy DP 0.25-0.30 s against
# 0.15-0.18 s for the default error, the fits 0.07-0.10 s on two threads).
FIT_DP_FACTOR = 2.0
FIT_SECONDS_PER_FLOP = 1.0e-9
#: method="exact" warns (saying what it needs) when its estimate exceeds this many seconds.
WARN_SECONDS = 60.0


def needs(n: int, k_max: int | None = None, d: int | None = None,
          error: str = "interp") -> tuple[float, float]:
    """(bytes, seconds): the exact method's estimated peak memory and time on this kind of
    machine, for n frames, optimal sets up to k_max keyframes (None: n), d position
    coordinates (None: 93, a 31-joint take) and value function ``error``.

    Memory: the Gram matrix (8 n^2 bytes), the DP values of every level (8 bytes per level
    and frame, level m holding frames m - 1 .. n - 1), 2-byte back-pointers (4 from 65,536
    frames; twice while they are turned from columns to levels at the end) and the curve
    (8 n d bytes, a few copies), beyond what the process already holds (measured peak RSS
    at N = 10,000: 1.6 GB, the estimate 1.6 GB). Time: a fit to measured runs
    (``benchmarks/bench_lazy.py``; module constants), the Gram product and the DP on smooth
    motion; rough motion or many held poses may cost more. Both are estimates to decide up
    front whether a run is reasonable.

    With fits (``error="cubic"``): the frames' moments and every interval's fit (52 n^2
    bytes more), the fits' time (n^2 d / 2 coordinates, on the threads) and a costlier DP.
    """
    n = check_int(n, "n", 1)
    k = n if k_max is None else check_k(k_max, n, "k_max", lo=min(2, n))
    d = DEFAULT_D if d is None else check_int(d, "d", 0)
    back = 2.0 * (2.0 if n < 65536 else 4.0) * (k + 1) * n
    values = 8.0 * (k * n - k * (k - 1) / 2.0)
    nbytes = 8.0 * n * n + values + back + 3 * 8.0 * n * d + 128.0 * n
    dp = DP_SECONDS_AT_10000 * (n / 10000.0) ** DP_EXPONENT * (
        K_FLOOR + (1.0 - K_FLOOR) * (k / n) ** 0.25)
    seconds = dp + GRAM_SECONDS_PER_FLOP * n * n * d
    if value_function(error).fits:
        nbytes += 52.0 * n * n
        seconds += ((FIT_DP_FACTOR - 1.0) * dp
                    + FIT_SECONDS_PER_FLOP * n * n * d / 2.0 / min(n_threads(), 2))
    return nbytes, seconds


def check_fits(n: int, k_max: int | None = None, d: int | None = None, *,
               error: str = "interp", stacklevel: int = 3) -> None:
    """Before the exact method starts: a ValueError saying what it needs (:func:`needs`) if
    this machine lacks the memory, a warning if it will take long."""
    nbytes, seconds = needs(n, k_max, d, error)
    avail = available_memory()
    vf = value_function(error)
    if avail is not None and nbytes > MEMORY_SHARE * avail:
        what = "the Gram matrix, 8 N^2 bytes, and the DP values of every level"
        if vf.fits:
            what += f"; error={error!r} keeps every interval's fit: 52 N^2 bytes more"
        others = "'banded' or 'segmented'" if "banded" in vf.methods else "'segmented'"
        raise ValueError(
            f"method='exact' on {n} frames needs about {gib(nbytes)} of memory ({what}) "
            f"and about {duration(seconds)}; {gib(avail)} is available. Use method='auto', "
            f"{others} (linear in N), or fewer frames (a step), or a smaller k_max")
    if seconds > WARN_SECONDS:
        warnings.warn(f"method='exact' on {n} frames: expect about {duration(seconds)} and "
                      f"{gib(nbytes)} of memory", stacklevel=stacklevel)
