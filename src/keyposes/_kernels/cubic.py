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
(``_prepared.gram``), read by rows; ``E`` (N, N) receives the table's upper triangle, each
task writing only its own rows ``E[i, i + 4:]``.

Gram form. With a_f = <z_f, alpha>, b_f = <z_f, beta>:

    |r_f|^2 = |z_f|^2 - 2 phi1_f a_f - 2 phi2_f b_f + phi1_f^2 |alpha|^2 + phi2_f^2 |beta|^2
              + 2 phi1_f phi2_f <alpha, beta>

|z_f|^2 is the interpolation residual's Gram form (``_kernels/table.py``); N1 a_f =
<z_f, S1> - k1 (<z_f, X_i> + <z_f, X_j>) with S1 = sum_g phi1_g X_g and k1 = sum phi1 s, and
<X_f, S1> = (n W1(f) - W2(f)) / n^2 from the moments W_p(f) = sum over i < g < j of
(g - i)^p G[f, g] (p = 1..3; phi2 likewise, with W3 and k2 = sum phi2 s, sum phi2 being 0).
The parts of a_f, b_f that depend on the interval only are constants a0 + a1 s, b0 + b1 s
(:func:`_lane_constants`), and |alpha|^2 = sum phi1 a / N1 etc. come from the same sums. Row
i keeps the moments of every frame and adds the term of g = j as j grows, so an interval
costs O(n) (about 40 flops per frame) and the table O(N^3 / 6) frames; LANES rows run
together as vector lanes. Intervals whose largest squared residual is tiny next to the data
(the Gram form has cancelled there) are recomputed directly from ``X``, O(n D).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE as FASTMATH

# An interval whose largest squared residual from the Gram form is below TINY * n * (the
# largest squared norm of the detrended data) is recomputed directly (measured: the Gram
# form's error is a few 1e-14 n of that; see tests/test_cubic.py).
TINY = 1e-9
# Shortest interval with a residual: n <= 3 frames apart fit exactly.
MIN_SPAN = 4


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def basis_sums(N):
    """(N1, N2, P1, K2) by interval length n = 0..N-1: sum phi1^2, sum phi2^2, sum phi1 and
    sum phi2 s over the in-between frames s = m / n, m = 1..n-1 (zeros for n < 2)."""
    N1 = np.zeros(N)
    N2 = np.zeros(N)
    P1 = np.zeros(N)
    K2 = np.zeros(N)
    for n in range(2, N):
        inv = 1.0 / n
        for m in range(1, n):
            s = m * inv
            p1 = s * (1.0 - s)
            p2 = p1 * (2.0 * s - 1.0)
            N1[n] += p1 * p1
            N2[n] += p2 * p2
            P1[n] += p1
            K2[n] += p2 * s
    return N1, N2, P1, K2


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


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _max_range(a, lo, hi):
    """max(0, a[lo:hi]) in four independent chains."""
    e0 = e1 = e2 = e3 = 0.0
    f = lo
    while f + 3 < hi:
        e0 = max(e0, a[f])
        e1 = max(e1, a[f + 1])
        e2 = max(e2, a[f + 2])
        e3 = max(e3, a[f + 3])
        f += 4
    while f < hi:
        e0 = max(e0, a[f])
        f += 1
    return max(max(e0, e1), max(e2, e3))


