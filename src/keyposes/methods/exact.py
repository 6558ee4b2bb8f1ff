"""The exact method: the whole error table, then the exact all-k minimax DP (DESIGN §2).

O(N^3) time for the table's in-between frames (O(N^2 D) for its Gram part) and 8 N^2 bytes.
This module is the seam for another exact engine (a table-free DP): it gets the prepared
curve and returns the selections, with the table it made, if any.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np

from keyposes._prepared import PreparedCurve
from keyposes.methods.result import LongTakeSelections, Outcome
from keyposes.selection import salient_poses

__all__ = ["fallback", "pieces", "run"]


def run(
    prepared: PreparedCurve,
    *,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    progress: Callable[[int, int], object] | None = None,
) -> Outcome:
    """Optimal keyframe sets for every k of a prepared curve, and its error table.

    Parameters
    ----------
    prepared : PreparedCurve
        From :func:`keyposes._prepared.prepare`.
    k_max, fixed
        As in :func:`keyposes.salient_poses` (checked there).
    progress : callable(done, total), optional
        Progress hook; the table engine has no steps to report and does not call it.

    Returns
    -------
    Outcome
        ``.selections`` (a :class:`~keyposes.Selections`) and ``.table`` (the (N, N) table).
    """
    E = prepared.table()
    return Outcome(salient_poses(E, k_max=k_max, fixed=fixed), E)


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
