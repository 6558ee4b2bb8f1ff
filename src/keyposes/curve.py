"""Curves from animations: joint positions plus rotation locators (docs/definitions.md, Curves).

A :class:`Curve` is what the error table reads: an optional position part (N, D) and any
number of sphere parts (N, 3), each with a weight. :func:`curve_from_animation` builds one
from an :class:`~keyposes.io.bvh.Animation`:

* the **translation part** is the chosen joints' global positions, concatenated per frame
  into an (N, 3J) array;
* each **rotation locator** of joint J is L(f) = R_J(f) o for a fixed offset o (|o| = r) in
  the joint's local frame: a point on a sphere of radius r about the joint that moves with
  the joint's rotation only. Two locators on orthogonal offsets (the default) see every
  rotation; one locator is blind to rotations about its own offset axis.

Cost: the position part costs O(N^2 D) in the error table, but every sphere part costs
O(N^3) with trigonometry, so many locators on long clips are slow. Choose ``rotation_joints``
(a few joints whose rotation matters, e.g. head, hands) and a frame ``step`` accordingly.
"""

from __future__ import annotations

import reprlib
from collections.abc import Sequence

import numpy as np

from keyposes._defaults import CURVE_MODE
from keyposes._defaults import RADIUS_FRACTION as DEFAULT_RADIUS_FRACTION
from keyposes._rotations import as_quaternions, check_seed, locator_offsets, qrotate
from keyposes._validation import (
    as_float_array,
    as_positions,
    check_choice,
    check_frame_numbers,
    check_int,
    check_real,
    sphere_part,
)
from keyposes.animation import Animation, resolve_joints

__all__ = ["Curve", "curve_from_animation", "locator_positions", "locators_from_rotations"]

