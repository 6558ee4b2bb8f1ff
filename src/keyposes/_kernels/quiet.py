"""The lazy DP's quiet runs (``lazy.py``, docs/lazy.md): near-holds, where the table
recomputes every entry directly from ``X`` (O(D) a frame) because the Gram form has cancelled,
bounded instead from a Gram matrix of the run's own frames (O(1) a frame).

A quiet run is frames s..e whose residuals from the line through X_s and X_e are all tiny
next to the data's size (``keyposes._quiet`` finds them and says why every entry (i, j) with
s <= i < j <= e is then one the table recomputes directly). Interpolation residuals do not
change when a line in time is subtracted from the frames, so the Gram matrix ``Gq`` of
``Y = X[s:e+1] - line`` gives each frame's residual without the cancellation, to within a
rounding bound: a direct value d of frame f (``table.interp_sq_frame``) and the run's Gram
value g of the same frame satisfy ``low(g) <= d <= high(g)``, with constants per run
(``qc[q] = (DV, DG, GAM)``, derived in ``keyposes._quiet``):

    |r|  in [sqrt(g - DG) - DV, sqrt(g + DG) + DV]     (r: the direct form's residual vector)
    d    in [(1 - GAM) |r|^2, (1 + GAM) |r|^2]

Both bounds increase with g, so a scan keeps only the largest g (the lazy DP's partial
maximum, ``mf[i, LB]``) and ``low`` of it is a lower bound on the entry's direct maximum; an
entry is completed by the direct values of the few frames whose ``high(g)`` reaches that bound
(:func:`quiet_exact`): bitwise the maximum of every frame's, as the table has it.

Layouts: ``qid[f]`` frame f's run or -1 (empty: no run); run q's Gram matrix (frames s..e,
L = e - s + 1) is ``GQ[base:base + L * L]``, G_q[a, b] = ``GQ[qrow[a] + b]`` for frames a, b
of the run (``qrow[a] = base + (a - s) L - s``); ``gq[f]`` its diagonal; ``qc[q]`` its
constants (DV, DG, GAM).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.entries import (
    ARGD,
    ARGF,
    C2,
    EV,
    GIJ,
    LB,
    Q2,
    QRUN,
    direct_scan,
    held_candidate,
)
from keyposes._kernels.lazy_ops import max2, min2
from keyposes._kernels.table import interp_term

# qc[q]: the bounds' constants, an upper bound on every entry inside the run (table units) and
# its first frame
DV, DG, GAM, EBAR, QSTART = 0, 1, 2, 3, 4
# The bounds' own rounding (a few operations, each off by at most eps / 2 relative), by far.
SLACK = 1e-12


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def quiet_low(g, dv, dg, gam):
    """A lower bound on the direct value of a frame whose run's Gram value is ``g`` (and on
    the largest direct value of frames whose largest Gram value is ``g``), with the run's
    constants ``qc[q, :3]``. Scalars only, so not inlined: LLVM inlines it (an array argument
    would cost its reference count, atomic, at every call)."""
    r = math.sqrt(max2(g - dg, 0.0)) * (1.0 - SLACK) - dv * (1.0 + SLACK)
    if r <= 0.0:
        return 0.0
    return (1.0 - gam) * (1.0 - SLACK) * (r * r)


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def quiet_cut(low, dv, dg, gam):
    """The least run Gram value whose frame's direct value may reach ``low`` (an underestimate:
    a frame below it has ``high(g) < low``), as :func:`quiet_low`."""
    z = math.sqrt(low / (1.0 + gam)) * (1.0 - SLACK) - dv * (1.0 + SLACK)
    if z <= 0.0:
        return -math.inf
    return z * z * (1.0 - SLACK) - dg * (1.0 + SLACK)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def quiet_column(qid, qc, a, j):
    """qsl: column j's quiet run is its local frames qsl .. j - 1 (j: none; segment from
    frame a)."""
    q = qid[a + j]
    return max2(np.int64(qc[q, QSTART]) - a, 0) if q >= 0 else np.int64(j)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def quiet_candidate(V, vbuf, vb, flushed, runv, runs, m, qsl, hs, j, qc, q, best, arg, alive,
                    na, stats):
    """The frames i = max(qsl, m - 2) .. j - 1 of column j's quiet run as one candidate at
    level m, as ``entries.held_candidate`` the held frames: their least (C_{m-1}[i], i) (the
    running minimum in ``runv``, ``runs``), whose value max(C_{m-1}[i], E[i, j]) is
    C_{m-1}[i] bitwise when it is at least qc[q, EBAR] (at least every entry of the run q);
    (best, arg, na, qsl) with it. If not, the run's frames (below the held ones, from
    ``hs``) join the live candidates ``alive[:na]`` (all below qsl), from this level on
    (qsl = j)."""
    pq, iq = held_candidate(V, vbuf, vb, flushed, runv, runs, m, qsl, j)
    stats[1] += 1
    if (iq < 0) | (pq < qc[q, EBAR]):
        for i1 in range(max2(qsl, m - 2), min2(hs, j)):
            alive[na] = i1
            na += 1
        return best, arg, na, j
    if (pq < best) | ((pq == best) & (iq < arg)):
        return pq, iq, na, qsl
    return best, arg, na, qsl


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def quiet_start(qid, GQ, gq, qrow, fa, fb, mi, mf, scr, i):
    """Entry (fa, fb) of the lazy DP's memo row i (lazy.py), just started: its quiet run q
    (mi[i, QRUN], -1 for none), returned; in one, its run's G_q[fa, fb] and |Y_fb - Y_fa|^2
    in mf[i, GIJ], mf[i, C2], and scr[Q2, i] (see :func:`quiet_scan`) 0."""
    q = qid[fa] if qid[fb] == qid[fa] else -1
    mi[i, QRUN] = q
    if q >= 0:
        mf[i, GIJ] = GQ[qrow[fa] + fb]
        mf[i, C2] = gq[fa] + gq[fb] - 2.0 * mf[i, GIJ]
        scr[Q2, i] = 0.0
    return q


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def quiet_grow(GQ, gq, qrow, qc, q, fa, fb, f0, f1, inv, pm, fm, mi, mf, scr, i):
    """:func:`quiet_scan` of memo row i's entry (fa, fb), of run q, over frames f0..f1, and
    the lower bound on its direct values (mf[i, EV] at mi[i, ARGD], see entries.ARGD);
    (pm, fm)."""
    pm, fm, scr[Q2, i] = quiet_scan(GQ, gq, qrow[fa], qrow[fb], fa, f0, f1, inv, mf[i, GIJ],
                                    mf[i, C2], pm, fm, scr[Q2, i])
    mf[i, EV] = quiet_low(pm, qc[q, DV], qc[q, DG], qc[q, GAM])
    mi[i, ARGD] = fm
    return pm, fm


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def quiet_scan(GQ, gq, ra, rb, fa, f0, f1, inv, gij, c2, pm, fm, p2):
    """The largest run Gram value ``pm`` of entry (fa, fb) (at frame ``fm``) and ``p2``, at
    least every other frame's, grown over frames f0..f1 of its run (``ra``, ``rb``:
    ``qrow[fa]``, ``qrow[fb]``; ``gij`` = G_q[fa, fb], ``c2`` = |Y_fb - Y_fa|^2), in two
    chains; (pm, fm, p2)."""
    gii = gq[fa]
    c1 = 2.0 * gij - 2.0 * gii
    pm1 = -math.inf  # the second chain's (pm, fm, p2)
    fm1 = fm
    p21 = -math.inf
    f = f0
    while f < f1:
        g0 = GQ[ra + f]
        v0 = interp_term(gq[f] - 2.0 * g0 + gii, g0, GQ[rb + f], c1, c2, (f - fa) * inv)
        g1 = GQ[ra + f + 1]
        v1 = interp_term(gq[f + 1] - 2.0 * g1 + gii, g1, GQ[rb + f + 1], c1, c2,
                         (f + 1 - fa) * inv)
        p2 = max2(p2, min2(v0, pm))  # (the old maximum's value, or this one)
        p21 = max2(p21, min2(v1, pm1))
        if v0 > pm:
            pm = v0
            fm = f
        if v1 > pm1:
            pm1 = v1
            fm1 = f + 1
        f += 2
    if f == f1:
        g0 = GQ[ra + f]
        v0 = interp_term(gq[f] - 2.0 * g0 + gii, g0, GQ[rb + f], c1, c2, (f - fa) * inv)
        p2 = max2(p2, min2(v0, pm))
        if v0 > pm:
            pm = v0
            fm = f
    if pm1 > pm:
        p2 = max2(max2(p2, p21), pm)
        pm = pm1
        fm = fm1
    else:
        p2 = max2(max2(p2, p21), pm1)
    return pm, fm, p2


@njit(cache=True, nogil=True, fastmath=FASTMATH, no_cpython_wrapper=True,
      no_cfunc_wrapper=True)
def quiet_exact(X, GQ, gq, qrow, qc, fa, fb, inv, mi, mf, scr, i, stats):
    """The direct maximum of memo row i's entry (fa, fb), of run q = mi[i, QRUN], every frame
    scanned (``gmax`` its largest run Gram value, at frame ``fmax``, every other frame's at
    most ``g2``: mf[i, LB], mi[i, ARGF], scr[Q2, i]), into mf[i, EV] (its frame
    mi[i, ARGD]), bitwise that of every frame's direct value: only the frames whose direct
    value may reach ``quiet_low(gmax)`` are computed directly (``stats[7]`` counts them), by
    ``entries.direct_scan``: frame fmax alone when g2 is below the cut, as it is unless two
    frames nearly tie."""
    q = mi[i, QRUN]
    gij = mf[i, GIJ]
    c2 = mf[i, C2]
    gmax = mf[i, LB]
    fmax = mi[i, ARGF]
    g2 = scr[Q2, i]
    cut = quiet_cut(quiet_low(gmax, qc[q, DV], qc[q, DG], qc[q, GAM]), qc[q, DV], qc[q, DG],
                    qc[q, GAM])
    mf[i, EV] = 0.0
    mi[i, ARGD] = fmax
    if g2 < cut:
        stats[7] += 1
        direct_scan(X, fa, fb, fmax, fmax, inv, mi, mf, i)
        return
    ra = qrow[fa]
    rb = qrow[fb]
    gii = gq[fa]
    c1 = 2.0 * gij - 2.0 * gii
    for f in range(fa + 1, fb):
        g0 = GQ[ra + f]
        v = interp_term(gq[f] - 2.0 * g0 + gii, g0, GQ[rb + f], c1, c2, (f - fa) * inv)
        if v >= cut:
            stats[7] += 1
            direct_scan(X, fa, fb, f, f, inv, mi, mf, i)
