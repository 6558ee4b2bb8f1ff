"""Skeleton animations: the :class:`Animation` record, forward kinematics, joints by name.

Conventions (those of BVH files, see :mod:`keyposes.io.bvh`):

* Channel values appear in each row in the order the channels are declared, joint by joint.
  Angles are in degrees.
* A joint's local rotation is the **intrinsic** product of its rotation channels in channel
  order: channels ``Zrotation Xrotation Yrotation`` mean ``R = Rz @ Rx @ Ry``. Any order, and
  different orders on different joints, are allowed.
* Position channels replace the matching component of the joint's offset (on any joint, not
  only the root).
* Global rotation = parent's global rotation times the local one; global position = parent's
  global position + parent's global rotation applied to the local offset.

Quaternions are scalar-last ``(x, y, z, w)``, as in :class:`scipy.spatial.transform.Rotation`.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from keyposes._rotations import qmul_c, qrotate_c
from keyposes._validation import as_float_array
from keyposes.exceptions import JointNameError

__all__ = ["CHANNELS", "Animation", "find_joint", "forward_kinematics", "resolve_joints"]

#: Channel name (lower case) -> (kind, axis): kind "pos" or "rot", axis 0, 1, 2 for x, y, z.
CHANNELS = {
    "xposition": ("pos", 0),
    "yposition": ("pos", 1),
    "zposition": ("pos", 2),
    "xrotation": ("rot", 0),
    "yrotation": ("rot", 1),
    "zrotation": ("rot", 2),
}


@dataclass(frozen=True, eq=False)
class Animation:
    """A skeleton animation: hierarchy, channel data and forward-kinematics results.

    Attributes
    ----------
    names : tuple of str
        Joint names in file order (``End Site`` entries excluded), length J.
    parents : ndarray of int64, shape (J,)
        Index of each joint's parent, -1 for a root. Parents precede their children.
    offsets : ndarray of float64, shape (J, 3)
        The ``OFFSET`` of each joint from its parent, in the file's units.
    channels : tuple of tuple of str
        Each joint's channel names in file order (e.g. ``("Zrotation", "Xrotation",
        "Yrotation")``).
    frame_time : float
        Seconds per frame (``Frame Time`` in the file).
    motion : ndarray of float64, shape (N, C)
        The raw channel values, one row per frame (angles in degrees).
    positions : ndarray of float64, shape (N, J, 3)
        Global joint positions for every frame.
    rotations : ndarray of float64, shape (N, J, 4)
        Global joint rotations as unit quaternions, scalar-last ``(x, y, z, w)``.
    end_sites : tuple of (int, ndarray)
        ``(parent joint index, offset)`` of each ``End Site``.
    source : str
        Where the animation came from (a path, or ``"<bytes>"``).
    """

    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    frame_time: float
    motion: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    rotations: np.ndarray = field(repr=False)
    end_sites: tuple = field(default=(), repr=False)
    source: str = "<bytes>"

    @property
    def fps(self) -> float:
        """Frames per second, ``1 / frame_time``."""
        return 1.0 / self.frame_time

    @property
    def n_frames(self) -> int:
        """Number of frames N."""
        return int(self.positions.shape[0])

    @property
    def n_joints(self) -> int:
        """Number of joints J (end sites excluded)."""
        return len(self.names)

    @property
    def n_channels(self) -> int:
        """Number of channels C (columns of :attr:`motion`)."""
        return sum(len(c) for c in self.channels)

    def joint_index(self, name: str) -> int:
        """Index of the joint called `name`.

        Raises
        ------
        ValueError
            If no joint has that name; the message suggests the closest names.
        """
        return int(resolve_joints(self, [name], "name")[0])

    def with_motion(self, motion) -> Animation:
        """The same skeleton with new channel values; forward kinematics is run again.

        Parameters
        ----------
        motion : array_like, shape (M, C)
            Channel values, one row per frame, in the order of :attr:`channels` (angles in
            degrees); M may differ from :attr:`n_frames`.

        Returns
        -------
        Animation
            Same names, parents, offsets, channels, frame time, end sites and source.

        Raises
        ------
        ValueError, TypeError
            For a motion that is not a finite real (M, C) array, or whose forward kinematics
            leaves the float range.

        Examples
        --------
        >>> import keyposes
        >>> anim = keyposes.sample("jumps")
        >>> again = anim.with_motion(anim.motion[::2])
        >>> again.n_frames, bool(abs(again.positions - anim.positions[::2]).max() < 1e-9)
        (1376, True)
        """
        motion = as_float_array(motion, "motion", 2, shape_hint="of shape (M, C)")
        if motion.shape[1] != self.n_channels:
            raise ValueError(f"motion must have one column per channel ({self.n_channels}), "
                             f"got shape {motion.shape}")
        positions, rotations = forward_kinematics(self.parents, self.offsets, self.channels,
                                                  motion)
        bad = ~(np.isfinite(positions).all(axis=(1, 2)) & np.isfinite(rotations).all(axis=(1, 2)))
        if bad.any():
            raise ValueError(f"motion must give finite joint positions; row {int(bad.argmax())} "
                             "overflows the float range in forward kinematics")
        return dataclasses.replace(self, motion=motion, positions=positions,
                                   rotations=rotations)

    def rest_positions(self) -> np.ndarray:
        """Global joint positions of the rest pose (all channels zero, OFFSETs only).

        Returns
        -------
        ndarray of float64, shape (J, 3)
        """
        rest = np.zeros((self.n_joints, 3))
        for j, p in enumerate(self.parents):
            rest[j] = self.offsets[j] if p < 0 else rest[p] + self.offsets[j]
        return rest

    def size(self) -> float:
        """The skeleton's size: the largest extent of its rest pose along x, y or z.

        For a skeleton standing in its rest pose this is its height (end sites included).
        Returns 0.0 for a skeleton without offsets.
        """
        rest = self.rest_positions()
        pts = [rest] + [rest[p] + off for p, off in self.end_sites]
        pts = np.vstack(pts)
        return float(np.max(pts.max(axis=0) - pts.min(axis=0)))

    def __repr__(self) -> str:
        return (
            f"Animation({self.n_frames} frames, {self.n_joints} joints, "
            f"{self.fps:g} fps, source={self.source!r})"
        )


def resolve_joints(anim: Animation, joints, param: str) -> np.ndarray:
    """Joint indices (int64) for `joints` (names or indices, or one of them); None: all.

    Unknown names raise a ValueError that suggests the closest names; names given twice,
    ambiguous names and indices out of range a ValueError; anything else a TypeError, each
    naming `param`.
    """
    n_j = anim.n_joints
    if joints is None:
        return np.arange(n_j)
    if isinstance(joints, str | int | np.integer):
        joints = [joints]
    out = []
    for item in joints:
        if isinstance(item, str):
            out.append(find_joint(anim.names, item, param))
        elif isinstance(item, int | np.integer) and not isinstance(item, bool):
            if not -n_j <= item < n_j:
                raise ValueError(f"{param} must hold joint indices in {-n_j}..{n_j - 1}, got "
                                 f"{item} (out of range for {n_j} joints)")
            out.append(int(item) % n_j)
        else:
            raise TypeError(f"{param} must hold joint names or indices, got {item!r}")
    if len(set(out)) != len(out):
        raise ValueError(f"{param} must not list a joint twice, got {list(joints)!r}")
    return np.asarray(out, dtype=np.int64)


def find_joint(names: Sequence[str], item: str, param: str = "name", *,
               ignore_case: bool = False) -> int:
    """Index of the joint named ``item`` among ``names``: the one with exactly that name, else
    (``ignore_case``) the one whose name matches ignoring case. The one joint-name matcher of
    the library, the command line and the Blender extension.

    Raises :class:`~keyposes.exceptions.JointNameError` (a ValueError) naming ``param`` when
    no joint or several have the name; it carries the indices of the joints with that name
    and the closest names (``difflib``, then ignoring case, then names containing it).
    """
    names = [str(n) for n in names]
    hits = [i for i, name in enumerate(names) if name == item]
    if not hits and ignore_case:
        hits = [i for i, name in enumerate(names) if name.lower() == item.lower()]
    if len(hits) == 1:
        return hits[0]
    if hits:
        raise JointNameError(f"{param} must name one joint; {len(hits)} joints are named "
                             f"{item!r} (indices {hits}), give the index instead",
                             param=param, name=item, hits=hits)
    close = difflib.get_close_matches(item, names, n=3, cutoff=0.5)
    if not close:
        lower = {name.lower(): name for name in names}
        close = [lower[m] for m in difflib.get_close_matches(item.lower(), list(lower), n=3,
                                                             cutoff=0.5)]
    if not close:
        close = [name for name in names if item.lower() in name.lower()][:3]
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    raise JointNameError(f"{param} must name a joint of the animation, got {item!r}{hint}",
                         param=param, name=item, close=close)


def forward_kinematics(parents, offsets, channels, motion: np.ndarray):
    """Global positions (N, J, 3) and rotations (N, J, 4) from channel values (N, C).

    Parameters
    ----------
    parents : array_like of int, shape (J,)
        Parent of each joint, -1 for a root; parents precede their children.
    offsets : array_like of float, shape (J, 3)
        Each joint's offset from its parent.
    channels : sequence of sequence of str
        Each joint's channel names (``Xposition`` ... ``Zrotation``, any case), in the order
        of the columns of `motion`.
    motion : ndarray of float64, shape (N, C)
        Channel values (angles in degrees), trusted: validated by the caller.

    Returns
    -------
    positions : ndarray of float64, shape (N, J, 3)
    rotations : ndarray of float64, shape (N, J, 4)
        Unit quaternions, scalar-last. Values that overflow come out as inf/NaN (no warning);
        the caller checks.

    Notes
    -----
    Works joint-major on separate component arrays, shape (J, N) each, so that every
    operation is a contiguous vectorised pass; joints of one tree level are processed together.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return _forward_kinematics(np.asarray(parents, dtype=np.int64),
                                   np.asarray(offsets, dtype=np.float64).reshape(-1, 3),
                                   [[c.lower() for c in chans] for chans in channels], motion)


