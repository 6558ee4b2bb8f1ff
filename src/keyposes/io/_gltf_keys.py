"""The samplers of a reduction's glTF animation: key times, values and tangents per joint.

Two kinds of sampler (``interpolation``):

* ``"cubic"``: glTF ``CUBICSPLINE`` (cubic Hermite, tangents per unit time; rotations
  normalised after interpolating). Position channels are the reduction's fitted curves;
  joints fitted as quaternion curves (:attr:`Reduction.quaternions`) are those curves,
  keyed at the reduction's keys (``rotation_keys="keys"``): glTF plays the very motion the
  reduction measured. Joints fitted as Euler curves (``rotations="euler"``, or a joint with
  two rotation channels) have no quaternion spline equal to them: they are keyed at every
  frame with the reconstruction's rotation and its derivative, arriving and leaving (exact at
  every frame, cubic between). ``rotation_keys="frames"`` keys every joint that way.
* ``"linear"``: glTF ``LINEAR``. A reduction with linear tangents (lerp and slerp between
  its keys) is keyed at its keys: exactly what it played. Otherwise every frame, the
  reconstruction's translations and rotations (lerp and slerp between frames): the reported
  motion at every frame, wherever it is opened (Blender's importer included).
"""

from __future__ import annotations

import numpy as np

from keyposes._rotations import qmul_c

__all__ = ["Track", "local_rotation", "rotation_tracks", "translation_tracks"]


class Track:
    """One glTF sampler: key times (file frames), values (M, W), in/out tangents per frame
    (M, W; None for LINEAR)."""

    def __init__(self, frames, values, d_in=None, d_out=None):
        self.frames = np.asarray(frames, dtype=np.float64)
        self.values, self.d_in, self.d_out = values, d_in, d_out


def _axis_quaternion(axis: int, theta: np.ndarray, dtheta: np.ndarray):
    """Components of q(theta) about one axis and of dq/dt, theta in radians, (M,) each."""
    half = 0.5 * theta
    s, c = np.sin(half), np.cos(half)
    zero = np.zeros_like(theta)
    q = [zero, zero, zero, c]
    dq = [zero, zero, zero, -0.5 * s * dtheta]
    q[axis] = s
    dq[axis] = 0.5 * c * dtheta
    return q, dq


def local_rotation(axes: str, angles: np.ndarray, slopes: np.ndarray):
    """A joint's local rotation from its Euler channels and its time derivative.

    Parameters
    ----------
    axes : str
        The joint's rotation channel axes in channel order, e.g. ``"ZXY"`` (intrinsic
        product ``R = Rz Rx Ry``, as :func:`~keyposes.load_bvh` reads them).
    angles, slopes : ndarray of float64, shape (M, len(axes))
        Angles in degrees and their rates (degrees per unit time).

    Returns
    -------
    q, dq : ndarray of float64, shape (M, 4)
        Scalar-last unit quaternions and their derivatives (per unit time).
    """
    m = angles.shape[0]
    q = (np.zeros(m), np.zeros(m), np.zeros(m), np.ones(m))
    dq = (np.zeros(m),) * 4
    for i, a in enumerate(axes):
        qa, dqa = _axis_quaternion("XYZ".index(a), np.deg2rad(angles[:, i]),
                                   np.deg2rad(slopes[:, i]))
        q, dq = qmul_c(*q, *qa), tuple(
            x + y for x, y in zip(qmul_c(*dq, *qa), qmul_c(*q, *dqa), strict=True))
    return np.stack(q, axis=-1), np.stack(dq, axis=-1)


def channel_layout(animation):
    """Per joint: position columns by axis (dict), rotation columns and their axes."""
    layout, col = [], 0
    for chans in animation.channels:
        pos, rot, axes = {}, [], ""
        for c in chans:
            if c.lower().endswith("position"):
                pos["XYZ".index(c[0].upper())] = col
            else:
                rot.append(col)
                axes += c[0].upper()
            col += 1
        layout.append((pos, rot, axes))
    return layout


def _continuous(q: np.ndarray) -> np.ndarray:
    flip = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    return q * np.concatenate([[1.0], np.cumprod(flip)])[:, None]


