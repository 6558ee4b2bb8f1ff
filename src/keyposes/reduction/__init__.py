"""Keyframe reduction: cubic curves through chosen keys, the motion they give back, export."""

from keyposes.reduction.fit import KeyCurves, fit_keys

__all__ = ["KeyCurves", "fit_keys"]
