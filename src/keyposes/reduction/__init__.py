"""Keyframe reduction: cubic curves through chosen keys, the motion they give back, export.

* :mod:`~keyposes.reduction.fit`: :func:`fit_keys` and :class:`KeyCurves`, on plain arrays
  (any sampled channels: BVH channels, F-curves).
* :mod:`~keyposes.reduction.reducer`: :func:`reduce` and :class:`Reduction`, on an
  :class:`~keyposes.Animation` (every file channel, forward kinematics, errors).
"""

from keyposes.reduction.fit import KeyCurves, fit_keys
from keyposes.reduction.reducer import BreakdownWarning, GimbalLockWarning, Reduction, reduce

__all__ = ["BreakdownWarning", "GimbalLockWarning", "KeyCurves", "Reduction", "fit_keys", "reduce"]