def _normalised_with_rates(q: np.ndarray, dq: np.ndarray):
    """r = q / |q| and dr/dt = (dq - r (r . dq)) / |q| (M, 4) each."""
    norm = np.linalg.norm(q, axis=1, keepdims=True)
    r = q / norm
    return r, (dq - r * np.einsum("ij,ij->i", r, dq)[:, None]) / norm


def rotation_tracks(reduction, *, rotation_keys: str = "keys",
                    interpolation: str = "cubic") -> dict:
    """Per joint index with rotation channels, its rotation :class:`Track` (quaternions,
    scalar-last, hemisphere-continuous; tangents per frame)."""
    anim = reduction.animation
    span = reduction.frames.astype(np.float64)
    recon = reduction.reconstructed
    local = None
    if interpolation == "linear":
        local = _local_quaternions(recon)
    linear_keys = reduction.curves.tangents == "linear" and rotation_keys == "keys"
    curves = reduction.curves
    tracks = {}
    euler_at, s_in, s_out = None, None, None
    for j, (_pos, rot, axes) in enumerate(channel_layout(anim)):
        if not rot:
            continue
        qc = reduction.quaternions.get(j)
        if interpolation == "linear":  # the keys where the reduction slerps, else frames
            if qc is not None and linear_keys:
                tracks[j] = Track(qc.frames, qc.values)
            else:
                tracks[j] = Track(span, _continuous(local[:, j]))
            continue
        if qc is not None and rotation_keys == "keys":
            tracks[j] = Track(qc.frames, qc.values, qc.in_slopes, qc.out_slopes)
        elif qc is not None:  # every frame, from the quaternion curve itself
            q = qc.evaluate(span)
            a_in, a_out = qc.slopes(span)
            r, d_in = _normalised_with_rates(q, a_in)
            _, d_out = _normalised_with_rates(q, a_out)
            tracks[j] = Track(span, r, d_in, d_out)
        else:  # an Euler-fitted joint: every frame, the Euler curves' rotation and rates
            if euler_at is None:
                euler_at = curves.evaluate(span)
                s_in, s_out = curves.slopes(span)
            q, d_out = local_rotation(axes, euler_at[:, rot], s_out[:, rot])
            _, d_in = local_rotation(axes, euler_at[:, rot], s_in[:, rot])
            q_c = _continuous(q)
            sign = np.sign(np.einsum("ij,ij->i", q_c, q))[:, None]
            tracks[j] = Track(span, q_c, d_in * sign, d_out * sign)
    return tracks


def translation_tracks(reduction, *, interpolation: str = "cubic") -> dict:
    """Per joint index with position channels, its translation :class:`Track` (file units:
    the channels where the joint has them, its offset elsewhere)."""
    anim = reduction.animation
    curves = reduction.curves
    tracks = {}
    for j, (pos, _rot, _axes) in enumerate(channel_layout(anim)):
        if not pos:
            continue
        if interpolation == "linear" and curves.tangents == "linear":  # lerp: the keys
            k = curves.n_keys
            values = np.tile(anim.offsets[j], (k, 1))
            for axis, col in pos.items():
                values[:, axis] = curves.values[:, col]
            tracks[j] = Track(curves.frames, values)
            continue
        if interpolation == "linear":
            m = reduction.frames.size
            values = np.tile(anim.offsets[j], (m, 1))
            for axis, col in pos.items():
                values[:, axis] = reduction.reconstructed.motion[:, col]
            tracks[j] = Track(reduction.frames, values)
            continue
        k = curves.n_keys
        values = np.tile(anim.offsets[j], (k, 1))
        d_in, d_out = np.zeros((k, 3)), np.zeros((k, 3))
        for axis, col in pos.items():
            values[:, axis] = curves.values[:, col]
            d_in[:, axis] = curves.in_slopes[:, col]
            d_out[:, axis] = curves.out_slopes[:, col]
        tracks[j] = Track(curves.frames, values, d_in, d_out)
    return tracks


def _local_quaternions(anim) -> np.ndarray:
    """(M, J, 4) local rotations of an Animation from its global ones (conj(parent) * own)."""
    g = anim.rotations
    local = g.copy()
    for j, p in enumerate(anim.parents):
        if p >= 0:
            px, py, pz, pw = (g[:, p, i] for i in range(4))
            local[:, j] = np.stack(qmul_c(-px, -py, -pz, pw, *(g[:, j, i] for i in range(4))),
                                   axis=-1)
    return local
