"""Cubic-fit error kernels (``error="cubic"``, DESIGN §2 "Errors for what plays back").

For an interval (i, j), n = j - i, frame f = i + m, s = m / n: the cubic with h(0) = X_i,
h(1) = X_j whose two end slopes are least squares against the in-between frames. Its
deviation from the straight interpolation is a combination of phi1(s) = s (1 - s) and
phi2(s) = s (1 - s) (2 s - 1) (the span of the Hermite slope basis s (1 - s)^2 and
-s^2 (1 - s)); phi1 is symmetric and phi2 antisymmetric about s = 1/2 and the frames are
symmetric, so the 2 x 2 least-squares system is diagonal in that basis:

    z_f = X_f - (1 - s) X_i - s X_j,   r_f = z_f - phi1_f alpha - phi2_f beta,
    alpha = sum_g phi1_g z_g / N1,   beta = sum_g phi2_g z_g / N2,
    N1 = sum phi1^2,   N2 = sum phi2^2

(sums over the in-between frames). n = 2 (one frame, phi2 = 0) is underdetermined: the
minimum-norm solution (beta = 0) fits the frame exactly; n = 3 (two frames, two unknowns)
interpolates them: both give E[i, i + 2] = E[i, i + 3] = 0.

Layouts: ``X`` is (N, D) float64 C-contiguous, detrended (the cubic's residuals do not change
when a line in time is added). ``G`` is its Gram matrix ``X @ X.T`` (N, N), bitwise symmetric
(``_kernels.gram.gram``), read by rows. ``Am`` holds the frame moments (:func:`frame_moments`),
``F`` the intervals' records (:func:`cubic_fits`), ``nk`` the lengths' constants
(:func:`length_constants`).

Gram form. With a_f = <z_f, alpha>, b_f = <z_f, beta>:

    |r_f|^2 = |z_f|^2 - 2 phi1_f a_f - 2 phi2_f b_f + phi1_f^2 |alpha|^2 + phi2_f^2 |beta|^2
              + 2 phi1_f phi2_f <alpha, beta>

|z_f|^2 is the interpolation residual's Gram form (``_kernels/table.py``); N1 a_f = <X_f, S1> -
k1 (G[i, f] + G[j, f]) + (a constant of the interval, linear in s), with S1 = sum_g phi1_g X_g
and k1 = sum phi1 s (phi2 likewise, with k2 = sum phi2 s, sum phi2 being 0). Expanded about
s_f, phi1 and phi2 are polynomials in g - f, so <X_f, S1> and <X_f, S2> are combinations of the
frame's moments about itself, M_q(f) = sum over i < g < j of (g - f)^q G[f, g] (q = 0..3),
whose two halves (g > f and g < f, each summed from f outward) depend on one end of the
interval each: Am[j - 1, f] and Am[i + 1, f], O(N^2) of them for every interval of the take. So
a frame's residual costs O(1) (:func:`frame_term`) from the interval's record, its two Gram
rows and those moments, with no state carried from interval to interval: the table evaluates it
over every frame (``cubic_table.py``, vectorised), the exact method's table-free DP
(``lazy.py``, CUBIC mode) over the few frames its decisions need, and both get the same bits
(it is written in explicit fmas, see :func:`frame_term`). Intervals whose largest squared
residual is tiny next to the data (the Gram form has cancelled there) are recomputed directly
from ``X``, O(n D), by both.

The record: the fit's norms |alpha|^2, <alpha, beta>, |beta|^2 and the interval's constants,
O(D) an interval (:func:`cubic_fits`). Relative to the interval's first frame
(Y_g = X_g - X_i, so z_g = Y_g - s Y_j), N1 alpha = S1 - k1 Y_j and N2 beta = S2 - k2 Y_j with
S1 = V1 - V2, S2 = -V1 + 3 V2 - 2 V3, V_p = U_p / n^p and U_p = sum over i < g < j of
(g - i)^p Y_g. Each row keeps U_1..3 (D each) and their Gram matrix Q, both grown by frame j's
term as j grows (:func:`_dots`, which also gives the dots <U_p, Y_j>, |Y_j|^2 that grow Q),
so the norms are quadratic forms in Q and three dots; relative to X_i their terms are of the
interval's own size, not the take's (with the take's own origin, U's Gram form lost 2.3e-9
against the direct fit). The same dots give row j's moments, sum (g - i)^p G[j, g] =
<U_p, X_j> + sigma_p G[i, j] (sigma_p = sum of (g - i)^p). Measured against the direct fit
(``cubic_table_direct``, benchmarks/_curves.py's smooth curve, N = 800, largest entry 103):
largest difference 5.7e-9 (the earlier kernel, whose frame moments were grown row by row:
7.4e-9).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH, FASTMATH_FINITE, FASTMATH_REDUCE
from keyposes._kernels.lazy_ops import fma

# An interval whose largest squared residual from the Gram form is below TINY * n * (the
# largest squared norm of the detrended data) is recomputed directly (measured: the Gram
# form's error is a few 1e-14 n of that; see tests/test_cubic.py).
TINY = 1e-9
# Shortest interval with a residual: n <= 3 frames apart fit exactly.
MIN_SPAN = 4


def basis_sums(N):
    """(N1, N2, P1, K2) by interval length n = 0..N-1: sum phi1^2, sum phi2^2, sum phi1 and
    sum phi2 s over the in-between frames s = m / n, m = 1..n-1 (zeros for n < 2), in closed
    form (Faulhaber's sums, factored; tests/test_cubic.py checks them against the sums).

    Examples
    --------
    >>> N1, N2, P1, K2 = basis_sums(5)
    >>> s = np.arange(1, 4) / 4                      # n = 4: the frames s = 1/4, 1/2, 3/4
    >>> bool(np.isclose(N1[4], np.sum((s * (1 - s)) ** 2)))
    True
    """
    n = np.arange(N, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (n - 1.0) * (n + 1.0)  # n^2 - 1
        b = a * (n - 2.0) * (n + 2.0)  # (n^2 - 1) (n^2 - 4)
        sums = (a * (n * n + 1.0) / (30.0 * n**3), b * (n * n + 5.0) / (210.0 * n**5),
                a / (6.0 * n), b / (60.0 * n**3))
    for x in sums:
        x[: min(N, 2)] = 0.0
    return sums


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def cubic_direct(X, i, j, out, alpha, beta):
    """out[f] = squared residual of frame f of the cubic fit of (i, j), for i < f < j,
    straight from X (O((j - i) D)); ``alpha``, ``beta`` (D,) are scratch. Returns the largest
    (0 for j - i <= 3)."""
    n = j - i
    D = X.shape[1]
    for f in range(i + 1, j):
        out[f] = 0.0
    if n < MIN_SPAN:
        return 0.0
    inv = 1.0 / n
    n1 = 0.0
    n2 = 0.0
    for d in range(D):
        alpha[d] = 0.0
        beta[d] = 0.0
    for f in range(i + 1, j):
        s = (f - i) * inv
        p1 = s * (1.0 - s)
        p2 = p1 * (2.0 * s - 1.0)
        n1 += p1 * p1
        n2 += p2 * p2
        for d in range(D):
            z = X[f, d] - (1.0 - s) * X[i, d] - s * X[j, d]
            alpha[d] += p1 * z
            beta[d] += p2 * z
    for d in range(D):
        alpha[d] /= n1
        beta[d] /= n2
    emax = 0.0
    for f in range(i + 1, j):
        s = (f - i) * inv
        p1 = s * (1.0 - s)
        p2 = p1 * (2.0 * s - 1.0)
        acc = 0.0
        for d in range(D):
            r = X[f, d] - (1.0 - s) * X[i, d] - s * X[j, d] - p1 * alpha[d] - p2 * beta[d]
            acc += r * r
        out[f] = acc
        emax = max(emax, acc)
    return emax


# Rows computed together: their fits share each later row of X, their frame passes each later
# row's moments and Gram row, while in cache; a block's records take LANES N RECORD floats.
LANES = 8
# An interval's record (cubic_fits): the constants of its residual's form (see frame_term).
RK1, RK2, RK11, RK1T, RK111 = range(5)
RECORD = 5
# Constants of an interval length n (length_constants), columns of ``nk``.
INV, C10, C1S, C12, AG, C20, C21X3, C22, C23, BG = range(10)


def length_constants(N):
    """``nk`` (N, 10): by interval length n, 1 / n and the weights of the frame moments in the
    residual's form (:func:`frame_term`), from :func:`basis_sums` (0 where a sum is 0)."""
    N1, N2, P1, K2s = basis_sums(N)
    n = np.arange(N, dtype=np.float64)
    inv = np.zeros(N)
    inv[1:] = 1.0 / n[1:]
    in1 = np.zeros(N)
    in2 = np.zeros(N)
    np.divide(1.0, N1, out=in1, where=N1 > 0.0)
    np.divide(1.0, N2, out=in2, where=N2 > 0.0)
    nk = np.zeros((N, 10))
    nk[:, INV] = inv
    nk[:, C10] = -2.0 * in1
    nk[:, C12] = 2.0 * in1 * inv * inv
    nk[:, AG] = 2.0 * (0.5 * P1) * in1
    nk[:, C20] = -2.0 * in2
    c21 = -in2 * inv
    nk[:, C1S] = 2.0 * in1 * inv + c21
    nk[:, C21X3] = 3.0 * c21
    nk[:, C22] = 6.0 * in2 * inv * inv
    nk[:, C23] = 4.0 * in2 * inv * inv * inv
    nk[:, BG] = -2.0 * K2s * in2
    return nk


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def moment_step(p0, p1, p2, p3, x, w):
    """The four moments of a frame grown by one more term x = G[f, h], w = |h - f|: p_q +
    w^q x, in fmas (w^2, w^3 are exact integers), so every kernel that grows them (the
    table's right half, :func:`frame_moments`) gets the same bits."""
    w2 = w * w
    return p0 + x, fma(w, x, p1), fma(w2, x, p2), fma(w2 * w, x, p3)


@njit(cache=True, nogil=True, fastmath=FASTMATH, _nrt=False)
def frame_moments(G, Am, side, by_frame):
    """The frame moments about each frame f, outward along its Gram row: for g > f
    (``side`` 0) M[g, f, q] = sum over f < h <= g of (h - f)^q G[f, h], for g < f (side 1)
    M[g, f, q] = sum over g <= h < f of (f - h)^q G[f, h], each summed from f outward
    (:func:`moment_step`); M[f, f, q] = 0 (q = 0..3). An interval (i, j)'s moments of frame f
    about itself are then M[j - 1, f, q] +- M[i + 1, f, q]. The two sides write disjoint
    halves (two tasks).

    ``Am`` is (N, N, 4), Am[g, f, q] = M[g, f, q] (``by_frame``: a frame's four in half a
    cache line, for the lazy DP's single frames), or (N, 4, N), Am[g, q, f] (for the table's
    vectorised passes over the frames): the same values either way."""
    N = G.shape[0]
    lo, hi, step = (1, N, 1) if side == 0 else (N - 2, -1, -1)
    for g in range(N):
        for q in range(4):
            if by_frame:
                Am[g, g, q] = 0.0
            else:
                Am[g, q, g] = 0.0
    for g in range(lo, hi, step):
        row = G[g]
        prev = Am[g - step]
        cur = Am[g]
        f0, f1 = (0, g - 1) if side == 0 else (g + 2, N)
        x = row[g - step]  # the first term, h = g (w = 1)
        for q in range(4):
            if by_frame:
                cur[g - step, q] = x
            else:
                cur[q, g - step] = x
        if by_frame:
            for f in range(f0, f1):
                w = float(g - f) if side == 0 else float(f - g)
                cur[f, 0], cur[f, 1], cur[f, 2], cur[f, 3] = moment_step(
                    prev[f, 0], prev[f, 1], prev[f, 2], prev[f, 3], row[f], w)
        else:
            for f in range(f0, f1):
                w = float(g - f) if side == 0 else float(f - g)
                cur[0, f], cur[1, f], cur[2, f], cur[3, f] = moment_step(
                    prev[0, f], prev[1, f], prev[2, f], prev[3, f], row[f], w)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def interval_constants(c, rec, gii, gjj):
    """The constants :func:`frame_term` takes for an interval of length n: from the length's
    row ``c`` = nk[n] (:func:`length_constants`), its record ``rec`` (:func:`cubic_fits`)
    and G[i, i], G[j, j] (K0 = G[i, i] + Kt, Kt = (G[j, j] - G[i, i]) / 2: a product by 1/2
    is exact, so fused or not it rounds the same). Both the table and the lazy DP read them
    here."""
    kt = 0.5 * (gjj - gii)
    return (c[INV], c[C10], c[C1S], c[C12], c[AG], c[C20], c[C21X3], c[C22], c[C23], c[BG],
            gii + kt, kt, rec[RK1], rec[RK2], rec[RK11], rec[RK1T], rec[RK111])


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def frame_term(gdf, gif, gjf, r0, r1, r2, r3, l0, l1, l2, l3, t, k):
    """max(0, the squared residual) of a frame f of interval (i, j) at t = 2 s - 1 =
    (2 (f - i) - n) / n (times k[0] = 1 / n, by both callers), from G[f, f], G[i, f],
    G[j, f], its moments about itself (right r_q = Am[j - 1, f, q], left
    l_q = Am[i + 1, f, q]) and the interval's constants ``k`` (:func:`interval_constants`).
    The table's frame pass and the lazy DP's scans both evaluate this very expression,
    written in fmas (``lazy_ops.fma``) with no product feeding a sum, so it rounds the same in
    both (LLVM's contractions, which differ between a vectorised loop and a scalar one, have
    nothing to fuse) and an entry is bitwise the same whichever computed it.

    With M_q = sum over i < g < j of (g - f)^q G[f, g] and p1 = (1 - t^2) / 4, p2 = p1 t:
    <X_f, S1> = p1 M0 - (t / n) M1 - M2 / n^2 and <X_f, S2> = p2 M0 + (1 - 3 t^2) / (2 n) M1
    - 3 t / n^2 M2 - 2 / n^3 M3 (Taylor's expansions of phi1, phi2 about s_f). With
    u = G[i, f] + G[j, f], v = G[i, f] - G[j, f], the residual is

        r^2 = G[f, f] - u + K0 + t (v + Kt) + p1 (A + p1 (K11 + t K1t + p1 K111)) + p2 C,
        A = -2 <X_f, S1> / N1 + ag u + K1,   C = -2 <X_f, S2> / N2 + bg v + K2,

    evaluated as G[f, f] - u + K0 + t (v + Kt) + p1 (p1 (e0 M0 + K11 + t K1t + p1 K111)
    + t (e1 M1 + c23 M3 + bg v + K2) + e2 M2 + ag u + K1), whose weights e0 = c10 + c20 t^2,
    e1 = c1s - 3 c21 t^2, e2 = c12 + c22 t^2 are even in t: 17 fmas and 2 products a frame."""
    (_, c10, c1s, c12, ag, c20, c21x3, c22, c23, bg, k0, kt, k1, k2, k11, k1t, k111) = k
    u = gif + gjf
    v = gif - gjf
    m0 = (r0 + l0) + gdf
    m1 = r1 - l1
    m2 = r2 + l2
    m3 = r3 - l3
    tt = t * t
    p1 = fma(-0.25, tt, 0.25)
    odd = fma(fma(-c21x3, tt, c1s), m1, fma(c23, m3, fma(bg, v, k2)))
    even = fma(fma(c22, tt, c12), m2, fma(ag, u, k1))
    quad = fma(p1, k111, fma(t, k1t, fma(fma(c20, tt, c10), m0, k11)))
    r = fma(p1, fma(p1, quad, fma(t, odd, even)), fma(t, v + kt, (gdf - u) + k0))
    return max(r, 0.0)


@njit(cache=True, nogil=True, fastmath=FASTMATH_REDUCE, _nrt=False)
def _dots(xi, xj, U1, U2, U3, fn):
    """(<U_1, X_j>, <U_2, X_j>, <U_3, X_j>, <U_1, Y>, <U_2, Y>, <U_3, Y>, |Y|^2) for the
    interval's moments U_p = sum over i < g < j of (g - i)^p (X_g - X_i) and Y = X_j - X_i;
    then frame j joins them (U_p += n^p Y, n = ``fn``).

    The index is unsigned: with a signed one LLVM kept Numba's negative-index wraparound and
    vectorised these sums by gathers (15x slower, measured)."""
    f2 = fn * fn
    f3 = f2 * fn
    x1 = 0.0
    x2 = 0.0
    x3 = 0.0
    y1 = 0.0
    y2 = 0.0
    y3 = 0.0
    yy = 0.0
    for d in range(np.uint64(xi.shape[0])):
        u1 = U1[d]
        u2 = U2[d]
        u3 = U3[d]
        x = xj[d]
        y = x - xi[d]
        x1 += u1 * x
        x2 += u2 * x
        x3 += u3 * x
        y1 += u1 * y
        y2 += u2 * y
        y3 += u3 * y
        yy += y * y
        U1[d] = u1 + fn * y  # then frame j joins: U_p += n^p Y_j
        U2[d] = u2 + f2 * y
        U3[d] = u3 + f3 * y
    return x1, x2, x3, y1, y2, y3, yy


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE, _nrt=False)
def cubic_fits(G, gd, X, N1, N2, P1, K2, i0, i1, U, Q, wi, F, packed):
    """The records (RECORD floats: K1, K2, K11, K1t, K111; K0 and Kt come from the Gram
    diagonal, :func:`interval_constants`) of the intervals (i, j),
    j >= i + MIN_SPAN, of rows i0 .. i1 - 1 (at most LANES), into ``F``: at
    F[j (j - 1) / 2 + i] (``packed``, every interval of the take, by columns) or at
    F[(i - i0) N + j]. Scratch: ``U`` (LANES, 3, D), U[b, p - 1] = sum over i < g < j of
    (g - i)^p (X_g - X_i), their Gram matrix ``Q`` (LANES, 6: <U_p, U_q> for pq = 11, 12,
    13, 22, 23, 33) and row i's moments ``wi`` (LANES, 3), sum (g - i)^p G[i, g]. Reads
    G[i, j] of its rows only. Called from Python by both the table (:func:`table_task`) and
    the lazy DP's set-up, so both have the same records bitwise.

    Relative to the interval's first frame (Y_g = X_g - X_i): N1 alpha = S1 - k1 Y_j and
    N2 beta = S2 - k2 Y_j, S1 = V1 - V2, S2 = -V1 + 3 V2 - 2 V3, V_p = U_p / n^p; their norms
    from U's Gram matrix (kept as frames join) and three dots with Y_j (:func:`_dots`); the
    same dots give row j's moments sum (g - i)^p G[j, g] = <U_p, X_j> + sigma_p G[i, j]."""
    N = G.shape[0]
    nb = i1 - i0
    for b in range(nb):
        wi[b, 0] = 0.0
        wi[b, 1] = 0.0
        wi[b, 2] = 0.0
        U[b] = 0.0
        Q[b] = 0.0
    for j in range(i0 + 1, N):
        gjj = gd[j]
        for b in range(min(nb, j - i0)):  # the rows i = i0 + b < j
            i = i0 + b
            n = j - i
            fn = float(n)
            inv = 1.0 / fn
            inv2 = inv * inv
            inv3 = inv2 * inv
            in1 = 1.0 / N1[n] if N1[n] > 0.0 else 0.0
            in2 = 1.0 / N2[n] if N2[n] > 0.0 else 0.0
            k1 = 0.5 * P1[n]  # sum phi1 s = sum phi1 (1 - s)
            k2 = K2[n]  # sum phi2 s = -sum phi2 (1 - s)  (sum phi2 = 0)
            gii = gd[i]
            gij = G[i, j]
            f2 = fn * fn
            f3 = f2 * fn
            x1, x2, x3, y1, y2, y3, yy = _dots(X[i], X[j], U[b, 0], U[b, 1], U[b, 2], fn)
            q = Q[b]
            q11 = q[0] * inv2
            q12 = q[1] * inv3
            q13 = q[2] * inv2 * inv2
            q22 = q[3] * inv2 * inv2
            q23 = q[4] * inv2 * inv3
            q33 = q[5] * inv3 * inv3
            t1 = y1 * inv - y2 * inv2  # <S1, Y_j>
            t2 = -y1 * inv + 3.0 * y2 * inv2 - 2.0 * y3 * inv3  # <S2, Y_j>
            saa = q11 - 2.0 * q12 + q22 - 2.0 * k1 * t1 + k1 * k1 * yy  # |N1 alpha|^2
            sab = (-q11 + 4.0 * q12 - 2.0 * q13 - 3.0 * q22 + 2.0 * q23 - k2 * t1 - k1 * t2
                   + k1 * k2 * yy)
            sbb = (q11 + 9.0 * q22 + 4.0 * q33 - 6.0 * q12 + 4.0 * q13 - 12.0 * q23
                   - 2.0 * k2 * t2 + k2 * k2 * yy)
            q[0] += 2.0 * fn * y1 + f2 * yy  # frame j joins: U_p += n^p Y_j
            q[1] += f2 * y1 + fn * y2 + f3 * yy
            q[2] += f3 * y1 + fn * y3 + f2 * f2 * yy
            q[3] += 2.0 * f2 * y2 + f2 * f2 * yy
            q[4] += f3 * y2 + f2 * y3 + f2 * f3 * yy
            q[5] += 2.0 * f3 * y3 + f3 * f3 * yy
            sg1 = 0.5 * fn * (fn - 1.0)  # sum of (g - i)^p over i < g < j
            sg2 = sg1 * (2.0 * fn - 1.0) / 3.0
            sg3 = sg1 * sg1
            wj1 = x1 + sg1 * gij  # row j's moments sum (g - i)^p G[j, g]
            wj2 = x2 + sg2 * gij
            wj3 = x3 + sg3 * gij
            mi1 = (fn * wi[b, 0] - wi[b, 1]) * inv2  # <X_i, S1>, S1 = sum phi1_g X_g
            mj1 = (fn * wj1 - wj2) * inv2
            mi2 = (3.0 * fn * wi[b, 1] - fn * fn * wi[b, 0] - 2.0 * wi[b, 2]) * inv3
            mj2 = (3.0 * fn * wj2 - fn * fn * wj1 - 2.0 * wj3) * inv3
            wi[b, 0] += fn * gij
            wi[b, 1] += f2 * gij
            wi[b, 2] += f3 * gij
            if n < MIN_SPAN:
                continue
            a0 = k1 * (gii + gij) - mi1
            a1 = mi1 - mj1 + k1 * (gjj - gii)
            b0 = -mi2 - k2 * (gii - gij)
            b1 = mi2 - mj2 - k2 * (2.0 * gij - gii - gjj)
            aa = saa * in1 * in1  # |alpha|^2
            ab = sab * in1 * in2  # <alpha, beta>
            bb = sbb * in2 * in2  # |beta|^2
            # the residual's constants in t = 2 s - 1 (see frame_term): with
            # a0 + a1 s = a0h + a1h t and b0 + b1 s = b0h + b1h t (per N1, N2), t p1 = p2,
            # t^2 = 1 - 4 p1 and s^2 = s - p1
            a1h = 0.5 * a1 * in1
            a0h = a0 * in1 + a1h
            b1h = 0.5 * b1 * in2
            b0h = b0 * in2 + b1h
            c2 = gii + gjj - 2.0 * gij
            rec = F[j * (j - 1) // 2 + i] if packed else F[b * N + j]
            rec[RK1] = -c2 - 2.0 * a0h - 2.0 * b1h
            rec[RK2] = -2.0 * a1h - 2.0 * b0h
            rec[RK11] = 8.0 * b1h + aa + bb
            rec[RK1T] = 2.0 * ab
            rec[RK111] = -4.0 * bb


def fits_task(G, gd, X, sums, F, task, n_tasks):
    """Task ``task`` of ``n_tasks`` of the lazy DP's records: every interval's, packed by
    columns into ``F`` (N (N - 1) / 2, RECORD), blocks of LANES rows dealt round-robin."""
    N, D = X.shape
    N1, N2, P1, K2 = sums
    U = np.zeros((LANES, 3, D))
    Q = np.zeros((LANES, 6))
    wi = np.zeros((LANES, 3))
    for blk in range(task, -(-N // LANES), n_tasks):
        i0 = blk * LANES
        cubic_fits(G, gd, X, N1, N2, P1, K2, i0, min(N, i0 + LANES), U, Q, wi, F, True)


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def cubic_intervals(X, a, b, out):
    """out[q] = sqrt(largest squared residual of the cubic fit of (a[q], b[q])), direct."""
    scratch = np.zeros(X.shape[0])
    alpha = np.zeros(X.shape[1])
    beta = np.zeros(X.shape[1])
    for q in range(a.shape[0]):
        out[q] = math.sqrt(cubic_direct(X, a[q], b[q], scratch, alpha, beta))


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def cubic_table_direct(X, w):
    """The table straight from X, O(N^3 D) (reference speed; tests and benchmarks)."""
    N, D = X.shape
    E = np.zeros((N, N))
    out = np.zeros(N)
    alpha = np.zeros(D)
    beta = np.zeros(D)
    for i in range(N):
        for j in range(i + MIN_SPAN, N):
            E[i, j] = w * math.sqrt(cubic_direct(X, i, j, out, alpha, beta))
    return E
