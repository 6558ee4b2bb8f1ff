"""The result of :func:`~keyposes.reduce`: the fitted curves, the motion they give back, its
error; and the warnings the reduction gives."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from keyposes.animation import Animation
from keyposes.reduction.fit import KeyCurves

__all__ = ["BreakdownWarning", "GimbalLockWarning", "Reduction"]


class GimbalLockWarning(UserWarning):
    """A joint's Euler channels pass near gimbal lock and the fitted curves miss them there."""


class BreakdownWarning(UserWarning):
    """A breakdown tolerance below what the arithmetic reaches: keys at the frames above it
    are all that can be done (their error is rounding in forward kinematics)."""


@dataclass(frozen=True, eq=False)
class Reduction:
    """An animation reduced to keys: the fitted curves, the motion they give back, its error.

    Made by :func:`reduce`. Frames are the file's frame numbers; the reduction covers
    ``frames = keyframes[0] .. keyframes[-1]``.

    Attributes
    ----------
    animation : Animation
        The original.
    reconstructed : Animation
        The same skeleton moved by the fitted curves, one frame per entry of `frames`
        (forward kinematics as in :func:`~keyposes.load_bvh`).
    curves : KeyCurves
        One curve per file channel (columns of ``animation.motion``), key times in file
        frames; rotation channels in degrees, Euler-filtered (no 359 -> 0 jumps, no flip to
        the other solution across the lock), so a key's value may differ from the file's by
        a multiple of 360 or be the other Euler solution (the same pose). With
        ``rotations="quaternion"`` the rotation columns of the joints in `quaternions` are an
        Euler view of their quaternion curves, for rigs keyed in Euler angles: the key poses'
        angles and the quaternion curve's angular rates at each key (the same value and
        slope at the keys, not the same curve between them: the motion played and measured
        is the quaternion curve's).
    rotations : str
        ``"quaternion"`` or ``"euler"``: how the joints' rotations were fitted.
    quaternions : dict of int -> KeyCurves
        The fitted rotation curves by joint index (file order; ``animation.names[j]`` names
        it), with ``rotations="quaternion"`` (empty with ``"euler"``): each a
        :class:`KeyCurves` of four channels, the local rotation's quaternion components
        ``(x, y, z, w)`` (scalar-last, as :attr:`Animation.rotations`), at the same key times
        as `curves`, hemisphere-continuous (neighbouring keys less than 180 degrees apart
        the short way). The joint plays ``q(t) / |q(t)|``: each component a cubic Hermite
        curve (``.evaluate``, ``.bezier_handles()``) normalised, which is what glTF
        ``CUBICSPLINE`` rotation samplers and Blender quaternion F-curves play. Key values
        are unit quaternions (the take's own local rotations at the keys). With
        ``tangents="linear"`` the slopes are the chords and the joint plays the **slerp**
        between its keys (glTF ``LINEAR``), not the normalised chord.
    keyframes : ndarray of int64
        All keys, in time order: the requested ones (where the refinement moved them, with
        ``refine=``; `given` holds them as requested) plus any breakdowns.
    breakdowns : ndarray of int64
        The keys the breakdown pass added (empty without a tolerance).
    frames : ndarray of int64, shape (M,)
        The frames reconstructed.
    errors : ndarray of float64, shape (M, J)
        Distance of each joint from its original position, file units.
    linear_errors : ndarray of float64, shape (M, J)
        The same for straight-line interpolation of the joint positions between the same
        keys: what the Salient Poses error C_k measures (for a curve of joint positions,
        C_k is the largest over frames of the norm of a frame's row of this, all joints
        together).
    size : float
        The skeleton's height (:meth:`Animation.size`), for errors in percent.
    gimbal : tuple of (str, ndarray, float)
        Joints fitted as Euler curves whose channels come within ``GIMBAL_MARGIN`` degrees of
        gimbal lock: (name, the frames where, the largest channel misfit there in degrees).
        Joints fitted as quaternions do not lock.
    given : ndarray of int64 or None
        The keyframes :func:`reduce` was given (before any refinement and breakdowns).
    refined : int
        The refinement window (frames each key could move by; 0: the keys as given).
    """

    animation: Animation
    reconstructed: Animation
    curves: KeyCurves
    keyframes: np.ndarray
    breakdowns: np.ndarray
    frames: np.ndarray
    errors: np.ndarray
    linear_errors: np.ndarray
    size: float
    gimbal: tuple = ()
    rotations: str = "euler"
    quaternions: dict = field(default_factory=dict)
    given: np.ndarray | None = None
    refined: int = 0

    @property
    def max_error(self) -> float:
        """Largest joint-position error over all frames and joints (file units)."""
        return float(self.errors.max())

    @property
    def mean_error(self) -> float:
        """Mean joint-position error over all frames and joints (file units)."""
        return float(self.errors.mean())

    @property
    def linear_max_error(self) -> float:
        """Largest joint-position error of linear in-betweens (file units)."""
        return float(self.linear_errors.max())

    @property
    def linear_mean_error(self) -> float:
        """Mean joint-position error of linear in-betweens (file units)."""
        return float(self.linear_errors.mean())

    def percent(self, value: float) -> float:
        """`value` (file units) as a percentage of the skeleton's height (NaN if it has none)."""
        return 100.0 * value / self.size if self.size > 0 else float("nan")

    def percent_text(self, value: float, digits: int = 3) -> str:
        """``percent(value)`` as text, e.g. ``"1.03%"``; ``""`` for a skeleton without a
        height (all offsets zero), so that no "nan%" is printed."""
        return f"{self.percent(value):.{digits}g}%" if self.size > 0 else ""

    @property
    def frame_errors(self) -> np.ndarray:
        """(M,) the worst joint's error at each frame."""
        return self.errors.max(axis=1)

    @property
    def joint_errors(self) -> np.ndarray:
        """(J,) each joint's worst error over the frames."""
        return self.errors.max(axis=0)

    @property
    def worst_joint(self) -> str:
        """Name of the joint with the largest error."""
        return self.animation.names[int(np.argmax(self.joint_errors))]

    @property
    def worst_frame(self) -> int:
        """File frame number of the largest error."""
        return int(self.frames[int(np.argmax(self.frame_errors))])

    def summary(self) -> str:
        """One line: keys kept, max and mean error (file units and % of height)."""
        n = self.frames.size
        extra = f" ({self.breakdowns.size} breakdowns)" if self.breakdowns.size else ""
        return (f"{self.keyframes.size} keys of {n} frames{extra}: {self.error_text()}; "
                f"linear in-betweens: max {self.linear_max_error:.4g}, mean "
                f"{self.linear_mean_error:.4g}")

    @property
    def moved(self) -> int:
        """How many of the given keys the refinement moved (0 without refinement)."""
        if self.given is None or not self.refined:
            return 0
        kept = self.keyframes if not self.breakdowns.size else np.setdiff1d(
            self.keyframes, self.breakdowns)
        return int(np.count_nonzero(kept != self.given))

    @property
    def fitted_as(self) -> str:
        """How the curves were fitted, e.g. ``"quaternion rotations, continuous tangents"``
        (and, after a refinement, how many keys it moved)."""
        text = f"{self.rotations} rotations, {self.curves.tangents} tangents"
        if self.refined:
            text += (f", {self.moved} of {self.given.size} keys moved by up to "
                     f"{self.refined} frames to lower the playback error")
        return text

    def error_text(self) -> str:
        """``"max error 0.19 (1.03% of height, Chest at frame 32), mean 0.058 (0.323%)"``
        (the percentages left out for a skeleton without a height)."""
        top, mean = self.percent_text(self.max_error), self.percent_text(self.mean_error)
        return (f"max error {self.max_error:.4g} ({top + ' of height, ' if top else ''}"
                f"{self.worst_joint} at frame {self.worst_frame}), mean "
                f"{self.mean_error:.4g}{f' ({mean})' if mean else ''}")

    def __repr__(self) -> str:
        return (f"Reduction({self.keyframes.size} keys, frames {self.frames[0]}.."
                f"{self.frames[-1]}, max error {self.max_error:.4g}, mean "
                f"{self.mean_error:.4g})")