class Curve:
    """A curve: an optional position part and sphere parts (rotation locators), with weights.

    Parameters
    ----------
    positions : array_like, shape (N, D) or (N,), or None
        The position part (e.g. joint positions concatenated per frame; a 1-D signal is one
        column), or None.
    spheres : sequence of array_like, each of shape (N, 3), or None
        Sphere parts: rows of one part all have the same norm r > 0 (to a relative
        ``SPHERE_RTOL`` = 1e-4, as in :func:`~keyposes.error_table`). None: no sphere parts.
    weights : array_like, shape (P,), optional
        One non-negative weight per part present, the position part first. Default all ones.
    frames : array_like of int, shape (N,), optional
        The file frame number of each row (0-based, increasing). Default ``arange(N)``.
        Given, they say the rows are frames, so a short take of many columns is not taken
        for a transposed array (no warning).
    labels : sequence of str, shape (P,), optional
        A name for each part (for plots and reports).

    Attributes
    ----------
    positions : ndarray of float64, shape (N, D), or None
    spheres : list of ndarray of float64, each (N, 3)
    weights : ndarray of float64, shape (P,)
    frames : ndarray of int64, shape (N,)
    labels : tuple of str

    Examples
    --------
    >>> import numpy as np
    >>> c = Curve(np.zeros((5, 3)), [np.tile([0.0, 0.0, 2.0], (5, 1))], weights=[1.0, 0.5])
    >>> c.n_frames, c.n_parts, c.weights.tolist()
    (5, 2, [1.0, 0.5])
    """

    def __init__(self, positions=None, spheres=(), *, weights=None, frames=None, labels=None):
        if positions is not None:  # frames given say what the rows are: no transposition guess
            positions = as_positions(positions, guess=frames is None)
        if spheres is None:
            spheres = ()
        if isinstance(spheres, np.ndarray) and spheres.ndim == 2:
            raise TypeError(
                "spheres must be a sequence of (N, 3) arrays, got one array; wrap it in a list"
            )
        spheres = [as_float_array(s, f"spheres[{i}]") for i, s in enumerate(spheres)]
        n = None if positions is None else positions.shape[0]
        for i, s in enumerate(spheres):
            if s.ndim != 2 or s.shape[1] != 3:
                raise ValueError(f"spheres[{i}] must have shape (N, 3), got {s.shape}")
            if n is None:
                n = s.shape[0]
            elif s.shape[0] != n:
                raise ValueError(
                    f"spheres[{i}] must have {n} rows (one per frame), got {s.shape[0]}"
                )
            sphere_part(s, f"spheres[{i}]")  # one norm r > 0 (to SPHERE_RTOL), any scale
        if n is None:
            raise ValueError(
                "positions, spheres must give a position part or at least one "
                "sphere part, got neither"
            )
        n_parts = (positions is not None) + len(spheres)
        if weights is None:
            weights = np.ones(n_parts)
        else:
            weights = as_float_array(weights, "weights").ravel()
            if weights.shape != (n_parts,):
                raise ValueError(
                    f"weights must be {n_parts} weights (one per part, positions first), "
                    f"got {weights.size}"
                )
            if (weights < 0).any():
                raise ValueError(f"weights must be non-negative, got {weights}")
        if frames is None:
            frames = np.arange(n, dtype=np.int64)
        else:
            frames = check_frame_numbers(frames, n)
        if labels is None:
            labels = (["positions"] if positions is not None else []) + [
                f"sphere {i}" for i in range(len(spheres))
            ]
        labels = tuple(str(x) for x in labels)
        if len(labels) != n_parts:
            raise ValueError(f"labels must be {n_parts} labels, got {len(labels)}")
        self.positions = positions
        self.spheres = spheres
        self.weights = weights
        self.frames = frames
        self.labels = labels

    @property
    def n_frames(self) -> int:
        """Number of frames N (rows of every part)."""
        return int(self.frames.shape[0])

    @property
    def n_parts(self) -> int:
        """Number of parts P (the position part, if any, plus the sphere parts)."""
        return (self.positions is not None) + len(self.spheres)

    def __repr__(self) -> str:
        d = None if self.positions is None else self.positions.shape[1]
        return (
            f"Curve({self.n_frames} frames, positions D={d}, {len(self.spheres)} sphere "
            f"part(s), frames {self.frames[0]}..{self.frames[-1]})"
        )


def locator_positions(anim: Animation, joint, offset, *, frames=None) -> np.ndarray:
    """Positions of one rotation locator relative to its joint, L(f) = R_J(f) o.

    Parameters
    ----------
    anim : Animation
    joint : str or int
        The joint, by name or index.
    offset : array_like, shape (3,)
        The locator's offset o in the joint's local frame (its norm is the radius r).
    frames : array_like of int, optional
        File frame numbers to evaluate; default all.

    Returns
    -------
    ndarray of float64, shape (N, 3)
        Rows of norm |o|: the locator moves with the joint's rotation only.

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> L = locator_positions(anim, "Head", [2.0, 0.0, 0.0])
    >>> L.shape, bool(abs(np.linalg.norm(L, axis=1) - 2.0).max() < 1e-12)
    ((2752, 3), True)
    """
    (j,) = resolve_joints(anim, [joint], "joint")
    o = as_float_array(offset, "offset").ravel()
    if o.shape != (3,):
        raise ValueError(f"offset must be 3 numbers, got {o.size}")
    if frames is None:
        q = anim.rotations[:, j]
    else:
        idx = np.asarray(frames)
        if idx.ndim != 1 or not (idx.dtype.kind in "iu" or (
                idx.dtype.kind == "f" and np.isfinite(idx).all()
                and (idx == np.round(idx)).all())):
            raise ValueError("frames must be a flat sequence of whole file frame numbers, "
                             f"got {reprlib.repr(frames)}")
        if idx.size and (idx.min() < 0 or idx.max() >= anim.n_frames):
            bad = idx[(idx < 0) | (idx >= anim.n_frames)][0]
            raise ValueError(f"frames must be frames of the animation, 0..{anim.n_frames - 1}, "
                             f"got {bad}")
        q = anim.rotations[idx.astype(np.int64), j]
    return np.ascontiguousarray(qrotate(q, np.broadcast_to(o, q.shape[:-1] + (3,))))


