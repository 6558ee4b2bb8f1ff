"""Skeleton playback error: slerp of local rotations, lerp of the root, forward kinematics.

One kernel module for every user of the error (docs/definitions.md, Errors: skeleton
playback error): the error table of one take or window (:func:`skeleton_table`, for the
selection and the batch entry) and the per-frame, per-joint distances of a playback between
given keys (:func:`playback_errors`, for the reduction). Both call
:func:`interval_distances`, so an interval's rebuilt poses are computed by the same code
whoever asks.

Layouts (trusted: the wrappers validate):

* ``lq`` (T, J, 4) float64 unit local quaternions, scalar-last ``(x, y, z, w)``, any sign;
* ``root`` (T, 3) float64 root (joint 0) positions; ``offsets`` (J, 3) float64 (row 0 unused);
* ``parents`` (J,) int64 with ``parents[0] == -1`` and ``0 <= parents[j] < j`` otherwise;
* scratch from :func:`scratch`: the real positions ``R`` (J, 3, T) and, per interval, the
  rebuilt global rotations ``G`` (J, 4, T) and positions ``P`` (J, 3, T), the distances ``D``
  (J, T) and the slerp sines ``S`` (J, T + 1), every array with frames last so that the loops
  over the in-between frames of an interval are contiguous and vectorise.

Interpolation between keys ``i < j`` at ``t = (f - i) / (j - i)``: each joint's local
rotation by slerp from ``q_i`` to ``q_j`` taken in the same hemisphere (``-q_j`` when
``q_i . q_j < 0``), the root position by lerp. A rotation of angle ``theta`` between the keys
has slerp weights ``sin((1 - t) theta) / sin(theta)`` and ``sin(t theta) / sin(theta)``; for
the equally spaced in-betweens these are ratios of ``s_n = sin(n theta / g)`` (g = j - i),
made by Reinsch's recurrence (stable for small angles, about n roundings), not by a sine per
frame; below ``LERP_ANGLE`` the weights are the lerp's. Only joints with children are
slerped (a leaf's rotation moves no joint position).

The frame error of an in-between frame combines the joints' distances ``|P_J - R_J|`` by
``JOINT_NORM`` (root of the sum of squares, the curve distance of all joint positions),
``JOINT_MEAN`` or ``JOINT_SUM``; an interval's error is the largest (``FRAME_MAX``) or the
mean (``FRAME_MEAN``) over its in-between frames.

Cost: O(g J) per interval, O(T^3 J / 6) for a table; memory O(J T) scratch.
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH

# Rotation angles (radians, between the two keys' quaternions as 4-vectors) below this are
# interpolated by lerp: there slerp's weights equal lerp's to O(angle^2) and sin(angle) -> 0.
LERP_ANGLE = 1e-9

# How the joints' distances of a frame are combined, and the in-between frames of an interval.
JOINT_NORM = 0
JOINT_MEAN = 1
JOINT_SUM = 2
FRAME_MAX = 0
FRAME_MEAN = 1


@njit(cache=True, nogil=True)
def scratch(T, J):
    """(R, G, P, D, S, F): the kernels' scratch arrays for windows of up to T frames, J
    joints."""
    R = np.zeros((J, 3, T))
    G = np.zeros((J, 4, T))
    P = np.zeros((J, 3, T))
    D = np.zeros((J, T))
    S = np.zeros((J, T + 1))
    F = np.zeros(T)
    return R, G, P, D, S, F


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def global_positions(lq, root, offsets, parents, R):
    """Forward kinematics of every frame: ``R[J, c, f]`` the global position of joint J."""
    T = lq.shape[0]
    J = lq.shape[1]
    gq = np.empty((J, 4))
    for f in range(T):
        for c in range(3):
            R[0, c, f] = root[f, c]
        gq[0, 0] = lq[f, 0, 0]
        gq[0, 1] = lq[f, 0, 1]
        gq[0, 2] = lq[f, 0, 2]
        gq[0, 3] = lq[f, 0, 3]
        for b in range(1, J):
            p = parents[b]
            qx, qy, qz, qw = gq[p, 0], gq[p, 1], gq[p, 2], gq[p, 3]
            ox, oy, oz = offsets[b, 0], offsets[b, 1], offsets[b, 2]
            tx = 2.0 * (qy * oz - qz * oy)
            ty = 2.0 * (qz * ox - qx * oz)
            tz = 2.0 * (qx * oy - qy * ox)
            R[b, 0, f] = R[p, 0, f] + ox + qw * tx + (qy * tz - qz * ty)
            R[b, 1, f] = R[p, 1, f] + oy + qw * ty + (qz * tx - qx * tz)
            R[b, 2, f] = R[p, 2, f] + oz + qw * tz + (qx * ty - qy * tx)
            lx, ly, lz, lw = lq[f, b, 0], lq[f, b, 1], lq[f, b, 2], lq[f, b, 3]
            gq[b, 0] = qw * lx + qx * lw + qy * lz - qz * ly
            gq[b, 1] = qw * ly - qx * lz + qy * lw + qz * lx
            gq[b, 2] = qw * lz + qx * ly - qy * lx + qz * lw
            gq[b, 3] = qw * lw - qx * lx - qy * ly - qz * lz


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interval_sines(lq, i, j, rot, S, sign, k2, d):
    """For each slerped joint b = rot[r]: S[b, n] = sin(n theta / g) / sin(theta / g) ... up
    to a common factor (n = 0..g; n itself for a lerp), theta the angle between q_i and
    q_j taken in q_i's hemisphere, whose sign goes to ``sign[b]``. The recurrence runs over
    all joints at once (independent chains, not one latency-bound chain per joint)."""
    g = j - i
    for r in range(rot.shape[0]):
        b = rot[r]
        dot = 0.0
        for c in range(4):
            dot += lq[i, b, c] * lq[j, b, c]
        sg = 1.0 if dot >= 0.0 else -1.0
        sign[b] = sg
        dm = 0.0
        dp = 0.0
        for c in range(4):
            u = sg * lq[j, b, c]
            dm += (u - lq[i, b, c]) ** 2
            dp += (u + lq[i, b, c]) ** 2
        theta = 2.0 * math.atan2(math.sqrt(dm), math.sqrt(dp))
        S[b, 0] = 0.0
        if theta < LERP_ANGLE:
            k2[r] = 0.0  # s_n = n: the lerp's weights
            d[r] = 1.0
        else:
            h = math.sin(0.5 * theta / g)
            k2[r] = 4.0 * h * h
            d[r] = 2.0 * math.sqrt(1.0 - h * h)  # sin(delta) / sin(delta / 2)
    for r in range(rot.shape[0]):
        S[rot[r], 0] = 0.0
    for n in range(1, g + 1):
        for r in range(rot.shape[0]):
            b = rot[r]
            s = S[b, n - 1] + d[r]
            d[r] -= k2[r] * s
            S[b, n] = s


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def _place(gq, gp, out, real, f0, d, ox, oy, oz, k0, k1):
    """out[:, k] = gp[:, k] + gq[:, k] applied to the offset; d[k] = |out[:, k] -
    real[:, f0 + k]| (k0 <= k < k1)."""
    for k in range(k0, k1):
        qx, qy, qz, qw = gq[0, k], gq[1, k], gq[2, k], gq[3, k]
        tx = 2.0 * (qy * oz - qz * oy)
        ty = 2.0 * (qz * ox - qx * oz)
        tz = 2.0 * (qx * oy - qy * ox)
        px = gp[0, k] + ox + qw * tx + (qy * tz - qz * ty)
        py = gp[1, k] + oy + qw * ty + (qz * tx - qx * tz)
        pz = gp[2, k] + oz + qw * tz + (qx * ty - qy * tx)
        out[0, k] = px
        out[1, k] = py
        out[2, k] = pz
        dx = px - real[0, f0 + k]
        dy = py - real[1, f0 + k]
        dz = pz - real[2, f0 + k]
        d[k] = math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def _turn(gq, out, Sb, g, inv, ax, ay, az, aw, bx, by, bz, bw, k0, k1):
    """out[:, k] = gq[:, k] * slerp(a, b) at in-between k (weights from the sines Sb)."""
    for k in range(k0, k1):
        wa = Sb[g - 1 - k] * inv
        wb = Sb[k + 1] * inv
        lx = wa * ax + wb * bx
        ly = wa * ay + wb * by
        lz = wa * az + wb * bz
        lw = wa * aw + wb * bw
        qx, qy, qz, qw = gq[0, k], gq[1, k], gq[2, k], gq[3, k]
        out[0, k] = qw * lx + qx * lw + qy * lz - qz * ly
        out[1, k] = qw * ly - qx * lz + qy * lw + qz * lx
        out[2, k] = qw * lz + qx * ly - qy * lx + qz * lw
        out[3, k] = qw * lw - qx * lx - qy * ly - qz * lz


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def frame_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, i, j, k0, k1):
    """D[b, k] = distance of joint b at in-between frame i + 1 + k (k0 <= k < k1) between
    its rebuilt position (keys i and j interpolated, forward kinematics) and ``R``, from the
    interval's sines (:func:`interval_sines`). A frame's value does not depend on which
    others are computed with it, so frames may be computed in any order and groups.

    ``rot``: the joints whose rotations are interpolated (the root and every joint with
    children, ascending).
    """
    J = lq.shape[1]
    g = j - i
    inv_g = 1.0 / g
    for c in range(3):  # the root: lerped; G[0] starts as the identity
        r0 = root[i, c]
        r1 = root[j, c]
        for k in range(k0, k1):
            t = (k + 1) * inv_g
            P[0, c, k] = r0 + t * (r1 - r0)
        for k in range(k0, k1):
            G[0, c, k] = 0.0
    for k in range(k0, k1):
        G[0, 3, k] = 1.0
    for k in range(k0, k1):
        dx = P[0, 0, k] - R[0, 0, i + 1 + k]
        dy = P[0, 1, k] - R[0, 1, i + 1 + k]
        dz = P[0, 2, k] - R[0, 2, i + 1 + k]
        D[0, k] = math.sqrt(dx * dx + dy * dy + dz * dz)
    r = 0
    for b in range(J):
        if b > 0:
            p = parents[b]
            _place(G[p], P[p], P[b], R[b], i + 1, D[b], offsets[b, 0], offsets[b, 1],
                   offsets[b, 2], k0, k1)
        if r < rot.shape[0] and rot[r] == b:
            r += 1
            sg = sign[b]
            gq = G[parents[b]] if b > 0 else G[0]
            _turn(gq, G[b], S[b], g, 1.0 / S[b, g], lq[i, b, 0], lq[i, b, 1], lq[i, b, 2],
                  lq[i, b, 3], sg * lq[j, b, 0], sg * lq[j, b, 1], sg * lq[j, b, 2],
                  sg * lq[j, b, 3], k0, k1)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interval_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, k2, dd, i, j):
    """:func:`frame_distances` of every in-between frame of (i, j) (k < j - i - 1), sines
    included; ``k2``, ``dd`` scratch of rot's length."""
    interval_sines(lq, i, j, rot, S, sign, k2, dd)
    frame_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, i, j, 0, j - i - 1)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def frame_errors(D, k0, k1, J, joint_mode, F):
    """F[k] = the error of in-between frame k (k0 <= k < k1) from its joints' distances
    ``D[:, k]`` (see the module's modes)."""
    for k in range(k0, k1):
        s = 0.0
        if joint_mode == JOINT_NORM:
            for b in range(J):
                s += D[b, k] * D[b, k]
            s = math.sqrt(s)
        else:
            for b in range(J):
                s += D[b, k]
            if joint_mode == JOINT_MEAN:
                s /= J
        F[k] = s


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interval_error(F, n, frame_mode):
    """An interval's error from its frame errors ``F[:n]``, in frame order (see the module's
    modes)."""
    e = 0.0
    for k in range(n):
        if frame_mode == FRAME_MAX:
            e = max(e, F[k])
        else:
            e += F[k]
    if frame_mode == FRAME_MEAN and n > 0:
        e /= n
    return e


