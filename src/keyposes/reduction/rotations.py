"""A reduction's rotations: Euler channels as unit-quaternion curves and back, Euler filters.

Conventions as :mod:`keyposes.animation`: a joint's rotation channels in channel order are an
intrinsic product (``Zrotation Xrotation Yrotation`` is ``R = Rz Rx Ry``, scipy's ``"ZXY"``),
angles in degrees, quaternions scalar-last ``(x, y, z, w)``.

* A joint is fitted as a **quaternion curve** when its rotation channels are one axis (a
  hinge: a cubic through quaternions about one axis stays about that axis, so the channel
  gives it back exactly) or three with no axis repeated next to itself (``ZXY``, ``ZXZ``,
  any order scipy reads); other layouts (two rotation channels, ``XXY``, more than three)
  keep per-channel Euler curves, since a quaternion between their keys may not be a pose
  their channels can hold.
* The **Euler filter** (:func:`euler_filter`) makes each frame's three angles the
  equivalent closest to the previous frame's: the other Euler solution of the same rotation
  (``(a + 180, 180 - b, c + 180)`` for three different axes, ``(a + 180, -b, c + 180)`` for
  ``ZXZ``-like orders) where that is nearer, and multiples of 360 degrees, so no key flips
  by 360 degrees or across the lock.
* Back to channels (:func:`euler_near`): each frame's angles are the equivalent of the
  rotation nearest a reference (the file's own filtered angles at that frame), so a rebuilt
  BVH keeps the file's angle ranges.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["continuous", "euler_filter", "euler_near", "euler_quaternions",
           "filtered_channels", "fits_quaternion", "quaternion_joints", "rotation_columns"]


def rotation_columns(animation) -> list[tuple[int, list[int], str]]:
    """Per joint with rotation channels: (joint index, its rotation columns in channel order,
    their axes, e.g. ``"ZXY"``)."""
    out, col = [], 0
    for j, chans in enumerate(animation.channels):
        cols, axes = [], ""
        for c in chans:
            if c.lower().endswith("rotation"):
                cols.append(col)
                axes += c[0].upper()
            col += 1
        if cols:
            out.append((j, cols, axes))
    return out


def fits_quaternion(axes: str) -> bool:
    """Whether a joint with these rotation axes is fitted as a quaternion curve."""
    return len(axes) == 1 or (len(axes) == 3 and axes[0] != axes[1] and axes[1] != axes[2])


def euler_quaternions(axes: str, degrees: np.ndarray) -> np.ndarray:
    """Unit quaternions (M, 4), scalar-last, of intrinsic Euler angles (M, len(axes))."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler(axes.upper(), degrees, degrees=True).as_quat()


def continuous(q: np.ndarray) -> np.ndarray:
    """Quaternions (M, 4) with signs flipped so that neighbours lie in one hemisphere (the
    first kept as it is)."""
    if q.shape[0] < 2:
        return q.copy()
    flip = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    return q * np.concatenate([[1.0], np.cumprod(flip)])[:, None]


def _other_solution(axes: str, e: np.ndarray) -> np.ndarray:
    """The other Euler triple of the same rotations (three-axis orders)."""
    a, b, c = e[:, 0], e[:, 1], e[:, 2]
    middle = 180.0 - b if axes[0] != axes[2] else -b
    return np.column_stack([a + 180.0, middle, c + 180.0])


def _wrapped(d: np.ndarray) -> np.ndarray:
    """Angle differences in degrees folded into [-180, 180)."""
    return (d + 180.0) % 360.0 - 180.0


def _shifted_near(e: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """e moved by multiples of 360 degrees, channel by channel, nearest reference."""
    return reference + _wrapped(e - reference)


def euler_filter(axes: str, angles: np.ndarray) -> np.ndarray:
    """Angles (M, n) made continuous in time without changing a single pose.

    360-degree steps are unwrapped on every channel; for a three-axis order (:func:`
    fits_quaternion`), a frame whose other Euler solution lies nearer the previous frame takes
    it (the flips an exporter makes across the lock: ``(a, b, c)`` and ``(a + 180, 180 - b,
    c + 180)`` are one pose). Of the two ways to do that, the one that changes fewer frames
    (a take whose first frame is a T-pose on the other solution keeps the rest as it is);
    unwrapped from the first frame kept as the file has it, which keeps its values.
    """
    e = np.asarray(angles, dtype=np.float64)
    anchor = 0
    if e.shape[1] == 3 and fits_quaternion(axes) and e.shape[0] > 1:
        other = _other_solution(axes, e)
        # Distances are invariant under taking the other solution of both frames, so
        # whether frame f flips relative to frame f-1 can be read from the raw angles, and
        # the branch of frame f is the parity of the flips so far.
        same = (_wrapped(e[1:] - e[:-1]) ** 2).sum(axis=1)
        cross = (_wrapped(other[1:] - e[:-1]) ** 2).sum(axis=1)
        parity = np.concatenate([[False], np.cumsum(cross < same) % 2 == 1])
        if 2 * parity.sum() > parity.size:  # keep most frames as the file has them
            parity = ~parity
        e = np.where(parity[:, None], other, e)
        anchor = int(np.argmin(parity))  # the first frame kept as the file has it
    out = np.unwrap(e, period=360.0, axis=0)
    if out.shape[0]:  # that frame keeps its own values (not a multiple of 360 off)
        out -= 360.0 * np.round((out[anchor] - e[anchor]) / 360.0)
    return out


def euler_near(axes: str, q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Euler angles (M, len(axes)) in degrees of unit quaternions q (M, 4), each frame the
    equivalent (other solution, multiples of 360) nearest `reference` (M, len(axes)).

    One-axis joints read the angle about their axis (exact for quaternions about it); three
    axes as scipy's ``as_euler`` (at the lock itself the split between the outer two angles
    is scipy's, the pose is the same)."""
    if len(axes) == 1:
        i = "XYZ".index(axes)
        theta = np.rad2deg(2.0 * np.arctan2(q[:, i], q[:, 3]))[:, None]
        return _shifted_near(theta, reference)
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "Gimbal lock detected": same pose
        e = Rotation.from_quat(q).as_euler(axes.upper(), degrees=True)
    one = _shifted_near(e, reference)
    two = _shifted_near(_other_solution(axes, e), reference)
    nearer = ((two - reference) ** 2).sum(axis=1) < ((one - reference) ** 2).sum(axis=1)
    return np.where(nearer[:, None], two, one)


def filtered_channels(animation, motion: np.ndarray) -> np.ndarray:
    """Channel values with every joint's rotation channels Euler-filtered (unwrapped, and
    three-axis joints kept on one Euler solution); positions as they are."""
    values = motion.copy()
    for _j, cols, axes in rotation_columns(animation):
        values[:, cols] = euler_filter(axes, motion[:, cols])
    return values


def quaternion_joints(animation, values: np.ndarray):
    """(joint, rotation columns, axes, hemisphere-continuous local quaternions (M, 4)) of the
    joints fitted as quaternion curves."""
    return [(j, cols, axes, continuous(euler_quaternions(axes, values[:, cols])))
            for j, cols, axes in rotation_columns(animation) if fits_quaternion(axes)]
