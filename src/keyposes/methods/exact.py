"""The exact method: the exact all-k minimax DP (DESIGN §2), without the error table.

The lazy DP (``keyposes._lazy``, kernel ``_kernels/lazy.py``) evaluates only the entries, and
the frames of them, that the DP's decisions need, and gives bitwise the result of
``salient_poses(error_table(...))`` (C_k for every k, every back-pointer, the tie rule).
O(N^2) memory: the Gram matrix (8 N^2 bytes) and the DP values of every level; a take too
large for the machine's memory is refused up front, saying what it would need.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np

from keyposes._lazy import lazy_salient_poses
from keyposes._prepared import PreparedCurve
from keyposes.methods.result import LongTakeSelections, Outcome

__all__ = ["fallback", "pieces", "run"]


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
        Progress hook; the lazy DP reports no steps (the CLI's timer still ticks: the kernel
        releases the GIL).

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
    return Outcome(lazy_salient_poses(prepared, k_max=k_max, fixed=fixed), None)


def fallback(prepared: PreparedCurve, k_max: int, pins: np.ndarray, why: str,
             **params) -> Outcome:
    """The exact method for a long-take call whose window or band covers the take, with a
    warning saying why; the selections are a LongTakeSelections of method "exact" that
    records ``params`` (``window=`` or ``band=``)."""
    warnings.warn(f"{why}: running the exact method instead", stacklevel=4)
    sel, E = run(prepared, k_max=k_max, fixed=pins)
    return Outcome(LongTakeSelections.from_exact(sel, **params), E)


def pieces(n: int, pins: np.ndarray) -> np.ndarray:
    """The anchors of a take of n frames with pinned frames: 0, the pins, N - 1 (sorted)."""
    return np.union1d(pins, [0, n - 1]).astype(np.int64)