@njit(cache=True, nogil=True)
def rotated_joints(parents):
    """The joints whose local rotation moves some joint (the root and every parent),
    ascending."""
    J = parents.shape[0]
    mark = np.zeros(J, dtype=np.bool_)
    mark[0] = True
    for b in range(1, J):
        mark[parents[b]] = True
    return np.flatnonzero(mark)


@njit(cache=True, nogil=True)
def interval_work(parents, T):
    """(rot, sign, k2, dd): per-joint scratch of :func:`interval_distances`."""
    rot = rotated_joints(parents)
    return rot, np.ones(parents.shape[0]), np.zeros(rot.shape[0]), np.zeros(rot.shape[0])


@njit(cache=True, nogil=True)
def skeleton_table(lq, root, offsets, parents, joint_mode, frame_mode, out, work, lower):
    """``out[i, j]`` (T, T) = the playback error of interval (i, j) for j - i >= 2 (``out[j,
    i]`` if ``lower``: the batch entry's DP reads the lower triangle); the rest of ``out`` is
    left as it is. ``work`` = :func:`scratch` of at least T frames."""
    R, G, P, D, S, F = work
    T = lq.shape[0]
    J = lq.shape[1]
    rot, sign, k2, dd = interval_work(parents, T)
    global_positions(lq, root, offsets, parents, R)
    for i in range(T - 2):
        for j in range(i + 2, T):
            interval_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, k2, dd,
                               i, j)
            frame_errors(D, 0, j - i - 1, J, joint_mode, F)
            e = interval_error(F, j - i - 1, frame_mode)
            if lower:
                out[j, i] = e
            else:
                out[i, j] = e


@njit(cache=True, nogil=True)
def playback_errors(lq, root, offsets, parents, keys, out):
    """``out[f, b]`` (T, J) = distance of joint b at frame f from its position in the
    playback that interpolates between consecutive ``keys`` (sorted, first 0, last T - 1):
    0 at the keys."""
    T = lq.shape[0]
    J = lq.shape[1]
    R, G, P, D, S, _ = scratch(T, J)
    rot, sign, k2, dd = interval_work(parents, T)
    global_positions(lq, root, offsets, parents, R)
    out[:] = 0.0
    for q in range(keys.shape[0] - 1):
        i = keys[q]
        j = keys[q + 1]
        if j - i < 2:
            continue
        interval_distances(lq, root, offsets, parents, rot, R, G, P, D, S, sign, k2, dd, i, j)
        for k in range(j - i - 1):
            for b in range(J):
                out[i + 1 + k, b] = D[b, k]
