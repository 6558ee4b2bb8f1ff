"""Quaternion helpers shared by forward kinematics and the rotation locators.

Quaternions are scalar-last ``(x, y, z, w)``, as in :class:`scipy.spatial.transform.Rotation`.
The ``*_c`` forms work on separate component arrays (any broadcastable shapes), which keeps
every operation a contiguous vectorised pass in forward kinematics.
"""

from __future__ import annotations

import numpy as np

__all__ = ["qmul_c", "qrotate", "qrotate_c"]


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
