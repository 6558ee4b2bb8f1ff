"""Reduce an animation to keys: fit every file channel (or each joint's rotation as a
quaternion curve), rebuild the motion, measure the loss."""

from __future__ import annotations

import warnings

import numpy as np

from keyposes._defaults import (
    GIMBAL_BAD_FIT,
    GIMBAL_MARGIN,
    REDUCE_TANGENTS,
    ROTATION_FORMS,
)
from keyposes._validation import check_choice, check_int, check_keyframes, check_tolerance
from keyposes.animation import Animation
from keyposes.reduction.fit import KeyCurves, check_tangents, fit_keys
from keyposes.reduction.refine import Playback, refine_rows
from keyposes.reduction.result import BreakdownWarning, GimbalLockWarning, Reduction
from keyposes.reduction.rotations import (
    euler_near,
    filtered_channels,
    quaternion_joints,
    rotation_columns,
)

__all__ = ["BreakdownWarning", "GimbalLockWarning", "Reduction", "reduce"]

#: Frames either side of a key at which the Euler view's slopes are read off the quaternion
#: curve (a one-sided difference; the rounding it adds is ~1e-12 / EPS degrees per frame).
EULER_VIEW_STEP = 1e-4


def reduce(animation: Animation, keyframes, *, tangents: str = REDUCE_TANGENTS,
           breakdowns: float | None = None, rotations: str = ROTATION_FORMS[0],
           refine: int = 0) -> Reduction:
    """Keep only the keyframes of an animation, fit cubic in-betweens, measure what is lost.

    Position channels (the root's) are fitted by :func:`fit_keys` through their values at
    the keys. Each joint's rotation is, by default, fitted as a unit-quaternion curve: its
    local rotations at every frame (from its Euler channels, signs made continuous) are
    fitted component by component with the same keys and tangent mode, and the curve played
    is their cubic normalised (what glTF ``CUBICSPLINE`` rotations and Blender quaternion
    F-curves play; no gimbal lock). ``rotations="euler"`` fits the Euler channels one by one
    instead (Euler-filtered first: unwrapped, no flip to the other solution), for rigs keyed
    in Euler angles. Either way the rebuilt motion goes through the same forward kinematics
    as the file and its joint positions are compared with the original's; its channel values
    (:attr:`Reduction.reconstructed`) are Euler angles in the file's own orders, per frame.

    Parameters
    ----------
    animation : Animation
        From :func:`keyposes.load_bvh` or :func:`keyposes.sample`.
    keyframes : array_like of int
        File frame numbers to keep, strictly increasing, at least 2 (e.g.
        ``analyze(...).keyframes(k)``). The reduction covers the frames from the first to the
        last key.
    tangents : {"broken", "continuous", "linear"}
        As in :func:`fit_keys`; default ``"broken"`` (independent in- and out-slopes per
        segment), which measured closer than continuous tangents on every take and k of
        ``benchmarks/bench_reduce.py``. With broken tangents a segment's curves depend on
        its two keys only. ``"linear"``: linear keys, the root's position lerped and each
        quaternion joint's rotation **slerped** between the keys (what glTF ``LINEAR``
        samplers play): the playback :func:`~keyposes.skeleton_error_table` scores, so keys
        chosen by ``salient_poses(skeleton_error_table(animation))`` are the optimal linear
        keys of this reduction (its largest frame error, all joints together, is C_k).
    rotations : {"quaternion", "euler"}
        ``"quaternion"`` (default): each joint's rotation as a quaternion curve (joints with
        one rotation channel, or three with no axis repeated next to itself; others, e.g.
        two rotation channels, keep Euler curves: see :mod:`keyposes.reduction.rotations`);
        the curves are in :attr:`Reduction.quaternions`. ``"euler"``: every rotation
        channel its own cubic.
    breakdowns : float, optional
        A tolerance on the joint-position error, in file units (for a percentage of the
        skeleton's height use ``p / 100 * animation.size()``). Then, as long as a stretch
        between keys has a frame further off than this, its worst frame becomes a key (a
        *breakdown*), until every frame is within it or every frame above it is a key (the
        pass ends: each round adds a frame). Default: no breakdowns.
    refine : int
        Frames each key may move by to lower the reduction's own error (broken tangents
        only; the first and last key stay): the minimax DP over the key sets with key i
        within `refine` frames of where it is, scored by this reduction's playback error on
        each interval (exact there: with broken tangents an interval's curves depend on its
        two keys alone), repeated around the new keys while the max error drops; then the
        same with the summed error, the max held (see :mod:`keyposes.reduction.refine`).
        Never worse than the keys given (they are one of the sets searched). Default 0:
        the keys as given. ``keyposes reduce`` refines by default
        (``_defaults.REDUCE_REFINE`` = 10 frames). Runs before the breakdowns.

    Returns
    -------
    Reduction
        ``.curves``, ``.reconstructed``, ``.errors`` (per frame and joint),
        ``.max_error``, ``.mean_error``, ``.linear_errors``, ``.summary()``.

    Raises
    ------
    TypeError, ValueError
        For something that is not an Animation, bad keyframes (not frames of the take,
        fewer than 2, out of order, repeated), an unknown `tangents` or `rotations`, a
        negative or non-finite tolerance, or `refine` not an integer >= 0 or given with
        tangents other than ``"broken"``.

    Warns
    -----
    GimbalLockWarning
        Where a joint fitted as Euler curves comes within ``GIMBAL_MARGIN`` degrees of
        gimbal lock and the fitted curves miss its angles there by more than
        ``GIMBAL_BAD_FIT`` degrees (Euler angles swing fast near the lock, so cubics through
        a few keys follow them poorly). Quaternion curves do not lock.
    BreakdownWarning
        When `breakdowns` is below what the arithmetic reaches (0, 1e-300): every frame above
        it is then a key and the pass stops there; the frames still above it are keys, whose
        error is the rounding of forward kinematics (~1e-13 of the skeleton's size).

    Examples
    --------
    >>> import warnings, keyposes
    >>> anim = keyposes.sample("jumps")
    >>> keys = keyposes.analyze(anim.positions[::4].reshape(688, -1)).keyframes(20) * 4
    >>> red = keyposes.reduce(anim, keys)
    >>> red.frames[[0, -1]].tolist(), red.keyframes.size, red.fitted_as
    ([0, 2748], 20, 'quaternion rotations, broken tangents')
    >>> bool(red.mean_error < red.linear_mean_error)
    True
    >>> hips = red.quaternions[0]                  # the root's local rotation, (x, y, z, w)
    >>> hips.n_channels, hips.frames.tolist() == keys.tolist()
    (4, True)
    >>> with warnings.catch_warnings(record=True) as said:
    ...     euler = keyposes.reduce(anim, keys, rotations="euler")
    >>> euler.gimbal[0][0], said[0].category.__name__     # the hips pass near gimbal lock
    ('Hips', 'GimbalLockWarning')
    >>> more = keyposes.reduce(anim, keys, breakdowns=2.0)      # within 2 file units
    >>> bool(more.max_error <= 2.0), bool(more.keyframes.size > 20)
    (True, True)
    """
    _check_animation(animation)
    keys = check_keyframes(keyframes, animation.n_frames, "keyframes")
    check_tangents(tangents)
    check_choice(rotations, "rotations", ROTATION_FORMS)
    tol = None if breakdowns is None else check_tolerance(breakdowns, "breakdowns")
    window = check_int(refine, "refine", low=0)
    if window and tangents != "broken":
        raise ValueError(f"refine needs tangents='broken' (an interval's curves then depend "
                         f"on its two keys only), got tangents={tangents!r} with refine={window}")
    first, last = int(keys[0]), int(keys[-1])
    span = slice(first, last + 1)
    values = filtered_channels(animation, animation.motion[span])
    quats = quaternion_joints(animation, values) if rotations == "quaternion" else []
    dense = np.concatenate([q for _, _, _, q in quats], axis=1) if quats else None
    original = animation.positions[span]
    requested = keys - first
    refined = None
    if window:
        refined = refine_rows(Playback(animation, values, quats, original), requested, window)
        requested = refined.keys
    keys_now = requested
    every = np.arange(first, last + 1)
    while True:
        curves = fit_keys(values, keys_now, tangents=tangents, first_frame=first)
        motion = curves.evaluate(every)
        qcurves = None
        if quats:
            qcurves = fit_keys(dense, keys_now, tangents=tangents, first_frame=first)
            if tangents == "linear":  # slerp between the keys, as glTF LINEAR plays
                played = _slerped(qcurves.values, keys_now, every.size)
            else:
                played = _normalised(qcurves.evaluate(every))
            for i, (_j, cols, axes, _q) in enumerate(quats):
                motion[:, cols] = euler_near(axes, played[:, 4 * i : 4 * i + 4],
                                             values[:, cols])
        rebuilt = animation.with_motion(motion)
        errors = _distance(rebuilt.positions, original)
        if tol is None:
            break
        extra = _breakdown_frames(errors.max(axis=1), keys_now, tol)
        if not extra.size:  # every frame above tol is a key: nothing left to add
            break
        keys_now = np.union1d(keys_now, extra)  # >= 1 new key: at most N rounds
    if tol is not None and errors.max() > tol:
        _say_out_of_reach(tol, float(errors.max()), keys_now.size, last - first + 1)
    per_joint = {}
    if quats:
        curves = _euler_view(curves, qcurves, quats, values, keys_now)
        per_joint = {j: _columns(qcurves, slice(4 * i, 4 * i + 4))
                     for i, (j, _c, _a, _q) in enumerate(quats)}
    fitted = {j for j, _c, _a, _q in quats}
    return Reduction(
        animation=animation,
        reconstructed=rebuilt,
        curves=curves,
        keyframes=keys_now + first,
        breakdowns=np.setdiff1d(keys_now, requested) + first,
        frames=np.arange(first, last + 1, dtype=np.int64),
        errors=errors,
        linear_errors=_linear_errors(original, keys_now),
        size=float(animation.size()),
        gimbal=_gimbal(animation, values, motion, first, skip=fitted),
        rotations=rotations,
        quaternions=per_joint,
        given=keys.copy(),
        refined=window,
    )


