"""Quaternion helpers shared by forward kinematics and the rotation locators.

Quaternions are scalar-last ``(x, y, z, w)``, as in :class:`scipy.spatial.transform.Rotation`.
The ``*_c`` forms work on separate component arrays (any broadcastable shapes), which keeps
every operation a contiguous vectorised pass in forward kinematics. Also the locators' offsets
and rotations given as scipy Rotations or quaternion arrays, checked (scipy is imported only
when a Rotation is given).
"""

from __future__ import annotations

import numpy as np

from keyposes._validation import as_float_array, check_bool, check_int, check_real

__all__ = ["as_quaternions", "check_seed", "locator_offsets", "qmul_c", "qrotate", "qrotate_c"]


def qrotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4), broadcasting."""
    return _stack(*qrotate_c(*_split(q), *_split(v)))


def qmul_c(ax, ay, az, aw, bx, by, bz, bw):
    """Hamilton product a * b on quaternion components (component arrays in, out)."""
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def qrotate_c(qx, qy, qz, qw, vx, vy, vz):
    """Rotate (vx, vy, vz) by unit quaternions: v + w t + u x t with t = 2 u x v."""
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (
        vx + qw * tx + (qy * tz - qz * ty),
        vy + qw * ty + (qz * tx - qx * tz),
        vz + qw * tz + (qx * ty - qy * tx),
    )


def _split(a: np.ndarray):
    return tuple(a[..., i] for i in range(a.shape[-1]))


def _stack(*cs: np.ndarray) -> np.ndarray:
    shape = np.broadcast_shapes(*(c.shape for c in cs))
    out = np.empty(shape + (len(cs),))
    for i, c in enumerate(cs):
        out[..., i] = c
    return out


def check_seed(seed, locators):
    """The seed of random locators (an int >= 0), or None; only with locators='random'."""
    if seed is None:
        return None
    seed = check_int(seed, "seed", 0)
    if not (isinstance(locators, str) and locators == "random"):
        raise ValueError("seed must be None unless locators='random' (it is only used "
                         "there), got a seed")
    return seed


def locator_offsets(locators, radius, seed, n_joints):
    """Per joint, the locator offsets (n_joints, K, 3), and K suffixes for labels (`radius`
    None only with an array of offsets)."""
    if isinstance(locators, str):
        radius = float(check_real(radius, "radius", strict=True))
        if locators == "orthogonal":
            base = radius * np.eye(3)[:2]
            return np.broadcast_to(base, (n_joints, 2, 3)), ("x", "y")
        if locators == "random":
            rng = np.random.default_rng(seed)
            d = rng.standard_normal((n_joints, 1, 3))
            d /= np.linalg.norm(d, axis=-1, keepdims=True)
            return radius * d, ("random",)
        raise ValueError(
            f"locators must be 'orthogonal', 'random' or an array of offsets, got {locators!r}"
        )
    if radius is not None:
        raise ValueError(
            "radius: not used when locators is an array of offsets (their norms "
            "are the radii); give one or the other"
        )
    offs = as_float_array(locators, "locators")
    if offs.ndim == 1:
        offs = offs[None]
    if offs.ndim != 2 or offs.shape[1] != 3 or offs.shape[0] == 0:
        raise ValueError(
            f"locators must be an array of offsets of shape (K, 3), got shape {offs.shape}"
        )
    if (np.linalg.norm(offs, axis=1) <= 0).any():
        raise ValueError("locators must be offsets of non-zero length (the radius), got a "
                         "zero offset")
    return np.broadcast_to(offs, (n_joints,) + offs.shape), tuple(
        str(i) for i in range(offs.shape[0])
    )


def as_quaternions(rotations, scalar_first=False) -> np.ndarray:
    """Unit quaternions (N, J, 4), scalar-last, from Rotations or a quaternion array."""
    scalar_first = check_bool(scalar_first, "scalar_first")
    rot_type = _rotation_type(rotations)
    if rot_type is not None:
        if isinstance(rotations, rot_type):
            rotations = [rotations]
        if not all(isinstance(r, rot_type) for r in rotations):
            raise TypeError("rotations must be a Rotation, a sequence of Rotations or an "
                            "array of quaternions, got a sequence that mixes them")
        if any(r.single for r in rotations):
            raise ValueError("rotations must hold one rotation per frame, got a single "
                             "rotation (Rotation.concatenate or a stacked array makes a "
                             "sequence)")
        lengths = sorted({len(r) for r in rotations})
        if len(lengths) != 1:
            raise ValueError(f"rotations must all cover the same frames, got Rotations of "
                             f"lengths {lengths}")
        if scalar_first:
            raise ValueError("scalar_first applies to quaternion arrays only, not to Rotation "
                             "objects; leave it False")
        q = np.stack([r.as_quat() for r in rotations], axis=1)
    else:
        q = as_float_array(rotations, "rotations", shape_hint="of quaternions (N, 4) or "
                           "(N, J, 4)")
        if q.ndim not in (2, 3) or q.shape[-1] != 4:
            raise ValueError(f"rotations must be quaternions of shape (N, 4) or (N, J, 4), "
                             f"got shape {q.shape}")
        if q.ndim == 2:
            q = q[:, None]
        if scalar_first:
            q = q[..., [1, 2, 3, 0]]
        norm = np.linalg.norm(q, axis=-1, keepdims=True)
        if not (norm > 0).all():
            f, j = np.argwhere(~(norm[..., 0] > 0))[0]
            raise ValueError(f"rotations must be non-zero quaternions, got a zero one at "
                             f"frame {f}{f', joint {j}' if q.shape[1] > 1 else ''}")
        q = q / norm
    if q.shape[0] < 2:
        raise ValueError(f"rotations must cover at least 2 frames, got {q.shape[0]}")
    if q.shape[1] == 0:
        raise ValueError("rotations must hold at least one joint, got none")
    return q


def _rotation_type(rotations):
    """scipy's Rotation class if `rotations` is one or a sequence of them, else None
    (scipy is imported only for those)."""
    first = rotations
    if isinstance(rotations, list | tuple) and rotations:
        first = rotations[0]
    if type(first).__module__.startswith("scipy.spatial.transform"):
        from scipy.spatial.transform import Rotation

        return Rotation
    return None
