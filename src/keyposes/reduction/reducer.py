"""Reduce an animation to keys: fit every file channel, rebuild the motion, measure the loss."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from keyposes._defaults import GIMBAL_BAD_FIT, GIMBAL_MARGIN, TANGENTS
from keyposes._validation import check_keyframes, check_tolerance
from keyposes.animation import Animation
from keyposes.reduction.fit import KeyCurves, fit_keys

__all__ = ["BreakdownWarning", "GimbalLockWarning", "Reduction", "reduce"]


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
        frames; rotation channels in degrees, unwrapped (no 359 -> 0 jumps), so a key's
        value may differ from the file's by a multiple of 360 (the same pose).
    keyframes : ndarray of int64
        All keys, in time order: the requested ones plus any breakdowns.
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
        Joints whose Euler channels come within ``GIMBAL_MARGIN`` degrees of gimbal lock:
        (name, the frames where, the largest channel misfit there in degrees).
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


def reduce(animation: Animation, keyframes, *, tangents: str = "continuous",
           breakdowns: float | None = None) -> Reduction:
    """Keep only the keyframes of an animation, fit cubic in-betweens, measure what is lost.

    Every channel of the file (root position, each joint's Euler angles) is fitted by
    :func:`fit_keys` through its values at the keys (rotation channels unwrapped first), the
    curves are evaluated at every frame, and the resulting motion goes through the same
    forward kinematics as the file: its joint positions are compared with the original's.

    Parameters
    ----------
    animation : Animation
        From :func:`keyposes.load_bvh` or :func:`keyposes.sample`.
    keyframes : array_like of int
        File frame numbers to keep, strictly increasing, at least 2 (e.g.
        ``analyze(...).keyframes(k)``). The reduction covers the frames from the first to the
        last key.
    tangents : {"continuous", "broken"}
        As in :func:`fit_keys`.
    breakdowns : float, optional
        A tolerance on the joint-position error, in file units (for a percentage of the
        skeleton's height use ``p / 100 * animation.size()``). Then, as long as a stretch
        between keys has a frame further off than this, its worst frame becomes a key (a
        *breakdown*), until every frame is within it or every frame above it is a key (the
        pass ends: each round adds a frame). Default: no breakdowns.

    Returns
    -------
    Reduction
        ``.curves``, ``.reconstructed``, ``.errors`` (per frame and joint),
        ``.max_error``, ``.mean_error``, ``.linear_errors``, ``.summary()``.

    Raises
    ------
    TypeError, ValueError
        For something that is not an Animation, bad keyframes (not frames of the take,
        fewer than 2, out of order, repeated), an unknown `tangents` or a negative or
        non-finite tolerance.

    Warns
    -----
    GimbalLockWarning
        Where a joint's Euler channels come within ``GIMBAL_MARGIN`` degrees of gimbal lock
        and the fitted curves miss them there by more than ``GIMBAL_BAD_FIT`` degrees (Euler
        angles swing fast near the lock, so cubics through a few keys follow them poorly).
    BreakdownWarning
        When `breakdowns` is below what the arithmetic reaches (0, 1e-300): every frame above
        it is then a key and the pass stops there; the frames still above it are keys, whose
        error is the rounding of forward kinematics (~1e-13 of the skeleton's size).

    Examples
    --------
    >>> import warnings, keyposes
    >>> anim = keyposes.sample("jumps")
    >>> keys = keyposes.analyze(anim.positions[::4].reshape(688, -1)).keyframes(20) * 4
    >>> with warnings.catch_warnings(record=True) as said:
    ...     red = keyposes.reduce(anim, keys)
    >>> red.frames[[0, -1]].tolist(), red.keyframes.size
    ([0, 2748], 20)
    >>> bool(red.mean_error < red.linear_mean_error)
    True
    >>> red.gimbal[0][0], said[0].category.__name__     # the hips pass near gimbal lock
    ('Hips', 'GimbalLockWarning')
    >>> with warnings.catch_warnings(record=True):
    ...     more = keyposes.reduce(anim, keys, breakdowns=2.0)      # within 2 file units
    >>> bool(more.max_error <= 2.0), bool(more.keyframes.size > 20)
    (True, True)
    """
    _check_animation(animation)
    keys = check_keyframes(keyframes, animation.n_frames, "keyframes")
    if tangents not in TANGENTS:
        raise ValueError(f"tangents must be 'continuous' or 'broken', got {tangents!r}")
    tol = None if breakdowns is None else check_tolerance(breakdowns, "breakdowns")
    first, last = int(keys[0]), int(keys[-1])
    span = slice(first, last + 1)
    values = _unwrapped(animation, animation.motion[span])
    original = animation.positions[span]
    requested = keys - first
    keys_now = requested
    while True:
        curves = fit_keys(values, keys_now, tangents=tangents, first_frame=first)
        motion = curves.evaluate(np.arange(first, last + 1))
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
        gimbal=_gimbal(animation, values, motion, first),
    )


def _check_animation(animation) -> None:
    if not isinstance(animation, Animation):
        raise TypeError(f"animation must be an Animation (from keyposes.load_bvh), got "
                        f"{type(animation).__name__}")


def _rotation_columns(animation) -> list[tuple[int, list[int], str]]:
    """Per joint: (joint index, its rotation columns in channel order, their axes "ZXY")."""
    out, col = [], 0
    for j, chans in enumerate(animation.channels):
        cols, axes = [], ""
        for c in chans:
            if c.endswith("rotation"):
                cols.append(col)
                axes += c[0].upper()
            col += 1
        if cols:
            out.append((j, cols, axes))
    return out


def _unwrapped(animation, motion: np.ndarray) -> np.ndarray:
    """Channel values with every rotation channel unwrapped (steps of more than 180 degrees
    between frames become the equivalent step below it); positions as they are."""
    values = motion.copy()
    cols = [c for _, cs, _ in _rotation_columns(animation) for c in cs]
    if cols:
        values[:, cols] = np.unwrap(motion[:, cols], period=360.0, axis=0)
    return values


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


def _gimbal(animation, values, motion, first):
    """Joints near gimbal lock, where, and how far the fit misses their angles there."""
    out = []
    for j, cols, axes in _rotation_columns(animation):
        if len(cols) != 3 or len(set(axes)) != 3:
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