# Rows of the table computed together as vector lanes (as _kernels/table.py's BLOCK): each
# later row of G is read once per block, and the lanes' sums are independent.
LANES = 32
# Slots of the per-lane constants (rows of ``k`` in cubic_block).
(_INV, _FN, _K1, _K2, _IN1, _IN2, _SA1, _SA2, _SB2, _WJ1, _WJ2, _WJ3, _A0, _A1, _B0, _B1,
 _AA, _AB, _BB, _C1, _C2, _GII, _E, _N_K) = range(24)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _lane_setup(k, j, i0, gd, wi, N1, N2, P1, K2):
    """Per-lane constants of the intervals (i0 + b, j) that depend on n only, and zeroed sums."""
    for b in range(LANES):
        n = max(j - i0 - b, 0)
        fn = float(max(n, 1))
        k[_INV, b] = 1.0 / fn
        k[_FN, b] = fn
        k[_K1, b] = 0.5 * P1[n]
        k[_K2, b] = K2[n]
        k[_IN1, b] = 1.0 / N1[n] if N1[n] > 0.0 else 0.0
        k[_IN2, b] = 1.0 / N2[n] if N2[n] > 0.0 else 0.0
        k[_GII, b] = gd[i0 + b]
        for q in (_SA1, _SA2, _SB2, _WJ1, _WJ2, _WJ3, _E):
            k[q, b] = 0.0


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def _lane_pass1(k, b, f, i0, gjf, wk):
    """Frame f of lane b: the j-row moments, the frame's parts of <z_f, alpha> and
    <z_f, beta> (into ea, eb) and their weighted sums."""
    m = float(f - i0 - b)
    s = m * k[_INV, b]
    p1 = s * (1.0 - s)
    p2 = p1 * (2.0 * s - 1.0)
    v = m * gjf
    k[_WJ1, b] += v
    v *= m
    k[_WJ2, b] += v
    k[_WJ3, b] += v * m
    fn = k[_FN, b]
    inv2 = k[_INV, b] * k[_INV, b]
    gif = wk[f, 5, b]
    w1 = wk[f, 0, b]
    w2 = wk[f, 1, b]
    m1 = (fn * w1 - w2) * inv2
    m2 = (3.0 * fn * w2 - fn * fn * w1 - 2.0 * wk[f, 2, b]) * (inv2 * k[_INV, b])
    a = m1 - k[_K1, b] * (gif + gjf)
    c = m2 + k[_K2, b] * (gif - gjf)
    wk[f, 3, b] = a
    wk[f, 4, b] = c
    k[_SA1, b] += p1 * a
    k[_SA2, b] += p2 * a
    k[_SB2, b] += p2 * c


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def _lane_pass2(k, b, f, i0, gjf, gdf, wk):
    """Frame f of lane b: its squared residual into the lane's maximum, then g = j added to
    its moments (for the longer intervals)."""
    m = float(f - i0 - b)
    s = m * k[_INV, b]
    p1 = s * (1.0 - s)
    p2 = p1 * (2.0 * s - 1.0)
    gif = wk[f, 5, b]
    a = (wk[f, 3, b] + k[_A0, b] + k[_A1, b] * s) * k[_IN1, b]
    c = (wk[f, 4, b] + k[_B0, b] + k[_B1, b] * s) * k[_IN2, b]
    gii = k[_GII, b]
    pff = gdf - 2.0 * gif + gii
    z2 = pff + s * (2.0 * gif - 2.0 * gjf + k[_C1, b] + s * k[_C2, b])
    r2 = (z2 - 2.0 * (p1 * a + p2 * c)
          + p1 * p1 * k[_AA, b] + p2 * p2 * k[_BB, b] + 2.0 * p1 * p2 * k[_AB, b])
    k[_E, b] = max(k[_E, b], r2)
    fn = k[_FN, b]
    v = fn * gjf
    wk[f, 0, b] += v
    v *= fn
    wk[f, 1, b] += v
    wk[f, 2, b] += v * fn


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _lane_constants(k, j, gd, wk, wi):
    """Per-lane constants of the residuals from the sums of pass 1 (module docstring)."""
    gjj = gd[j]
    for b in range(LANES):
        fn = k[_FN, b]
        inv2 = k[_INV, b] * k[_INV, b]
        inv3 = inv2 * k[_INV, b]
        gii = k[_GII, b]
        gij = wk[j, 5, b]
        k1 = k[_K1, b]
        k2 = k[_K2, b]
        mi1 = (fn * wi[0, b] - wi[1, b]) * inv2
        mj1 = (fn * k[_WJ1, b] - k[_WJ2, b]) * inv2
        mi2 = (3.0 * fn * wi[1, b] - fn * fn * wi[0, b] - 2.0 * wi[2, b]) * inv3
        mj2 = (3.0 * fn * k[_WJ2, b] - fn * fn * k[_WJ1, b] - 2.0 * k[_WJ3, b]) * inv3
        a0 = k1 * (gii + gij) - mi1
        a1 = mi1 - mj1 + k1 * (gjj - gii)
        b0 = -mi2 - k2 * (gii - gij)
        b1 = mi2 - mj2 - k2 * (2.0 * gij - gii - gjj)
        in1 = k[_IN1, b]
        in2 = k[_IN2, b]
        k[_A0, b] = a0
        k[_A1, b] = a1
        k[_B0, b] = b0
        k[_B1, b] = b1
        k[_AA, b] = (k[_SA1, b] + (a0 + 0.5 * a1) * 2.0 * k1) * in1 * in1
        k[_AB, b] = (k[_SA2, b] + a1 * k2) * in1 * in2
        k[_BB, b] = (k[_SB2, b] + b1 * k2) * in2 * in2
        k[_C2, b] = gii + gjj - 2.0 * gij
        k[_C1, b] = 2.0 * gij - 2.0 * gii


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def cubic_block(G, gd, X, i0, scale2, N1, N2, P1, K2, wk, k, wi, out, alpha, beta, E, w):
    """Rows i0 .. i0 + LANES - 1 of the table (all < N) as vector lanes: ``E[i0 + b, j]`` for
    j >= i0 + b + 4. Scratch: the lanes' moments ``W1..W3``, ``ea``, ``eb`` and their rows
    of G ``gT[f, b] = G[i0 + b, f]``, all (N, LANES); ``k`` (_N_K, LANES), ``wi`` (3,
    LANES), ``out`` (N,), ``alpha``, ``beta`` (D,). Returns the intervals recomputed
    directly."""
    N = G.shape[0]
    B = LANES
    direct = 0
    for f in range(i0, N):
        for b in range(B):
            wk[f, 0, b] = 0.0
            wk[f, 1, b] = 0.0
            wk[f, 2, b] = 0.0
            wk[f, 5, b] = G[i0 + b, f]
    for b in range(B):
        wi[0, b] = 0.0
        wi[1, b] = 0.0
        wi[2, b] = 0.0
    for j in range(i0 + 1, N):
        gj = G[j]
        _lane_setup(k, j, i0, gd, wi, N1, N2, P1, K2)
        top = min(i0 + B, j)
        for f in range(i0 + 1, top):  # frames inside the block: lanes with i0 + b < f
            gjf = gj[f]
            for b in range(f - i0):
                _lane_pass1(k, b, f, i0, gjf, wk)
        for f in range(top, j):
            gjf = gj[f]
            for b in range(B):
                _lane_pass1(k, b, f, i0, gjf, wk)
        _lane_constants(k, j, gd, wk, wi)
        for f in range(i0 + 1, top):
            gjf = gj[f]
            gdf = gd[f]
            for b in range(f - i0):
                _lane_pass2(k, b, f, i0, gjf, gdf, wk)
        for f in range(top, j):
            gjf = gj[f]
            gdf = gd[f]
            for b in range(B):
                _lane_pass2(k, b, f, i0, gjf, gdf, wk)
        gjj = gd[j]
        for b in range(min(B, j - i0)):  # frame j joins the moments of lane b (i0 + b < j)
            fn = float(j - i0 - b)
            wk[j, 0, b] = k[_WJ1, b] + fn * gjj
            wk[j, 1, b] = k[_WJ2, b] + fn * fn * gjj
            wk[j, 2, b] = k[_WJ3, b] + fn * fn * fn * gjj
            v = wk[j, 5, b]
            wi[0, b] += fn * v
            wi[1, b] += fn * fn * v
            wi[2, b] += fn * fn * fn * v
            n = j - i0 - b
            if n >= MIN_SPAN:
                emax = k[_E, b]
                if emax <= TINY * n * scale2:
                    emax = cubic_direct(X, i0 + b, j, out, alpha, beta)
                    direct += 1
                E[i0 + b, j] = w * math.sqrt(max(emax, 0.0))
    return direct


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def cubic_table_task(G, gd, X, scale2, sums, E, w, task, n_tasks, count):
    """Task ``task`` of ``n_tasks``: blocks ``task, task + n_tasks, ...`` of LANES rows
    (dealt round-robin, a few per thread, they balance the triangle); the rows of a last
    partial block (fewer than LANES intervals each) directly. ``count`` is ``[rows done,
    rows]``. Returns the number of intervals recomputed directly."""
    N = G.shape[0]
    N1, N2, P1, K2 = sums
    B = LANES
    wk = np.zeros((N, 6, B))
    k = np.zeros((_N_K, B))
    wi = np.zeros((3, B))
    out = np.zeros(N)
    alpha = np.zeros(X.shape[1])
    beta = np.zeros(X.shape[1])
    n_blocks = (N + B - 1) // B
    count[1] = len(range(task, n_blocks, n_tasks)) * B
    direct = 0
    for blk in range(task, n_blocks, n_tasks):
        i0 = blk * B
        if i0 + B <= N:
            direct += cubic_block(G, gd, X, i0, scale2, N1, N2, P1, K2, wk, k, wi, out,
                                  alpha, beta, E, w)
        else:
            for i in range(i0, N):
                for j in range(i + MIN_SPAN, N):
                    E[i, j] = w * math.sqrt(cubic_direct(X, i, j, out, alpha, beta))
                    direct += 1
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
