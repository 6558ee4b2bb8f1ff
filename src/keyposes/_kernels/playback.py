"""The reduction's own playback error of single intervals (broken tangents).

For the key refinement of :mod:`keyposes.reduction.refine`: with broken tangents every
channel's cubic between two keys a < b depends on the samples from a to b only, so the
reduced motion's error on the frames strictly between a and b is a function of (a, b) alone.
:func:`interval_errors` computes it for a batch of intervals exactly as
:func:`keyposes.reduce` plays them: each channel's broken-tangent least-squares cubic (the
formulas of ``reduction/fit.py``: ``_design`` and ``_fit_broken``), quaternion joints' four
components normalised, Euler joints' angles composed in channel order (intrinsic), local
positions from position channels or offsets, forward kinematics, each joint's distance from
the original position.

Layouts (trusted: :mod:`keyposes.reduction.refine` builds them):

* ``Y`` (M, C) float64: the fitted channels at every frame (position channels, the
  quaternion joints' hemisphere-continuous components, Euler angles in degrees);
* ``pcol`` (J, 3) int64: the column of each joint's local position axis, -1 for its offset;
* ``qcol`` (J,) int64: the first of a quaternion joint's four columns, -1 for the others;
* ``estart`` (J + 1,) int64 and ``ecol``, ``eaxis`` (E,) int64: joint j's Euler channels are
  ``ecol[estart[j]:estart[j + 1]]`` about axes ``eaxis`` (0, 1, 2 = x, y, z), in channel order;
* ``parents`` (J,) int64 (-1 for a root, parents before children), ``offsets`` (J, 3);
* ``orig`` (M, J, 3) float64: the original global joint positions;
* ``a``, ``b`` (P,) int64 rows of the intervals, ``a < b``.

Outputs ``emax``, ``esum`` (P,): the largest joint distance over the in-between frames and the
sum of every joint's distance over them (0 for adjacent keys).

Cost: O((b - a) (C + J)) per interval.
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH

# A played quaternion shorter than this is the identity (as reduction/reducer._normalised).
TINY_NORM = 1e-12


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _slopes(Y, a, b, mo, mi):
    """Broken-tangent least-squares slopes of every channel on the interval (a, b)."""
    C = Y.shape[1]
    h = float(b - a)
    count = b - a - 1
    for c in range(C):
        mo[c] = (Y[b, c] - Y[a, c]) / h
        mi[c] = mo[c]
    if count < 1:
        return
    pp = 0.0
    pq = 0.0
    qq = 0.0
    pt = np.zeros(C)
    qt = np.zeros(C)
    for f in range(a + 1, b):
        s = (f - a) / h
        s2 = s * s
        s3 = s2 * s
        w = 3 * s2 - 2 * s3
        p = h * (s3 - 2 * s2 + s)
        q = h * (s3 - s2)
        pp += p * p
        pq += p * q
        qq += q * q
        for c in range(C):
            ya = Y[a, c]
            yb = Y[b, c]
            d = yb - ya
            blend = ya + w * d if w < 0.5 else yb - (1.0 - w) * d
            t = Y[f, c] - blend
            pt[c] += p * t
            qt[c] += q * t
    if count >= 2:
        det = pp * qq - pq * pq
        for c in range(C):
            mo[c] = (qq * pt[c] - pq * qt[c]) / det
            mi[c] = (pp * qt[c] - pq * pt[c]) / det
    else:
        for c in range(C):
            mi[c] = (qt[c] - pq * mo[c]) / qq


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def interval_errors(Y, pcol, qcol, estart, ecol, eaxis, parents, offsets, orig, a, b,
                    emax, esum):
    """Fill ``emax[i]``, ``esum[i]`` for the intervals ``(a[i], b[i])`` (see the module)."""
    C = Y.shape[1]
    J = parents.shape[0]
    mo = np.empty(C)
    mi = np.empty(C)
    v = np.empty(C)
    lq = np.empty((J, 4))
    lp = np.empty((J, 3))
    gq = np.empty((J, 4))
    gp = np.empty((J, 3))
    for i in range(a.shape[0]):
        ia = a[i]
        ib = b[i]
        _slopes(Y, ia, ib, mo, mi)
        h = float(ib - ia)
        top = 0.0
        total = 0.0
        for f in range(ia + 1, ib):
            s = (f - ia) / h
            s2 = s * s
            s3 = s2 * s
            w = 3 * s2 - 2 * s3
            h10 = s3 - 2 * s2 + s
            h11 = s3 - s2
            for c in range(C):
                ya = Y[ia, c]
                yb = Y[ib, c]
                d = yb - ya
                blend = ya + w * d if w < 0.5 else yb - (1.0 - w) * d
                v[c] = blend + h * (h10 * mo[c] + h11 * mi[c])
            for j in range(J):
                for x in range(3):
                    col = pcol[j, x]
                    lp[j, x] = v[col] if col >= 0 else offsets[j, x]
                qc = qcol[j]
                if qc >= 0:
                    n2 = 0.0
                    for x in range(4):
                        n2 += v[qc + x] * v[qc + x]
                    n = math.sqrt(n2)
                    if n > TINY_NORM:
                        for x in range(4):
                            lq[j, x] = v[qc + x] / n
                    else:
                        lq[j, 0] = 0.0
                        lq[j, 1] = 0.0
                        lq[j, 2] = 0.0
                        lq[j, 3] = 1.0
                else:
                    qx, qy, qz, qw = 0.0, 0.0, 0.0, 1.0
                    for e in range(estart[j], estart[j + 1]):
                        half = math.radians(v[ecol[e]]) * 0.5
                        sn = math.sin(half)
                        bw = math.cos(half)
                        bx = sn if eaxis[e] == 0 else 0.0
                        by = sn if eaxis[e] == 1 else 0.0
                        bz = sn if eaxis[e] == 2 else 0.0
                        nx = qw * bx + qx * bw + qy * bz - qz * by
                        ny = qw * by - qx * bz + qy * bw + qz * bx
                        nz = qw * bz + qx * by - qy * bx + qz * bw
                        nw = qw * bw - qx * bx - qy * by - qz * bz
                        qx, qy, qz, qw = nx, ny, nz, nw
                    lq[j, 0] = qx
                    lq[j, 1] = qy
                    lq[j, 2] = qz
                    lq[j, 3] = qw
            for j in range(J):
                p = parents[j]
                if p < 0:
                    for x in range(3):
                        gp[j, x] = lp[j, x]
                    for x in range(4):
                        gq[j, x] = lq[j, x]
                else:
                    qx, qy, qz, qw = gq[p, 0], gq[p, 1], gq[p, 2], gq[p, 3]
                    ox, oy, oz = lp[j, 0], lp[j, 1], lp[j, 2]
                    tx = 2.0 * (qy * oz - qz * oy)
                    ty = 2.0 * (qz * ox - qx * oz)
                    tz = 2.0 * (qx * oy - qy * ox)
                    gp[j, 0] = gp[p, 0] + ox + qw * tx + (qy * tz - qz * ty)
                    gp[j, 1] = gp[p, 1] + oy + qw * ty + (qz * tx - qx * tz)
                    gp[j, 2] = gp[p, 2] + oz + qw * tz + (qx * ty - qy * tx)
                    lx, ly, lz, lw = lq[j, 0], lq[j, 1], lq[j, 2], lq[j, 3]
                    gq[j, 0] = qw * lx + qx * lw + qy * lz - qz * ly
                    gq[j, 1] = qw * ly - qx * lz + qy * lw + qz * lx
                    gq[j, 2] = qw * lz + qx * ly - qy * lx + qz * lw
                    gq[j, 3] = qw * lw - qx * lx - qy * ly - qz * lz
                dx = gp[j, 0] - orig[f, j, 0]
                dy = gp[j, 1] - orig[f, j, 1]
                dz = gp[j, 2] - orig[f, j, 2]
                dist = math.sqrt(dx * dx + dy * dy + dz * dz)
                total += dist
                if dist > top:
                    top = dist
        emax[i] = top
        esum[i] = total
