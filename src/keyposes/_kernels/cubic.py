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
(``_kernels.gram.gram``), read by rows; ``E`` (N, N) receives the table's upper triangle, each
task writing only its own rows ``E[i, i + 4:]``.

Gram form. With a_f = <z_f, alpha>, b_f = <z_f, beta>:

    |r_f|^2 = |z_f|^2 - 2 phi1_f a_f - 2 phi2_f b_f + phi1_f^2 |alpha|^2 + phi2_f^2 |beta|^2
              + 2 phi1_f phi2_f <alpha, beta>

|z_f|^2 is the interpolation residual's Gram form (``_kernels/table.py``); N1 a_f =
<z_f, S1> - k1 (<z_f, X_i> + <z_f, X_j>) with S1 = sum_g phi1_g X_g and k1 = sum phi1 s, and
<X_f, S1> = (n W1(f) - W2(f)) / n^2 from the moments W_p(f) = sum over i < g < j of
(g - i)^p G[f, g] (p = 1..3; phi2 likewise, with W3 and k2 = sum phi2 s, sum phi2 being 0).
The parts of a_f, b_f that depend on the interval only are constants a0 + a1 s, b0 + b1 s
(:func:`cubic_block`). Row i keeps the moments of every frame and adds the term of g = j as j
grows, so an interval costs one vectorised pass over its frames (about 35 flops per frame;
:func:`_row_frames`, then :func:`_bits_max`) and the table O(N^3 / 6) frames; LANES rows
share each later row of G while it is in cache. Intervals whose largest squared residual is
tiny next to the data (the Gram form has cancelled there) are recomputed directly from ``X``,
O(n D).