def curve_from_animation(
    anim: Animation,
    *,
    joints: Sequence[str | int] | str | None = None,
    mode: str | None = None,
    rotation_joints: Sequence[str | int] | str | None = None,
    translation_weight: float = 1.0,
    rotation_weight: float | None = None,
    radius: float | None = None,
    locators: str | np.ndarray = "orthogonal",
    seed: int | None = None,
    start: int = 0,
    stop: int | None = None,
    step: int = 1,
) -> Curve:
    """The curve of an animation: joint positions and/or rotation locators.

    Parameters
    ----------
    anim : Animation
        From :func:`keyposes.load_bvh` or :func:`keyposes.sample`.
    joints : sequence of str or int, or str, optional
        Joints (names or indices) whose global positions form the translation part, and, by
        default, that carry rotation locators. Default: all joints.
    mode : {"translation", "both", "rotation"}, optional
        Which parts to build: joint positions, rotation locators, or both (the saliency
        paper's J, L and J + L curves). Default: ``"translation"`` (as the command line;
        ``_defaults.CURVE_MODE``), or ``"both"`` when `rotation_joints`, `rotation_weight`,
        `radius`, `seed` or other `locators` are given. Translation answers a 3,000-frame
        take of 31 joints in seconds; locators cost O(N^3) each (see the notes).
    rotation_joints : sequence of str or int, or str, optional
        Joints that carry locators, if different from `joints` (locators are costly, see the
        notes). Default: the same as `joints`.
    translation_weight, rotation_weight : float, default 1.0
        Weight of the position part and of each sphere part.
    radius : float, optional
        Locator radius r, in the file's units. Default ``0.1 * anim.size()`` (a tenth of the
        skeleton's rest-pose height; 1.0 if the skeleton has no size). Since a sphere part's
        error is r times an angle, r sets how much a rotation counts against a translation.
    locators : {"orthogonal", "random"} or array_like of shape (K, 3), default "orthogonal"
        ``"orthogonal"``: two locators per joint, offsets r * (1, 0, 0) and r * (0, 1, 0) in
        the joint's local frame, so that no rotation is invisible. ``"random"``: one locator
        per joint on a random direction (as in the saliency paper), drawn with `seed`. An
        array: these K offsets (used as given, so their norms are the radii) on every joint;
        then `radius` must not be given.
    seed : int >= 0, optional
        Seed of :func:`numpy.random.default_rng` for ``locators="random"``.
    start, stop, step : int
        Frame range ``range(start, stop, step)`` of the file's frames (default all frames).
        ``step > 1`` subsamples, which cuts the cost of the error table by about ``step**3``.

    Returns
    -------
    Curve
        ``positions`` (N, 3 * len(joints)) or None, ``spheres`` (one (N, 3) array per
        locator), ``weights`` (positions first), ``frames`` (the file's frame numbers) and
        ``labels`` (e.g. ``"Head locator x"``).

    Raises
    ------
    ValueError
        For an unknown joint name (the message suggests the closest names), an empty part
        selection, a bad mode, frame range or weight.

    Notes
    -----
    Error-table cost: O(N^2 D) for the position part (a Gram matrix) but O(N^3) per sphere
    part. Measured on the bundled 2752-frame clip (2 shared cores): the 93-D position part
    takes ~12 s at ``step=1`` and 0.2 s at ``step=4``; one sphere part takes ~1.5 s at
    N = 1000, so ~30 s at N = 2752, and 62 locators (two on each of the 31 joints) would
    take about half an hour (hence no locators by default). Five locator joints (10 parts)
    at ``step=4`` (N = 688) take ~9 s.

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> c = curve_from_animation(anim, rotation_joints=["Head", "LeftHand"], step=4)
    >>> c.positions.shape, len(c.spheres), c.frames[:3].tolist()
    ((688, 93), 4, [0, 4, 8])
    >>> c.labels[:3]
    ('positions', 'Head locator x', 'Head locator y')
    """
    if not isinstance(anim, Animation):
        raise TypeError(f"anim must be an Animation (from load_bvh), got {type(anim).__name__}")
    if mode is None:  # locators only when asked for: they cost O(N^3) each
        asked = not (rotation_joints is None and rotation_weight is None and radius is None
                     and seed is None and isinstance(locators, str) and locators == "orthogonal")
        mode = "both" if asked else CURVE_MODE
    check_choice(mode, "mode", ("both", "translation", "rotation"))
    frames = _frame_range(anim.n_frames, start, stop, step)
    translation_weight = check_real(translation_weight, "translation_weight")
    rotation_weight = 1.0 if rotation_weight is None else check_real(rotation_weight,
                                                                     "rotation_weight")

    seed = check_seed(seed, locators)
    if rotation_joints is not None and mode == "translation":
        raise ValueError("rotation_joints must be None with mode='translation' (which has no "
                         "rotation locators), got joints")
    joint_idx = resolve_joints(anim, joints, "joints")
    rot_idx = (
        joint_idx
        if rotation_joints is None
        else resolve_joints(anim, rotation_joints, "rotation_joints")
    )
    if mode != "rotation" and joint_idx.size == 0:
        raise ValueError("joints must be at least one joint for the translation part, got none")

    positions = None
    if mode != "rotation":
        positions = np.ascontiguousarray(
            anim.positions[frames][:, joint_idx].reshape(frames.size, -1)
        )

    spheres: list[np.ndarray] = []
    labels: list[str] = ["positions"] if positions is not None else []
    if mode != "translation":
        spheres, names = _locators(anim, frames, rot_idx, locators, radius, seed)
        labels += names
    weights = np.array(
        ([float(translation_weight)] if positions is not None else [])
        + [float(rotation_weight)] * len(spheres)
    )
    return Curve(positions, spheres, weights=weights, frames=frames, labels=labels)


