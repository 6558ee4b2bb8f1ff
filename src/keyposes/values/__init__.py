"""The value functions (the ``error=`` choices), by name: one registry, like the methods.

``REGISTRY`` maps a value function's name to its :class:`ValueFunction`: what it measures, the
prepared form of the curve it needs, the entries that compute its table and the errors of given
intervals, what the table-free exact DP keeps for it, and whether the banded certificate's
assumption holds for it. :func:`keyposes._prepared.prepare`, the methods, the gain weighting
and the command line's ``--error`` all read it, so a new value function is one module (its
kernels and entries) plus one line here, and one independent function in ``tests/naive.py``.

Importing this package is cheap (no numba): an entry's module is imported when it first runs.

Examples
--------
>>> from keyposes import values
>>> values.ERRORS
('interp', 'line', 'cubic')
>>> values.REGISTRY["cubic"].fits, values.REGISTRY["interp"].fits
(True, False)
>>> values.REGISTRY["cubic"].methods
('exact', 'segmented')
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["ERRORS", "REGISTRY", "ValueFunction", "get"]

_ALL_METHODS = ("exact", "segmented", "banded", "refined")


@dataclass(frozen=True)
class ValueFunction:
    """A registered value function (interval error E[i, j]).

    Attributes
    ----------
    name, summary
        Its ``error=`` name and one line on what it measures.
    table : str
        ``"module:function"``, called as ``function(prepared, X, P, hold)``: the full table
        (N, N) of the position part X and sphere parts P (a prepared curve's, or a
        window's; ``hold`` their runs of equal frames), in the kernels' units (the caller
        applies the prepared curve's scale).
    intervals : str
        ``"module:function"``, called as ``function(prepared, a, b)``: ``E[a[q], b[q]]`` for
        int64 arrays of frames, in the table's units.
    centre : {"detrend", "centre"}
        How :func:`~keyposes._prepared.prepare` brings the position part to the kernels:
        minus its least-squares line in time (the error does not change) or its mean.
    spheres : bool
        Whether sphere parts (rotation locators) are measured; else they are refused.
    time_weight : bool
        Whether the ``time_weight`` coordinate applies.
    fits : bool
        The exact method's table-free DP (``_kernels/lazy.py``, its entries in
        ``_kernels/entries.py``) bounds an entry by partial maxima of its frame values, so it
        needs no inclusion bound, but frame values that cost O(1) each: ``fits`` says whether
        those need every interval's fit and the frames' moments, kept beside the Gram matrix
        (``"cubic"``: 52 N^2 bytes more, values/cubic.py); the exact method's estimate counts
        them and ``method="auto"`` runs it up to ``AUTO_FIT_MAX`` frames only.
    bound : bool
        Whether the inclusion bound E[a, b] <= 2 E[i, j] (i <= a < b <= j) holds on position
        parts: the banded and refined methods' certificates rest on it (for "cubic" it fails;
        a factor below 2.6325 holds instead for spans up to 20,000, values/cubic.py).
    methods : tuple of str
        The methods that can run it ("exact" always).
    """

    name: str
    summary: str
    table: str
    intervals: str
    centre: str = "detrend"
    spheres: bool = True
    time_weight: bool = False
    fits: bool = False
    bound: bool = True
    methods: tuple[str, ...] = _ALL_METHODS

    def entry(self, which: str):
        """The function named by ``table`` or ``intervals`` (its module imported now)."""
        module, name = getattr(self, which).split(":")
        return getattr(importlib.import_module(module), name)


_GRAM_TABLE = "keyposes._prepared:gram_table"
_GRAM_INTERVALS = "keyposes._prepared:gram_intervals"

REGISTRY: dict[str, ValueFunction] = {
    "interp": ValueFunction(
        "interp", "distance to the linear (positions) or spherical (spheres) interpolation "
        "at the frame's time", _GRAM_TABLE, _GRAM_INTERVALS),
    "line": ValueFunction(
        "line", "perpendicular distance to the straight line through the two frames "
        "(positions only), as in Salient Poses' own tool", _GRAM_TABLE, _GRAM_INTERVALS,
        centre="centre", spheres=False, time_weight=True, bound=False),
    "cubic": ValueFunction(
        "cubic", "distance to the cubic through the two frames whose end slopes are fitted "
        "to the in-between frames by least squares (positions only)",
        "keyposes.values.cubic:table", "keyposes.values.cubic:intervals", spheres=False,
        fits=True, bound=False, methods=("exact", "segmented")),
}

#: The value functions' names, the default ("interp") first.
ERRORS: tuple[str, ...] = tuple(REGISTRY)


def get(error) -> ValueFunction:
    """The registered value function ``error``; a ValueError naming the choices otherwise."""
    if not isinstance(error, str) or error not in REGISTRY:
        raise ValueError(f"error must be one of {ERRORS}, got {error!r}")
    return REGISTRY[error]