The fit's norms |alpha|^2, <alpha, beta>, |beta|^2 cost O(D) an interval, not a pass over
its frames: relative to the interval's first frame (Y_g = X_g - X_i, so z_g = Y_g - s Y_j),
N1 alpha = S1 - k1 Y_j and N2 beta = S2 - k2 Y_j with S1 = V1 - V2, S2 = -V1 + 3 V2 - 2 V3,
V_p = U_p / n^p and U_p = sum over i < g < j of (g - i)^p Y_g. Each row keeps U_1..3 (D each)
and their Gram matrix Q, both grown by frame j's term as j grows (:func:`_dots`, which
also gives the dots <U_p, Y_j>, |Y_j|^2 that grow Q), so the norms are quadratic forms in Q
and three dots. Relative to X_i their terms are of the interval's own size, not the take's:
measured against the direct fit, the table's largest error is about that of the earlier frame sums
(2.4e-10 against 1.2e-10 on the smooth N = 800 curve, of a largest entry 3.2; with the take's
own origin, U's Gram form lost 2.3e-9). The same dots give row j's moments against the
frames, sum (g - i)^p G[j, g] = <U_p, X_j> + sigma_p G[i, j] (sigma_p = sum of (g - i)^p),
which the earlier kernel summed over the frames. With the residual's form in
:func:`_row_frames` and 16 rows a block, 1.6x faster than the kernel with those two passes
(one thread, N = 2,000, D = 93; benchmarks/README.md).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH
from keyposes._kernels._config import FASTMATH_REDUCE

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


@njit(cache=True, nogil=True, fastmath=FASTMATH)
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


# Rows of the table computed together: each later row of G is read from memory once per block
# and reused from cache by its rows (each row keeps its own frame moments, 3 N floats).
LANES = 16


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


@njit(cache=True, nogil=True, fastmath=FASTMATH_REDUCE, _nrt=False)
def _row_frames(W, gi, gj, gd, out, i, j, dt, t0, aw1, aw2, ag, bw1, bw2, bw3, bg, K0, Kt, K1,
                K2, K11, K1t, K111, fn, fn2, fn3):
    """The pass over the frames: out[f] = max(0, squared residual of frame f of interval
    (i, j)) for i < f < j, then g = j joins the frame moments W[p, f] of the longer
    intervals. No reduction, so it vectorises (:func:`_bits_max` takes the maximum).

    In t = 2 s - 1 = q dt + t0 (frame f = i + 1 + q, dt = 2 / n, t0 = 2 / n - 1),
    p1 = s (1 - s) = (1 - t^2) / 4 and p2 = p1 t; with u = G[i, f] + G[j, f] and
    v = G[i, f] - G[j, f]:

        r^2 = G[f, f] - u + K0 + t (v + Kt) + p1 (A + p1 (K11 + t K1t + p1 K111)) + p2 C,
        A = aw1 W1 + aw2 W2 + ag u + K1,   C = bw1 W1 + bw2 W2 + bw3 W3 + bg v + K2

    (:func:`cubic_block` folds the interval's constants into K..; the weights carry the
    factor -2): 24 -> 19 multiply-adds a frame, 18% faster (measured alone, 2,000 frames)."""
    W1 = W[0, i + 1 : j]
    W2 = W[1, i + 1 : j]
    W3 = W[2, i + 1 : j]
    giv = gi[i + 1 : j]
    gjv = gj[i + 1 : j]
    gdv = gd[i + 1 : j]
    o = out[i + 1 : j]
    t = t0
    for q in range(j - i - 1):
        p1 = 0.25 - 0.25 * t * t
        p2 = p1 * t
        gif = giv[q]
        gjf = gjv[q]
        u = gif + gjf
        v = gif - gjf
        w1 = W1[q]
        w2 = W2[q]
        w3 = W3[q]
        A = aw1 * w1 + aw2 * w2 + ag * u + K1
        C = bw1 * w1 + bw2 * w2 + bw3 * w3 + bg * v + K2
        r2 = ((gdv[q] - u + K0) + t * (v + Kt) + p1 * (A + p1 * (K11 + t * K1t + p1 * K111))
              + p2 * C)
        o[q] = max(r2, 0.0)
        W1[q] = w1 + fn * gjf
        W2[q] = w2 + fn2 * gjf
        W3[q] = w3 + fn3 * gjf
        t += dt


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _bits_max(bits, lo, hi):
    """The largest of the non-negative floats whose int64 bit patterns are bits[lo:hi]
    (ordered as the floats are), as bits: LLVM vectorises an integer maximum, not a float
    one."""
    v = bits[lo:hi]
    e = 0
    for q in range(hi - lo):
        e = max(e, v[q])
    return e


# _nrt=False: no reference counts (the block allocates nothing; its arrays are the task's), so
# the views it takes per interval cost no atomic increments (as the lazy DP, docs/lazy.md)
@njit(cache=True, nogil=True, fastmath=FASTMATH, _nrt=False)
def cubic_block(G, gd, X, i0, nb, scale2, N1, N2, P1, K2, W, gT, wi, U, Q, out, bits, one,
                alpha, beta, E, w):
    """Rows i0 .. i0 + nb - 1 (nb <= LANES) of the table: ``E[i0 + b, j]`` for
    j >= i0 + b + 4. Scratch: the rows' frame moments ``W`` (LANES, 3, N), W[b, p - 1, f] =
    sum over i < g < j of (g - i)^p G[f, g] (i = i0 + b, at step j), their rows of G ``gT``
    (LANES, N) and row moments ``wi`` (LANES, 3); the fit's moments ``U`` (LANES, 3, D),
    U[b, p - 1] = sum over i < g < j of (g - i)^p (X_g - X_i), and their Gram matrix ``Q``
    (LANES, 6: <U_p, U_q> for pq = 11, 12, 13, 22, 23, 33); ``out`` (N,) with ``bits`` its
    int64 view, ``one`` (1,) int64 with a float64 view; ``alpha``, ``beta`` (D,). ``E`` may be
    ``G`` itself: the block's rows are copied first and only the lower triangles of the later
    rows are read. Returns the intervals recomputed directly."""
    N = G.shape[0]
    direct = 0
    one_f = one.view(np.float64)
    for b in range(nb):
        for f in range(N):
            W[b, 0, f] = 0.0
            W[b, 1, f] = 0.0
            W[b, 2, f] = 0.0
            gT[b, f] = G[i0 + b, f]
        wi[b, 0] = 0.0
        wi[b, 1] = 0.0
        wi[b, 2] = 0.0
        U[b] = 0.0
        Q[b] = 0.0
    for j in range(i0 + 1, N):
        gj = G[j]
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
            gi = gT[b]
            gii = gd[i]
            gij = gi[j]
            f2 = fn * fn
            f3 = f2 * fn
            # the fit's moments: with Y_g = X_g - X_i, N1 alpha = S1 - k1 Y_j and N2 beta =
            # S2 - k2 Y_j, S1 = V1 - V2, S2 = -V1 + 3 V2 - 2 V3, V_p = U_p / n^p; their norms
            # from U's Gram matrix (kept as frames join) and three dots with Y_j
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
            a0 = k1 * (gii + gij) - mi1
            a1 = mi1 - mj1 + k1 * (gjj - gii)
            b0 = -mi2 - k2 * (gii - gij)
            b1 = mi2 - mj2 - k2 * (2.0 * gij - gii - gjj)
            aa = saa * in1 * in1  # |alpha|^2
            ab = sab * in1 * in2  # <alpha, beta>
            bb = sbb * in2 * in2  # |beta|^2
            # the residual's constants in t = 2 s - 1 (see _row_frames): with
            # a0 + a1 s = a0h + a1h t and b0 + b1 s = b0h + b1h t (per N1, N2), t p1 = p2,
            # t^2 = 1 - 4 p1 and s^2 = s - p1
            a1h = 0.5 * a1 * in1
            a0h = a0 * in1 + a1h
            b1h = 0.5 * b1 * in2
            b0h = b0 * in2 + b1h
            c1 = 2.0 * gij - 2.0 * gii
            c2 = gii + gjj - 2.0 * gij
            kt = 0.5 * (c1 + c2)
            _row_frames(W[b], gi, gj, gd, out, i, j, 2.0 * inv, 2.0 * inv - 1.0,
                        -2.0 * fn * inv2 * in1, 2.0 * inv2 * in1, 2.0 * k1 * in1,
                        2.0 * f2 * inv3 * in2, -6.0 * fn * inv3 * in2, 4.0 * inv3 * in2,
                        -2.0 * k2 * in2, gii + kt, kt, -c2 - 2.0 * a0h - 2.0 * b1h,
                        -2.0 * a1h - 2.0 * b0h, 8.0 * b1h + aa + bb, 2.0 * ab, -4.0 * bb,
                        fn, f2, f3)
            W[b, 0, j] = wj1 + fn * gjj  # frame j joins row i's moments
            W[b, 1, j] = wj2 + f2 * gjj
            W[b, 2, j] = wj3 + f3 * gjj
            wi[b, 0] += fn * gij
            wi[b, 1] += f2 * gij
            wi[b, 2] += f3 * gij
            if n >= MIN_SPAN:
                one[0] = _bits_max(bits, i + 1, j)
                emax = one_f[0]
                if emax <= TINY * n * scale2:
                    emax = cubic_direct(X, i, j, out, alpha, beta)
                    direct += 1
                E[i, j] = w * math.sqrt(emax)
    return direct


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def cubic_table_task(G, gd, X, scale2, sums, E, w, task, n_tasks, count):
    """Task ``task`` of ``n_tasks``: blocks ``task, task + n_tasks, ...`` of LANES rows
    (dealt round-robin, a few per thread, they balance the triangle). ``count`` is
    ``[rows done, rows]``. Returns the number of intervals recomputed directly."""
    N = G.shape[0]
    D = X.shape[1]
    N1, N2, P1, K2 = sums
    B = LANES
    W = np.zeros((B, 3, N))
    gT = np.zeros((B, N))
    wi = np.zeros((B, 3))
    U = np.zeros((B, 3, D))
    Q = np.zeros((B, 6))
    out = np.zeros(N)
    bits = out.view(np.int64)
    one = np.zeros(1, dtype=np.int64)
    alpha = np.zeros(D)
    beta = np.zeros(D)
    n_blocks = (N + B - 1) // B
    count[1] = len(range(task, n_blocks, n_tasks)) * B
    direct = 0
    for blk in range(task, n_blocks, n_tasks):
        i0 = blk * B
        direct += cubic_block(G, gd, X, i0, min(B, N - i0), scale2, N1, N2, P1, K2, W, gT,
                              wi, U, Q, out, bits, one, alpha, beta, E, w)
        count[0] += B
    return direct


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def cubic_intervals(X, a, b, out):
    """out[q] = sqrt(largest squared residual of the cubic fit of (a[q], b[q])), direct."""
    scratch = np.zeros(X.shape[0])
    alpha = np.zeros(X.shape[1])
    beta = np.zeros(X.shape[1])
    for q in range(a.shape[0]):
        out[q] = math.sqrt(cubic_direct(X, a[q], b[q], scratch, alpha, beta))


@njit(cache=True, nogil=True, fastmath=FASTMATH)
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
