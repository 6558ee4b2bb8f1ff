"""error="cubic": its inclusion factors, and what a pruned DP would leave of its table.

A script (not a pytest-benchmark case), for the numbers in values/cubic.py and the cubic rows
of benchmarks/README.md::

    PYTHONPATH=src python benchmarks/cubic_bound.py --kappa 20000
    PYTHONPATH=src python benchmarks/cubic_bound.py --reach smooth --n 2000
    PYTHONPATH=src python benchmarks/cubic_bound.py --reach clip
    PYTHONPATH=src python benchmarks/cubic_bound.py --probes 20000
    PYTHONPATH=src python benchmarks/cubic_bound.py --skip smooth
    PYTHONPATH=src python benchmarks/cubic_bound.py --skip clip

``--kappa M``: the proven factor kappa_m (E[a, b] <= kappa_m E[i, j], m = b - a; values/
cubic.py) for every span m = 4..M, in O(m) each: w_fg = a_f a_g / N1 + b_f b_g / N2 (the
slope directions a = s (1 - s), b = a (2 s - 1) are orthogonal over the frames) changes sign
once in g, so sum_g |w_fg| is two prefix sums; sum_g |R_fg| = 1 - 2 w_ff + sum_g |w_fg|.

``--reach``: on the cubic table of a curve, (1) the minimax DP's column scans (as
``dp.minimax_dp``: i from j - 1 down, stopping once the largest E[i', j] / kappa'_{j - i'}
seen exceeds the best value; kappa' the factor of a sub-interval sharing the end j) at every
level but 2 (which needs E[0, j] only): how deep they reach, and the cost of the rows of the
table they read (row i from i + 1 to its last column read, the table kernel's row-by-row
work, against the full table's N^3 / 6); (2) an oracle: the entries (i, j) some level m
cannot dismiss without their value (C_{m-1}[i] <= C_m[j] and E[i, j] / gamma <= C_m[j],
gamma the looseness of a lower bound), and the cost of the rows that reach them.

``--probes P``: how tight a seeded lower bound is, on P random intervals (i, j) of each curve
(smooth N = 2,000, the clip): the residuals of the fit of (i, j) at the frame where (i, j - 1)
has its largest and at its two neighbours, against E[i, j] (all computed directly).

``--skip``: what a table kernel that skips frames could leave out (issue 22's time target).
Row by row (every N/12-th row), as the table kernel walks j, the in-between frames in blocks of
B frames keep an upper bound on their residual norms: exact when a block is evaluated, and
raised at each later step by a bound on how far the fitted curve moved inside the block
(h_j - h_{j-1} is a cubic d(s) = c1 s + c2 s^2 + c3 s^3 through 0 at the interval's start:
max(|d(s_lo)|, |d(s_hi)|) + w^2 / 8 max |d''|, w = s_hi - s_lo, from the Gram of c1..c3).
A block is evaluated when its bound reaches the interval's maximum (an oracle order: the
maximum's block first) or when it holds a new frame; the rest keep their bound. Prints the
fraction of the table's frames evaluated and, with ``--floors``, what the parts of such a
kernel cost per frame on this machine (the moment update alone, a column at a time and four
at once; the residual pass).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numba
import numpy as np
from numba import njit

import keyposes
from keyposes._kernels.cubic import cubic_direct
from keyposes._prepared import prepare

sys.path.insert(0, os.path.dirname(__file__))
from _curves import smooth_curve  # noqa: E402


@njit(cache=True)
def kappa(m):
    """(kappa_m, kappa'_m): the factor of span m, and without v (a sub-interval that shares
    its end with the interval's)."""
    k = m - 1
    s = np.arange(1, m) / m
    a = s * (1.0 - s)
    b = a * (2.0 * s - 1.0)
    n1 = (a * a).sum()
    n2 = (b * b).sum()
    pa = np.zeros(k + 1)
    pb = np.zeros(k + 1)
    for q in range(k):
        pa[q + 1] = pa[q] + a[q]
        pb[q + 1] = pb[q] + b[q]
    ua = (a * (1.0 - s)).sum() / n1
    ub = (b * (1.0 - s)).sum() / n2
    va = (a * s).sum() / n1
    vb = (b * s).sum() / n2
    two = 0.0
    one = 0.0
    for f in range(k):
        A = a[f] / n1
        B = b[f] / n2
        if B == 0.0:
            tot = abs(A * pa[k])
        else:  # w_fg = a_g (A + B (2 s_g - 1)): one sign change, at s0
            c = np.searchsorted(s, 0.5 * (1.0 - A / B))
            tot = abs(A * pa[c] + B * pb[c]) + abs(A * (pa[k] - pa[c]) + B * (pb[k] - pb[c]))
        r = 1.0 - 2.0 * (A * a[f] + B * b[f]) + tot
        u = abs((1.0 - s[f]) - (a[f] * ua + b[f] * ub))
        v = abs(s[f] - (a[f] * va + b[f] * vb))
        two = max(two, r + u + v)
        one = max(one, r + u)
    return two, one


@njit(cache=True)
def all_levels(E, n):
    """V[m, j] = C_m[j] for every level (the DP of docs/definitions.md on the table)."""
    V = np.full((n + 1, n), np.inf)
    V[1, 0] = 0.0
    for m in range(2, n + 1):
        for j in range(m - 1, n):
            best = np.inf
            for i in range(j - 1, m - 3, -1):
                v = max(V[m - 1, i], E[i, j])
                if v <= best:
                    best = v
            V[m, j] = best
    return V


@njit(cache=True)
def scan_reach(E, V, n, kap1):
    """lo[j]: the lowest row the pruned column scans of levels >= 3 read."""
    lo = np.full(n, n, np.int64)
    for m in range(3, n + 1):
        for j in range(m - 1, n):
            best = V[m, j]  # (the scan's best only falls to it: stopping on it is the latest)
            run = 0.0
            for i in range(j - 1, m - 3, -1):
                if run > best:
                    break
                if V[m - 1, i] <= best:  # else passed over on C_{m-1}[i] alone
                    lo[j] = min(lo[j], i)
                    run = max(run, E[i, j] / kap1[j - i])
    return lo


@njit(cache=True)
def oracle_reach(E, V, n, gamma):
    """last[i]: the last column whose entry (i, j) some level m >= 3 needs; and their count."""
    last = np.zeros(n, np.int64)
    count = 0
    for j in range(2, n):
        for i in range(1, j - 1):
            e = E[i, j] / gamma
            for m in range(3, j + 2):
                C = V[m, j]
                if V[m - 1, i] <= C and e <= C:
                    last[i] = j
                    count += 1
                    break
    return last, count


@njit(cache=True)
def seeded_ratios(X, pairs):
    """E[i, j] / (its largest residual over the seed frame of (i, j - 1) and its neighbours)."""
    out = np.zeros(X.shape[0])
    alpha = np.zeros(X.shape[1])
    beta = np.zeros(X.shape[1])
    ratio = np.empty(pairs.shape[0])
    for q in range(pairs.shape[0]):
        i, j = pairs[q]
        cubic_direct(X, i, j - 1, out, alpha, beta)
        seed = i + 1
        for f in range(i + 1, j - 1):
            if out[f] > out[seed]:
                seed = f
        e = cubic_direct(X, i, j, out, alpha, beta)
        lb = max(out[seed], out[max(seed - 1, i + 1)], out[min(seed + 1, j - 1)])
        ratio[q] = math.sqrt(e / lb) if lb > 0 else np.inf
    return ratio


def row_work(last, n):
    """The rows' frame work (row i up to column last[i]; row 0 whole) / the table's."""
    work = sum(max(int(last[i]) - i, 0) ** 2 / 2.0 for i in range(1, n)) + (n - 1) ** 2 / 2.0
    return work / (n**3 / 6.0)


@njit(cache=True)
def skip_row(X, i, B):
    """(frames evaluated, frames) along row i with blocks of B frames (``--skip``)."""
    N, D = X.shape
    r2 = np.zeros(N)
    al = np.zeros(D)
    be = np.zeros(D)
    al0 = np.zeros(D)
    be0 = np.zeros(D)
    nb = N // B + 2
    bub = np.zeros(nb)
    acc = np.zeros(nb)
    seen = np.zeros(nb, np.bool_)
    r = np.zeros(N)
    ev = 0
    tot = 0
    for j in range(i + 5, N):
        n = j - i
        cubic_direct(X, i, j, r2, al, be)  # the fit's squared residuals and its slopes
        r[i + 1 : j] = np.sqrt(r2[i + 1 : j])
        E = r[i + 1 : j].max()
        lam = n / (n - 1.0)
        v1 = (X[j] - X[i] + al - be) - lam * (X[j - 1] - X[i] + al0 - be0)
        v2 = (3 * be - al) - lam * lam * (3 * be0 - al0)
        v3 = 2 * (lam ** 3 * be0 - be)
        g = np.array([(v1 * v1).sum(), (v1 * v2).sum(), (v1 * v3).sum(), (v2 * v2).sum(),
                      (v2 * v3).sum(), (v3 * v3).sum()])
        margin = 1e-9 * (1.0 + E)
        for b in range((i + 1) // B, (j - 1) // B + 1):
            lo = max(b * B, i + 1)
            hi = min(b * B + B, j)
            tot += hi - lo
            full = hi == b * B + B
            if seen[b] and full:  # the block's bound, raised by the curve's move in it
                sl = (lo - i) / n
                sh = (hi - 1 - i) / n
                qa = sl * sl * (g[0] + sl * (2 * g[1] + sl * (2 * g[2] + g[3] + sl * (
                    2 * g[4] + sl * g[5]))))
                qb = sh * sh * (g[0] + sh * (2 * g[1] + sh * (2 * g[2] + g[3] + sh * (
                    2 * g[4] + sh * g[5]))))
                w = sh - sl
                acc[b] += (np.sqrt(max(qa, qb, 0.0)) + w * w / 8 * (
                    2 * np.sqrt(g[3]) + 6 * sh * np.sqrt(g[5])) + margin)
            if not (seen[b] and full) or bub[b] + acc[b] >= E:
                bub[b] = r[lo:hi].max()
                acc[b] = 0.0
                seen[b] = full
                ev += hi - lo
        al0[:] = al
        be0[:] = be
    return ev, tot


@njit(cache=True, fastmath=True)
def _update1(W, g, a):
    """The table kernel's moment update for one column (its views, its three products)."""
    W1 = W[0]
    W2 = W[1]
    W3 = W[2]
    for q in range(g.shape[0]):
        x = g[q]
        W1[q] += a * x
        W2[q] += a * x
        W3[q] += a * x


@njit(cache=True, fastmath=True)
def _update4(W, G, a):
    """The same for four columns at once (W loaded and stored once for four)."""
    W1 = W[0]
    W2 = W[1]
    W3 = W[2]
    g0 = G[0]
    g1 = G[1]
    g2 = G[2]
    g3 = G[3]
    for q in range(g0.shape[0]):
        x0 = g0[q]
        x1 = g1[q]
        x2 = g2[q]
        x3 = g3[q]
        W1[q] = (((W1[q] + a * x0) + a * x1) + a * x2) + a * x3
        W2[q] = (((W2[q] + a * x0) + a * x1) + a * x2) + a * x3
        W3[q] = (((W3[q] + a * x0) + a * x1) + a * x2) + a * x3


def floors(n=1000, lanes=16, reps=2000):
    """ns per frame of the moment update (one column at a time, four at once) on ``lanes``
    rows' moments of ``n`` frames, and of the table kernel itself (per interval-frame, one
    thread, N = 2,000)."""
    rng = np.random.default_rng(0)
    Ws = [rng.random((3, n)) for _ in range(lanes)]
    G = rng.random((4, n))
    _update1(Ws[0], G[0], 1e-9)
    _update4(Ws[0], G, 1e-9)
    out = []
    for k in (1, 4):
        t = time.perf_counter()
        for W in Ws:
            for _ in range(reps // k):
                if k == 1:
                    _update1(W, G[0], 1e-9)
                else:
                    _update4(W, G, 1e-9)
        out.append((time.perf_counter() - t) / (lanes * reps * n) * 1e9)
    X = prepare(smooth_curve(2000), error="cubic").X
    keyposes.error_table(X[:50], error="cubic")
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        t = time.process_time()
        keyposes.error_table(X, error="cubic")
        table = (time.process_time() - t) / (2000 ** 3 / 6) * 1e9
    finally:
        numba.set_num_threads(old)
    return out[0], out[1], table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kappa", type=int, default=0, metavar="M")
    ap.add_argument("--reach", choices=["smooth", "clip"])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--gamma", default="1,1.01,1.03,1.1")
    ap.add_argument("--probes", type=int, default=0, metavar="P")
    ap.add_argument("--skip", choices=["smooth", "clip"])
    ap.add_argument("--blocks", default="16,32,64")
    ap.add_argument("--floors", action="store_true")
    args = ap.parse_args(argv)
    if args.kappa:
        t = time.perf_counter()
        K = np.array([kappa(m) for m in range(4, args.kappa + 1)])
        print(f"spans 4..{args.kappa} ({time.perf_counter() - t:.1f} s)")
        for m in (4, 5, 8, 13, 50, 100, 1000, 5000, 10000, 20000):
            if m <= args.kappa:
                print(f"  m = {m:6d}: kappa {K[m - 4, 0]:.6f}, sharing an end {K[m - 4, 1]:.6f}")
        print(f"  largest: kappa {K[:, 0].max():.6f} (m = {4 + K[:, 0].argmax()}), sharing an "
              f"end {K[:, 1].max():.6f} (m = {4 + K[:, 1].argmax()})")
    if args.reach:
        if args.reach == "smooth":
            X = smooth_curve(args.n)
        else:
            X = keyposes.curve_from_animation(keyposes.sample("jumps")).positions
        n = X.shape[0]
        E = keyposes.error_table(X, error="cubic")
        V = all_levels(E, n)
        kap1 = np.ones(n)
        for m in range(4, n):
            kap1[m] = kappa(m)[1]
        lo = scan_reach(E, V, n, kap1)
        last = np.zeros(n, np.int64)
        for j in range(n):
            if lo[j] < j:
                last[lo[j]:j] = np.maximum(last[lo[j]:j], j)
        depth = np.mean([(j - lo[j]) / j for j in range(2, n) if lo[j] < n])
        print(f"{args.reach}, N = {n}: column scans pruned at kappa' reach {depth:.1%} of each "
              f"column (mean); their rows cost {row_work(last, n):.1%} of the table")
        for g in (float(v) for v in args.gamma.split(",")):
            last, count = oracle_reach(E, V, n, g)
            print(f"  oracle, lower bounds within {g:g}x: {count / (n * n / 2):.1%} of the "
                  f"entries, their rows {row_work(last, n):.1%} of the table")

    if args.probes:
        rng = np.random.default_rng(0)
        for name in ("smooth", "clip"):
            X = (smooth_curve(args.n) if name == "smooth" else
                 keyposes.curve_from_animation(keyposes.sample("jumps")).positions)
            X = prepare(X, error="cubic").X
            n = X.shape[0]
            i = rng.integers(0, n - 6, args.probes)
            j = np.minimum(i + rng.integers(6, n, args.probes), n - 1)
            keep = j - i >= 6
            r = seeded_ratios(X, np.stack([i[keep], j[keep]], 1).astype(np.int64))
            print(f"{name}, N = {n}, {keep.sum()} intervals: seeded bound exact in "
                  f"{np.mean(r <= 1.0):.1%}, within 1.001x {np.mean(r <= 1.001):.1%}, 1.01x "
                  f"{np.mean(r <= 1.01):.1%}, 1.1x {np.mean(r <= 1.1):.1%}")

    if args.skip:
        X = (smooth_curve(args.n) if args.skip == "smooth" else
             keyposes.curve_from_animation(keyposes.sample("jumps")).positions)
        X = prepare(X, error="cubic").X
        n = X.shape[0]
        for B in (int(v) for v in args.blocks.split(",")):
            ev = tot = 0
            for i in range(0, n - 10, n // 12):
                e, t = skip_row(X, i, B)
                ev += e
                tot += t
            print(f"{args.skip}, N = {n}, blocks of {B}: {ev / tot:.1%} of the frames "
                  f"evaluated (rows every {n // 12})")
    if args.floors:
        one, four, table = floors()
        print(f"moment update: {one:.3f} ns a frame a column one column at a time, {four:.3f} "
              f"four at once; the table kernel: {table:.3f} ns an interval-frame (one thread)")


if __name__ == "__main__":
    main()
