"""The skeleton playback error: how far the joints stray when an engine plays two keys back.

Between keys i and j each joint's local rotation is slerped (quaternions in any sign: the
shorter way round), the root position is lerped, and forward kinematics through the
skeleton's offsets rebuilds every joint; an in-between frame's error combines the rebuilt
joints' distances from the real ones, an interval's error is the largest or the mean over its
in-between frames (docs/definitions.md, Errors: skeleton playback error). One kernel module
(:mod:`keyposes._kernels.skeleton`) computes it for the selection (:func:`skeleton_error_table`),
the batch entry (:func:`keyposes.analyze_many`) and the reduction
(:func:`skeleton_playback_errors`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from keyposes._kernels.skeleton import (
    FRAME_MAX,
    FRAME_MEAN,
    JOINT_MEAN,
    JOINT_NORM,
    JOINT_SUM,
    playback_errors,
    scratch,
    skeleton_table,
)
from keyposes._validation import check_choice, check_keyframes
from keyposes._validation_many import (
    as_real_array,
    check_offsets,
    check_parents,
    unit_quaternions,
)

__all__ = ["Skeleton", "skeleton_error_table", "skeleton_parts", "skeleton_playback_errors"]

#: How an in-between frame's joint distances are combined (the first the default).
JOINTS = {"norm": JOINT_NORM, "mean": JOINT_MEAN, "sum": JOINT_SUM}
#: How an interval's in-between frame errors are combined (the first the default).
INTERVALS = {"max": FRAME_MAX, "mean": FRAME_MEAN}


@dataclass(frozen=True)
class Skeleton:
    """A skeleton's shape: ``offsets`` (J, 3) from each joint's parent and ``parents`` (J,)
    (-1 for joint 0, the root; every other joint's parent an earlier joint)."""

    offsets: np.ndarray
    parents: np.ndarray
    names: tuple[str, ...] | None = None

    @property
    def n_joints(self) -> int:
        return int(self.parents.shape[0])


def modes(interval: str, joints: str) -> tuple[int, int]:
    """The kernel's (joint mode, frame mode) for the public names (checked)."""
    check_choice(interval, "interval", tuple(INTERVALS))
    check_choice(joints, "joints", tuple(JOINTS))
    return JOINTS[joints], INTERVALS[interval]


def check_skeleton(offsets, parents, n_joints: int, names=None) -> Skeleton:
    """A validated :class:`Skeleton` of ``n_joints`` joints."""
    if offsets is None or parents is None:
        raise TypeError("offsets and parents must be given with an array of rotations (or "
                        "pass an Animation, which holds them)")
    return Skeleton(check_offsets(offsets, n_joints), check_parents(parents, n_joints, names),
                    names)


def local_rotations(animation) -> np.ndarray:
    """Local joint rotations (N, J, 4) of an Animation, scalar-last: each joint's global
    rotation seen from its parent's (``conj(G_parent) * G_joint``)."""
    g = animation.rotations
    p = np.asarray(animation.parents)
    local = g.copy()
    kid = np.flatnonzero(p >= 0)
    a = g[:, p[kid]] * np.array([-1.0, -1.0, -1.0, 1.0])  # conjugate of the parent's
    b = g[:, kid]
    ax, ay, az, aw = (a[..., c] for c in range(4))
    bx, by, bz, bw = (b[..., c] for c in range(4))
    local[:, kid, 0] = aw * bx + ax * bw + ay * bz - az * by
    local[:, kid, 1] = aw * by - ax * bz + ay * bw + az * bx
    local[:, kid, 2] = aw * bz + ax * by - ay * bx + az * bw
    local[:, kid, 3] = aw * bw - ax * bx - ay * by - az * bz
    return local


def skeleton_parts(animation) -> tuple[np.ndarray, np.ndarray, Skeleton]:
    """(local rotations (N, J, 4), root positions (N, 3), Skeleton) of an Animation.

    Raises a ValueError for a skeleton the playback error cannot rebuild: more than one root,
    or position channels on a joint other than the root (only the root's translation is
    interpolated).
    """
    names = tuple(animation.names)
    parents = check_parents(animation.parents, len(names), names)
    for b, chans in enumerate(animation.channels):
        if b and any("position" in c.lower() for c in chans):
            raise ValueError(f"the skeleton error interpolates the root's translation only; "
                             f"joint {b} ({names[b]!r}) has position channels "
                             f"({', '.join(c for c in chans if 'position' in c.lower())})")
    skel = Skeleton(np.ascontiguousarray(animation.offsets, dtype=np.float64), parents, names)
    root = np.ascontiguousarray(animation.positions[:, 0], dtype=np.float64)
    return np.ascontiguousarray(local_rotations(animation)), root, skel


def skeleton_inputs(rotations, root_positions, offsets, parents, scalar_first=False):
    """(lq (N, J, 4) unit, root (N, 3), Skeleton) from an Animation or arrays, checked."""
    if hasattr(rotations, "channels") and hasattr(rotations, "parents"):
        if root_positions is not None or offsets is not None or parents is not None:
            raise ValueError("root_positions, offsets and parents must not be given with an "
                             "Animation; it holds them")
        return skeleton_parts(rotations)
    lq = as_real_array(rotations, "rotations", shape_hint="of local quaternions (N, J, 4)")
    if lq.ndim != 3 or lq.shape[-1] != 4:
        raise ValueError(f"rotations must be local quaternions of shape (N, J, 4), got shape "
                         f"{lq.shape}")
    n, n_j = lq.shape[:2]
    if n < 2:
        raise ValueError(f"rotations must cover at least 2 frames, got shape {lq.shape}")
    if not np.isfinite(lq).all():
        f, b = (int(v) for v in np.argwhere(~np.isfinite(lq))[0][:2])
        raise ValueError(f"rotations must be finite; frame {f}, joint {b} is {lq[f, b]}")
    skel = check_skeleton(offsets, parents, n_j)
    lq = unit_quaternions(lq, "rotations", scalar_first=scalar_first)
    root = check_root(root_positions, n)
    return lq, root, skel


def check_root(root_positions, n: int) -> np.ndarray:
    """Root positions (N, 3), finite (zeros when None: a skeleton rooted in place)."""
    if root_positions is None:
        return np.zeros((n, 3))
    root = as_real_array(root_positions, "root_positions", shape_hint="of shape (N, 3)")
    if root.shape != (n, 3):
        raise ValueError(f"root_positions must have shape (N, 3) = ({n}, 3), one position per "
                         f"frame, got {root.shape}")
    if not np.isfinite(root).all():
        f = int(np.argwhere(~np.isfinite(root))[0][0])
        raise ValueError(f"root_positions must be finite; frame {f} is {root[f].tolist()}")
    return root


def skeleton_error_table(rotations, root_positions=None, offsets=None, parents=None, *,
                         interval: str = "max", joints: str = "norm",
                         scalar_first: bool = False) -> np.ndarray:
    """Error table of skeleton playback: interpolate local rotations, rebuild, measure.

    ``E[i, j]`` combines, over the in-between frames i < f < j, how far the joints rebuilt
    from the keys i and j lie from the real ones: each joint's local rotation slerped
    between the keys (in either sign: the shorter way round), the root position lerped,
    forward kinematics through the offsets. This is what a player shows between two linear
    (slerp) keys. ``salient_poses(E)`` then chooses the keys whose playback stays closest.

    Parameters
    ----------
    rotations : Animation or array_like of shape (N, J, 4)
        Local joint rotations as quaternions (scalar-last ``(x, y, z, w)`` unless
        `scalar_first`), any length but 0 and any sign; or an
        :class:`~keyposes.Animation` (from :func:`~keyposes.load_bvh`), which gives all four
        inputs (position channels only on its root).
    root_positions : array_like of shape (N, 3), optional
        Position of joint 0 in every frame. Default: zeros (the root in place).
    offsets : array_like of shape (J, 3)
        Each joint's offset from its parent in the parent's frame (row 0 is not used).
    parents : array_like of int, shape (J,)
        Each joint's parent: -1 for joint 0, an earlier joint for every other.
    interval : {"max", "mean"}
        An interval's error: the largest or the mean over its in-between frames.
    joints : {"norm", "mean", "sum"}
        A frame's error from its joints' distances: the root of their sum of squares (the
        distance of all joint positions as one curve, as ``error_table`` measures them),
        their mean, or their sum.
    scalar_first : bool
        Quaternions given as ``(w, x, y, z)``.

    Returns
    -------
    ndarray of shape (N, N), float64
        ``E[i, j]`` for ``j - i >= 2`` in the units of the offsets; zeros elsewhere.

    Raises
    ------
    TypeError, ValueError
        For non-real or non-finite input, wrong shapes, a quaternion of zero length (naming
        its frame and joint), parents that do not form one tree listed parents first (naming
        the joint), an unknown `interval` or `joints`.

    Notes
    -----
    O(N^3 J / 6) time, O(N J) memory besides the table. The slerp weights of the equally
    spaced in-betweens come from a recurrence (no sine per frame), and leaf joints' rotations
    are not interpolated (they move no joint).

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, np.pi / 2, 5)              # an arm turning at constant speed,
    >>> q = np.zeros((5, 2, 4)); q[..., 3] = 1        # then stopping at frame 2
    >>> q[:, 0, 2], q[:, 0, 3] = np.sin(t / 2), np.cos(t / 2)
    >>> E = keyposes.skeleton_error_table(q, offsets=[[0, 0, 0], [1, 0, 0]], parents=[-1, 0])
    >>> float(abs(E).max()) < 1e-12                   # slerp plays it back exactly
    True
    >>> q[3:] = q[2]
    >>> E = keyposes.skeleton_error_table(q, offsets=[[0, 0, 0], [1, 0, 0]], parents=[-1, 0])
    >>> bool(E[0, 4] > 0), float(E[0, 2]) < 1e-12
    (True, True)
    """
    joint_mode, frame_mode = modes(interval, joints)
    lq, root, skel = skeleton_inputs(rotations, root_positions, offsets, parents,
                                     scalar_first)
    n, n_j = lq.shape[:2]
    E = np.zeros((n, n))
    skeleton_table(lq, root, skel.offsets, skel.parents, joint_mode, frame_mode, E,
                   scratch(n, n_j), False)
    return E


def skeleton_playback_errors(rotations, keyframes, root_positions=None, offsets=None,
                             parents=None, *, scalar_first: bool = False) -> np.ndarray:
    """Each joint's distance from its real position when only `keyframes` are played back.

    The playback of :func:`skeleton_error_table`: between consecutive keys every joint's
    local rotation is slerped and the root lerped; forward kinematics rebuilds the joints.

    Parameters
    ----------
    rotations, root_positions, offsets, parents, scalar_first
        As in :func:`skeleton_error_table`.
    keyframes : array_like of int
        Frames kept, strictly increasing, the first 0 and the last N - 1.

    Returns
    -------
    ndarray of shape (N, J), float64
        ``out[f, b]``: joint b's distance at frame f (0 at the keys).

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> q = np.zeros((5, 2, 4)); q[..., 3] = 1
    >>> q[2, 0] = [0, 0, np.sin(0.5), np.cos(0.5)]     # the arm swings out at frame 2
    >>> d = keyposes.skeleton_playback_errors(q, [0, 4], offsets=[[0, 0, 0], [1, 0, 0]],
    ...                                       parents=[-1, 0])
    >>> d.shape, bool(d[2, 1] > 0.9), float(d[2, 0])
    ((5, 2), True, 0.0)
    """
    lq, root, skel = skeleton_inputs(rotations, root_positions, offsets, parents,
                                     scalar_first)
    n, n_j = lq.shape[:2]
    keys = check_keyframes(keyframes, n)
    if keys[0] != 0 or keys[-1] != n - 1:
        raise ValueError(f"keyframes must start at frame 0 and end at the last frame {n - 1}, "
                         f"got {keys[0]}..{keys[-1]}")
    out = np.zeros((n, n_j))
    playback_errors(lq, root, skel.offsets, skel.parents, keys, out)
    return out
