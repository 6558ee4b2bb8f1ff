"""Sphere-part kernels of the error tables: slerp arcs, bounds and exact values.

Layouts as in ``table.py``: sphere parts ``P`` are (S, N, 3) unit vectors with
``wr[s] = weight * radius``; ``arc`` (S, 3) scratch holds each part's slerp of the interval
(see :func:`sphere_arcs`); ``base``, ``lo``, ``hi`` (N,) float64 per-frame rows. Also
:func:`max_range`, the eight-chain maximum the tables share. Slerp thresholds and the
antipodal rule: docs/definitions.md, Exactness notes.
"""

import math

from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH

# Sphere parts: endpoints with sin(omega) below LERP_EPS are slerped as a normalised lerp;
# below ANTIPODAL_EPS with a negative dot product they are antipodal (no unique slerp) and
# the part gets its largest possible error, pi * r, on every in-between frame.
LERP_EPS = 1e-12
ANTIPODAL_EPS = 1e-6
# Sphere parts: frames whose upper bound is within this relative margin of the largest lower
# bound are evaluated exactly (the margin covers rounding in the bounds).
BOUND_MARGIN = 1e-9


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def max_range(a, lo, hi):
    """max(0, a[lo:hi]) in eight independent chains: LLVM does not vectorise a max
    reduction, and one chain would wait on each comparison."""
    e0 = e1 = e2 = e3 = e4 = e5 = e6 = e7 = 0.0
    f = lo
    while f + 7 < hi:
        e0 = max(e0, a[f])
        e1 = max(e1, a[f + 1])
        e2 = max(e2, a[f + 2])
        e3 = max(e3, a[f + 3])
        e4 = max(e4, a[f + 4])
        e5 = max(e5, a[f + 5])
        e6 = max(e6, a[f + 6])
        e7 = max(e7, a[f + 7])
        f += 8
    while f < hi:
        e0 = max(e0, a[f])
        f += 1
    return max(max(max(e0, e1), max(e2, e3)), max(max(e4, e5), max(e6, e7)))


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def sphere_arcs(P, i, j, arc):
    """Per sphere part s, the arc from P[s, i] to P[s, j]: arc[s] = (omega, sin omega, kind)
    with kind 0 = slerp, 1 = normalised lerp (tiny arc), 2 = antipodal (no unique slerp)."""
    for s in range(P.shape[0]):
        xi, yi, zi = P[s, i, 0], P[s, i, 1], P[s, i, 2]
        xj, yj, zj = P[s, j, 0], P[s, j, 1], P[s, j, 2]
        cx = yi * zj - zi * yj
        cy = zi * xj - xi * zj
        cz = xi * yj - yi * xj
        sin_w = math.sqrt(cx * cx + cy * cy + cz * cz)
        cos_w = xi * xj + yi * yj + zi * zj
        arc[s, 0] = math.atan2(sin_w, cos_w)
        arc[s, 1] = sin_w
        if sin_w < ANTIPODAL_EPS and cos_w < 0.0:
            arc[s, 2] = 2.0
        elif sin_w < LERP_EPS:
            arc[s, 2] = 1.0
        else:
            arc[s, 2] = 0.0


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def sphere_bounds(P, wr, i, j, arc, lo, hi):
    """lo[f] += sum_s (wr_s * 2x)^2 and hi[f] += sum_s (wr_s * 2x * g)^2, bounds on
    (wr_s * angle)^2 with x half the chord from P[s, f] to the slerp point: angle = 2 asin(x)
    and x <= asin(x) <= x g, g = 1 + x^2 / (6 (1 - x^2)) (the Taylor coefficients of
    asin(x) / x beyond the first are at most 1/6; for x >= 1/2 the bound is pi). No square
    root or arcsine; the slerp weights come from a rotation recurrence in m = f - i."""
    n = j - i
    for s in range(P.shape[0]):
        w2 = wr[s] * wr[s]
        kind = arc[s, 2]
        if kind == 2.0:
            worst = w2 * math.pi * math.pi
            for f in range(i + 1, j):
                lo[f] += worst
                hi[f] += worst
            continue
        xi, yi, zi = P[s, i, 0], P[s, i, 1], P[s, i, 2]
        xj, yj, zj = P[s, j, 0], P[s, j, 1], P[s, j, 2]
        omega = arc[s, 0]
        sin_w = arc[s, 1]
        delta = omega / n
        cd, sd = math.cos(delta), math.sin(delta)
        cot = math.cos(omega) / sin_w if kind == 0.0 else 0.0
        inv_sin = 1.0 / sin_w if kind == 0.0 else 0.0
        cm, sm = cd, sd  # cos(m delta), sin(m delta)
        for f in range(i + 1, j):
            if kind == 0.0:
                # sin((1-t) w) / sin w = cos(t w) - cot(w) sin(t w);  sin(t w) / sin w
                a = cm - cot * sm
                b = sm * inv_sin
                cm, sm = cm * cd - sm * sd, sm * cd + cm * sd
                sx = a * xi + b * xj
                sy = a * yi + b * yj
                sz = a * zi + b * zj
            else:
                b = (f - i) / n
                a = 1.0 - b
                sx = a * xi + b * xj
                sy = a * yi + b * yj
                sz = a * zi + b * zj
                inv = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
                sx, sy, sz = sx * inv, sy * inv, sz * inv
            dx = P[s, f, 0] - sx
            dy = P[s, f, 1] - sy
            dz = P[s, f, 2] - sz
            c2 = dx * dx + dy * dy + dz * dz  # chord^2 = 4 x^2
            lo[f] += w2 * c2
            x2 = 0.25 * c2
            if x2 < 0.25:
                g = 1.0 + x2 / (6.0 * (1.0 - x2))
                hi[f] += w2 * c2 * g * g
            else:
                hi[f] += w2 * math.pi * math.pi


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def sphere_exact(P, wr, i, j, f, arc):
    """sum_s (wr_s * geodesic angle from P[s, f] to the slerp of P[s, i], P[s, j])^2."""
    t = (f - i) / (j - i)
    total = 0.0
    for s in range(P.shape[0]):
        kind = arc[s, 2]
        w2 = wr[s] * wr[s]
        if kind == 2.0:
            total += w2 * math.pi * math.pi
            continue
        if kind == 0.0:
            omega = arc[s, 0]
            a = math.sin((1.0 - t) * omega) / arc[s, 1]
            b = math.sin(t * omega) / arc[s, 1]
        else:
            a = 1.0 - t
            b = t
        sx = a * P[s, i, 0] + b * P[s, j, 0]
        sy = a * P[s, i, 1] + b * P[s, j, 1]
        sz = a * P[s, i, 2] + b * P[s, j, 2]
        if kind == 1.0:
            inv = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
            sx, sy, sz = sx * inv, sy * inv, sz * inv
        dx = P[s, f, 0] - sx
        dy = P[s, f, 1] - sy
        dz = P[s, f, 2] - sz
        angle = 2.0 * math.asin(min(0.5 * math.sqrt(dx * dx + dy * dy + dz * dz), 1.0))
        total += w2 * angle * angle
    return total


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def sphere_interval(P, wr, i, j, base, arc, lo, hi):
    """Largest of base[f] + sphere parts over i < f < j, exactly.

    Bounds first (cheap), then the exact arcsine form only at frames whose upper bound
    reaches the largest lower bound: the maximiser is always among them.
    """
    sphere_arcs(P, i, j, arc)
    for f in range(i + 1, j):
        lo[f] = base[f]
        hi[f] = base[f]
    sphere_bounds(P, wr, i, j, arc, lo, hi)
    cut = max_range(lo, i + 1, j) * (1.0 - BOUND_MARGIN)
    emax = 0.0
    for f in range(i + 1, j):
        if hi[f] >= cut:
            emax = max(emax, base[f] + sphere_exact(P, wr, i, j, f, arc))
    return emax