def locators_from_rotations(
    rotations,
    *,
    radius: float | None = None,
    locators: str | np.ndarray = "orthogonal",
    seed: int | None = None,
    scalar_first: bool = False,
) -> list[np.ndarray]:
    """Rotation locators from rotations given directly: the sphere parts of a curve.

    What :func:`curve_from_animation` does with a BVH file's joint rotations, for rotations
    from anywhere else (a rig, a simulation, an IMU): each locator is L(f) = R(f) o for a
    fixed offset o, a point on a sphere of radius |o| that moves with the rotation only.

    Parameters
    ----------
    rotations : scipy.spatial.transform.Rotation, sequence of Rotation, or array_like
        One joint's rotations over N frames (a Rotation holding N rotations, or quaternions
        of shape (N, 4)), or J joints' (a sequence of J Rotations of N rotations each, or
        quaternions of shape (N, J, 4)). Quaternions are scalar-last ``(x, y, z, w)`` as in
        scipy (``scalar_first=True`` for ``(w, x, y, z)``) and are normalised; rotation
        matrices go in as ``Rotation.from_matrix(m)``.
    radius : float > 0, optional
        Locator radius r; default 1.0. A sphere part's error is r times an angle (radians at
        r = 1), so r sets how much a rotation counts against the positions' units.
    locators : {"orthogonal", "random"} or array_like of shape (K, 3), default "orthogonal"
        As in :func:`curve_from_animation`: two offsets r (1, 0, 0) and r (0, 1, 0) per joint
        (no rotation is invisible), one random direction per joint (drawn with `seed`), or
        these K offsets on every joint (their norms are the radii; `radius` not given).
    seed : int >= 0, optional
        Seed of :func:`numpy.random.default_rng` for ``locators="random"``.
    scalar_first : bool, default False
        Quaternion arrays are ``(w, x, y, z)``.

    Returns
    -------
    list of ndarray of float64, each of shape (N, 3)
        The sphere parts, joint by joint and, within a joint, offset by offset: pass them as
        ``spheres=`` to :func:`keyposes.error_table` or :func:`keyposes.analyze`, or to
        :class:`Curve`.

    Raises
    ------
    TypeError
        `rotations` is not a Rotation, a sequence of them, or an array of real numbers.
    ValueError
        Quaternions of the wrong shape, non-finite or of zero norm; fewer than 2 frames;
        Rotations of different lengths; a bad `radius`, `locators` or `seed`.

    Examples
    --------
    A turn of 90 degrees about z that holds still halfway (frames 19 to 40): the optimal
    4 keyframes are the hold's ends.

    >>> import numpy as np, keyposes
    >>> from scipy.spatial.transform import Rotation
    >>> angle = np.concatenate([np.linspace(0, 45, 20), np.full(20, 45.0),
    ...                         np.linspace(45, 90, 20)])
    >>> turn = Rotation.from_euler("z", angle[:, None], degrees=True)  # 60 rotations
    >>> spheres = keyposes.locators_from_rotations(turn)
    >>> len(spheres), spheres[0].shape
    (2, (60, 3))
    >>> keyposes.salient_poses(keyposes.error_table(None, spheres)).keyframes(4).tolist()
    [0, 19, 40, 59]
    """
    q = as_quaternions(rotations, scalar_first)
    seed = check_seed(seed, locators)
    if isinstance(locators, str) and radius is None:
        radius = 1.0
    offsets, _ = locator_offsets(locators, radius, seed, q.shape[1])
    return [np.ascontiguousarray(qrotate(q[:, j], np.broadcast_to(off, (q.shape[0], 3))))
            for j in range(q.shape[1]) for off in offsets[j]]