def _normalised(q: np.ndarray) -> np.ndarray:
    """(M, 4 Q) quaternion components, each group of four scaled to unit length (a zero
    group, which a fit through unit keys does not reach in practice, becomes the identity)."""
    g = q.reshape(q.shape[0], -1, 4)
    norm = np.linalg.norm(g, axis=-1, keepdims=True)
    ident = np.array([0.0, 0.0, 0.0, 1.0])
    out = np.where(norm > 1e-12, g / np.where(norm > 1e-12, norm, 1.0), ident)
    return out.reshape(q.shape)


def _slerped(values: np.ndarray, keys: np.ndarray, m: int) -> np.ndarray:
    """(m, 4 Q): each group of four key quaternions `values` (K, 4 Q) slerped between
    neighbouring keys (rows `keys`), the shorter way round."""
    k = values.shape[0]
    qa = values.reshape(k, -1, 4)
    f = np.arange(m)
    seg = np.clip(np.searchsorted(keys, f, side="right") - 1, 0, k - 2)
    s = ((f - keys[seg]) / (keys[seg + 1] - keys[seg]))[:, None, None]
    a, b = qa[seg], qa[seg + 1]
    dot = np.einsum("fqi,fqi->fq", a, b)[..., None]
    b = np.where(dot < 0, -b, b)
    theta = np.arccos(np.clip(np.abs(dot), 0.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-9
    safe = np.where(small, 1.0, sin)
    wa = np.where(small, 1.0 - s, np.sin((1.0 - s) * theta) / safe)
    wb = np.where(small, s, np.sin(s * theta) / safe)
    return _normalised((wa * a + wb * b).reshape(m, -1))


def _columns(curves: KeyCurves, cols) -> KeyCurves:
    """The KeyCurves of some channels of `curves`."""
    return KeyCurves(curves.frames, curves.values[:, cols], curves.in_slopes[:, cols],
                     curves.out_slopes[:, cols], curves.tangents)


def _euler_view(curves, qcurves, quats, values, keys) -> KeyCurves:
    """`curves` with the quaternion joints' rotation columns replaced by their Euler view:
    the key poses' (filtered) angles and the quaternion curve's angular rates at the keys,
    read one-sidedly (arriving, leaving) a small step from each key."""
    t = qcurves.frames
    lo, hi = t[0], t[-1]
    before = np.maximum(t - EULER_VIEW_STEP, lo)
    after = np.minimum(t + EULER_VIEW_STEP, hi)
    q_before, q_after = (_normalised(qcurves.evaluate(x)) for x in (before, after))
    v, s_in, s_out = curves.values.copy(), curves.in_slopes.copy(), curves.out_slopes.copy()
    for i, (_j, cols, axes, _q) in enumerate(quats):
        g = slice(4 * i, 4 * i + 4)
        at = values[keys][:, cols]
        v[:, cols] = at
        if curves.tangents == "linear":  # linear keys: the chords of the key angles
            d = np.diff(at, axis=0) / np.diff(t)[:, None]
            d_in, d_out = np.concatenate([d[:1], d]), np.concatenate([d, d[-1:]])
        else:
            e_b = euler_near(axes, q_before[:, g], at)
            e_a = euler_near(axes, q_after[:, g], at)
            with np.errstate(invalid="ignore", divide="ignore"):
                d_in = (at - e_b) / (t - before)[:, None]
                d_out = (e_a - at) / (after - t)[:, None]
            d_in[0], d_out[-1] = d_out[0], d_in[-1]  # nothing beyond the ends
        s_in[:, cols], s_out[:, cols] = d_in, d_out
    return KeyCurves(curves.frames, v, s_in, s_out, curves.tangents)


def _check_animation(animation) -> None:
    if not isinstance(animation, Animation):
        raise TypeError(f"animation must be an Animation (from keyposes.load_bvh), got "
                        f"{type(animation).__name__}")


def _breakdown_frames(frame_errors: np.ndarray, keys: np.ndarray, tol: float) -> np.ndarray:
    """The worst frame of every stretch between keys whose worst error exceeds tol, keys
    themselves left out (a key's error is rounding: keying it again changes nothing)."""
    seg = np.searchsorted(keys, np.arange(frame_errors.size), side="right") - 1
    over = frame_errors > tol
    over[keys] = False
    if not over.any():
        return np.zeros(0, dtype=np.int64)
    f = np.flatnonzero(over)
    order = np.lexsort((-frame_errors[f], seg[f]))  # by stretch, worst first
    f, s = f[order], seg[f][order]
    first_of_stretch = np.concatenate([[True], s[1:] != s[:-1]])
    return f[first_of_stretch]


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| over the last axis, without overflow where the squares would pass the float
    range (coordinates near 1e300 have finite distances)."""
    d = a - b
    with np.errstate(over="ignore"):
        out = np.sqrt(np.einsum("...i,...i->...", d, d))
    big = ~np.isfinite(out)
    if big.any():
        top = np.abs(d[big]).max(axis=-1)
        out[big] = top * np.linalg.norm(d[big] / top[:, None], axis=-1)
    return out


def _say_out_of_reach(tol: float, reached: float, n_keys: int, n_frames: int) -> None:
    """Warn that a breakdown tolerance is below what the arithmetic reaches."""
    every = "every frame is a key" if n_keys == n_frames else (
        f"every frame above it is a key ({n_keys} of {n_frames} frames)")
    warnings.warn(
        f"the breakdown tolerance {tol:.4g} is below what the arithmetic reaches: {every}, "
        f"and rounding in forward kinematics still leaves up to {reached:.3g} at keys; the "
        "reduction stops there", BreakdownWarning, stacklevel=3)


def _linear_errors(positions: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """(M, J) distance of each joint from the straight line between its key positions."""
    m = positions.shape[0]
    f = np.arange(m)
    seg = np.clip(np.searchsorted(keys, f, side="right") - 1, 0, keys.size - 2)
    a, b = keys[seg], keys[seg + 1]
    t = ((f - a) / (b - a))[:, None, None]
    lerp = positions[a] + t * (positions[b] - positions[a])
    return _distance(positions, lerp)


def _gimbal(animation, values, motion, first, *, skip=()):
    """Joints fitted as Euler curves near gimbal lock, where, and how far the fit misses
    their angles there (`skip`: the joints fitted as quaternions, which do not lock)."""
    out = []
    for j, cols, axes in rotation_columns(animation):
        if j in skip or len(cols) != 3 or len(set(axes)) != 3:
            continue  # only Tait-Bryan triples (three different axes) lock at +-90
        middle = values[:, cols[1]]
        near = np.abs(np.cos(np.deg2rad(middle))) < np.sin(np.deg2rad(GIMBAL_MARGIN))
        if not near.any():
            continue
        miss = float(np.abs(motion[near][:, cols] - values[near][:, cols]).max())
        frames = np.flatnonzero(near) + first
        out.append((animation.names[j], frames, miss))
        if miss > GIMBAL_BAD_FIT:
            warnings.warn(
                f"joint {animation.names[j]!r}: its {axes} Euler channels are within "
                f"{GIMBAL_MARGIN:g} degrees of gimbal lock on {frames.size} frames "
                f"({frames[0]}..{frames[-1]}), and the fitted curves miss its angles there "
                f"by up to {miss:.3g} degrees; more keys there (or breakdowns) help",
                GimbalLockWarning, stacklevel=3)
    return tuple(out)