def _local_transforms(offsets, channels, motion):
    """Local offsets (3 arrays (J, N)) and local rotations (4 arrays (J, N))."""
    n = motion.shape[0]
    n_j = offsets.shape[0]
    mt = motion.T  # (C, N) view
    lp = [np.repeat(offsets[:, a, None], n, axis=1) for a in range(3)]
    col = 0
    rot_slots: list[list[tuple[int, int, int]]] = []  # per slot s: (joint, column, axis)
    for j, chans in enumerate(channels):
        s = 0
        for c in chans:
            kind, axis = CHANNELS[c]
            if kind == "pos":
                lp[axis][j] = mt[col]
            else:
                if s == len(rot_slots):
                    rot_slots.append([])
                rot_slots[s].append((j, col, axis))
                s += 1
            col += 1
    # Intrinsic product over each joint's rotation channels, slot by slot.
    lq = [np.zeros((n_j, n)) for _ in range(3)] + [np.ones((n_j, n))]
    for s, slot in enumerate(rot_slots):
        joints = np.array([e[0] for e in slot])
        cols = np.array([e[1] for e in slot])
        axes = np.array([e[2] for e in slot])
        half = np.deg2rad(mt[cols]) * 0.5  # (len(slot), N)
        sin, cos = np.sin(half), np.cos(half)
        if s == 0:
            for a in range(3):
                lq[a][joints[axes == a]] = sin[axes == a]
            lq[3][joints] = cos
        else:
            zero = np.zeros_like(sin)
            b = [np.where(axes[:, None] == a, sin, zero) for a in range(3)] + [cos]
            new = qmul_c(*(c[joints] for c in lq), *b)
            for a in range(4):
                lq[a][joints] = new[a]
    return lp, lq


def _forward_kinematics(parents, offsets, channels, motion):
    n = motion.shape[0]
    n_j = offsets.shape[0]
    lp, lq = _local_transforms(offsets, channels, motion)
    # Global transforms level by level (parents precede children in file order).
    depth = np.zeros(n_j, dtype=np.int64)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    gp = [c.copy() for c in lp]
    gq = [c.copy() for c in lq]
    for d in range(1, int(depth.max()) + 1 if n_j else 0):
        js = np.flatnonzero(depth == d)
        ps = parents[js]
        pq = [c[ps] for c in gq]
        moved = qrotate_c(*pq, *(c[js] for c in lp))
        for a in range(3):
            gp[a][js] = gp[a][ps] + moved[a]
        new = qmul_c(*pq, *(c[js] for c in lq))
        for a in range(4):
            gq[a][js] = new[a]
    norm = np.sqrt(gq[0] ** 2 + gq[1] ** 2 + gq[2] ** 2 + gq[3] ** 2)
    positions = np.empty((n, n_j, 3))
    rotations = np.empty((n, n_j, 4))
    for a in range(3):
        positions[..., a] = gp[a].T
    for a in range(4):
        rotations[..., a] = (gq[a] / norm).T
    return positions, rotations