def _frame_range(n_all: int, start, stop, step) -> np.ndarray:
    """The file frames ``range(start, stop, step)``, checked against the file's n_all frames."""
    start = check_int(start, "start")
    step = check_int(step, "step", 1)
    stop = n_all if stop is None else check_int(stop, "stop")
    if not 0 <= start < n_all:
        raise ValueError(f"start must be in 0 <= start < {n_all} (the file's frames), got {start}")
    if not start < stop <= n_all:
        raise ValueError(f"stop must be in {start} < stop <= {n_all}, got {stop}")
    frames = np.arange(start, stop, step, dtype=np.int64)
    if frames.size < 2:
        raise ValueError(
            f"start, stop, step: the range selects {frames.size} frame(s); at least 2 needed"
        )
    return frames


def _locators(anim, frames, rot_idx, locators, radius, seed):
    """The sphere parts of the locators on joints ``rot_idx`` at ``frames``, and labels."""
    if rot_idx.size == 0:
        raise ValueError(
            "rotation_joints must be at least one joint for the rotation locators, got none"
        )
    offsets, names = _locator_offsets(anim, locators, radius, seed, rot_idx.size)
    rot = anim.rotations[frames]
    spheres, labels = [], []
    for k, j in enumerate(rot_idx):
        q = rot[:, j]
        for off, suffix in zip(offsets[k], names, strict=True):
            u = qrotate(q, np.broadcast_to(off, (frames.size, 3)))
            spheres.append(np.ascontiguousarray(u))
            labels.append(f"{anim.names[j]} locator {suffix}")
    return spheres, labels


def _locator_offsets(anim, locators, radius, seed, n_joints):
    """Per chosen joint, the locator offsets (n_joints, K, 3), and K suffixes for labels;
    the default radius is a tenth of the skeleton's height."""
    if isinstance(locators, str) and radius is None:
        size = anim.size()
        radius = DEFAULT_RADIUS_FRACTION * size if size > 0 else 1.0
    return locator_offsets(locators, radius, seed, n_joints)
