"""The lazy DP's entries (``lazy.py``): their modes, the memo's layout and bounds, the scans of
the LINE, SPHERES and CUBIC modes and completing their entries, and merging revived candidates
into the live list.

Each is a constant or a small kernel of the sweep in ``lazy.py``; kept apart so that the sweep's
module holds the sweep. The ``inline="always"`` ones are inlined into the sweep before typing,
so an array argument is a plain variable there, not a call's reference count; a call in
another mode's branch is pruned before inlining, so it costs that mode's kernel nothing.
"""

import math

from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.cubic import (
    MIN_SPAN,
    cubic_direct,
    frame_term,
    interval_constants,
)
from keyposes._kernels.cubic import TINY as CUBIC_TINY
from keyposes._kernels.lazy_ops import max2
from keyposes._kernels.table import (
    interp_sq_frame,
    interp_term,
    interval_error,
    line_gram,
    line_sq_frame,
    sphere_arcs,
    sphere_exact,
)

# Entry modes: interpolation error of positions only (Gram partial maxima, exact when
# complete), line error (Gram values minus their rounding bound), sphere parts (exact per
# frame, the table's bound-guided maximum when complete), no part with a weight (E = 0),
# cubic error (the table's frame values from the frame moments and the intervals' records,
# exact per frame; see cubic_scan).
INTERP, LINE, SPHERES, ZERO, CUBIC = 0, 1, 2, 3, 4
# CUBIC mode: a lower bound is its partial maximum's w sqrt(.) less this relative margin
# (computed as sqrt(w^2 .), which may round above w sqrt(.)); intervals shorter than
# CUBIC_SPAN frames are fitted exactly (E = 0, as the table).
CUBIC_SLACK = 1e-14
CUBIC_SPAN = MIN_SPAN
# Sphere parts: a partial maximum prunes only this far below its value. The table evaluates
# the exact arcsine form only where its cheaper slerp bounds reach the largest lower bound
# (sphere.sphere_interval), and those bounds round differently (measured: on a held pose the
# exact form's largest value, 1.9e-33, sat at a frame whose bound was 0, so the table's entry
# is 0). The bounds' slerp points are off by at most ~(n + 4) 4 eps on the unit sphere over
# an interval of n frames, which moves a squared chord by at most 4 times that: an absolute
# allowance of SPHERE_ROUND (n + 4) sum(wr^2), and a relative SPHERE_SLACK beyond
# sphere.BOUND_MARGIN.
SPHERE_SLACK = 1e-7
SPHERE_ROUND = 64.0 * 2.220446049250313e-16
# Memo of the column's entries, one record per local row i (one cache line each):
# mi[i, STAMP] (the column the rest is for), mi[i, STATE], the scanned frames mi[i, LO] ..
# mi[i, HI], the frame of the partial maximum mi[i, ARGF], and (across columns) the scan seed
# mi[i, SEED]; mf[i, LB] the partial maximum (squared kernel units), mf[i, EV] the complete
# entry (table units), mf[i, GIJ] = G[i, j] and mf[i, C2] = |X_j - X_i|^2 (interp_term).
# INTERP mode, while the partial maximum is at most TINY times the data's (where the table
# recomputes the entry directly): mf[i, EV] holds the partial maximum of the direct values
# (table.interp_sq_frame) over the same frames, at frame mi[i, ARGD], until complete.
STAMP, STATE, LO, HI, ARGF, SEED, ARGD, QRUN = 0, 1, 2, 3, 4, 5, 6, 7
LB, EV, GIJ, C2 = 0, 1, 2, 3
UNTOUCHED, PARTIAL, DONE = 0, 1, 2
# Rows of the running minima over held frames (runs[row, m], see held_candidate).
RUN_START, RUN_UPTO, RUN_ARG = 0, 1, 2
# Scratch rows of the table kernels (scr[OUT], ...), length N; scr[Q2, i]: a quiet run's
# entry (i, j), a bound on its Gram values but the largest (see quiet.quiet_scan).
OUT, PF, SLO, SHI, Q2 = 0, 1, 2, 3, 4


def entry_mode(n_spheres, has_pos, line, cubic=False):
    """The entry mode of a curve: SPHERES with sphere parts, ZERO without any part with a
    weight, CUBIC for cubic error, LINE for line error, INTERP otherwise."""
    if n_spheres > 0:
        return SPHERES
    if not has_pos:
        return ZERO
    if cubic:
        return CUBIC
    return LINE if line else INTERP


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def lower_bound(mode, lb, lbd, sph_abs, w2, scale, tiny):
    """A lower bound, in the table's units, on an entry whose partial maximum is ``lb``
    (``sph_abs``: the sphere parts' absolute allowance for this interval, see SPHERE_ROUND;
    CUBIC mode: the largest squared residual the table recomputes directly, at least
    ``cubic.TINY`` n scale2; ``lbd``: INTERP mode, the direct values' partial maximum, see
    ARGD). Scalars only, so not inlined: compiled once for every mode, and LLVM inlines it."""
    if mode == CUBIC:
        # at most the allowance, the table may recompute the interval directly: no bound
        return math.sqrt(w2 * lb) * scale * (1.0 - CUBIC_SLACK) if lb > sph_abs else 0.0
    if mode == INTERP:
        # at most TINY, the table recomputes the interval directly (its value is then at
        # least lbd) unless its whole Gram maximum exceeds TINY
        return math.sqrt(w2 * (lb if lb > tiny else min(lbd, tiny))) * scale
    elif mode == LINE:
        return math.sqrt(w2 * max2(lb, 0.0)) * scale
    else:
        return math.sqrt(max2(lb * (1.0 - SPHERE_SLACK) - sph_abs, 0.0)) * scale


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def memo_bound(mode, mi, mf, i, j, sph_abs, w2, scale, tiny):
    """The memo's lower bound on entry (i, j) (its value once complete; 0 if untouched)."""
    if (mi[i, STAMP] != j) | (mi[i, STATE] == UNTOUCHED):
        return 0.0
    if mi[i, STATE] == DONE:
        return mf[i, EV]
    return lower_bound(mode, mf[i, LB], mf[i, EV], sph_abs * (j - i + 4), w2, scale, tiny)


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def interp_scan(G, gd, fa, fb, f0, f1, gii, c1, c2, inv, pm, fm):
    """INTERP mode: the Gram partial maximum ``pm`` of entry (fa, fb) (at frame ``fm``) grown
    over frames f0..f1, as the table computes them, in two chains; (pm, fm)."""
    pm1 = pm
    fm1 = fm
    fs = f0
    while fs < f1:
        g0 = G[fa, fs]
        v0 = interp_term(gd[fs] - 2.0 * g0 + gii, g0, G[fb, fs], c1, c2, (fs - fa) * inv)
        g1 = G[fa, fs + 1]
        v1 = interp_term(gd[fs + 1] - 2.0 * g1 + gii, g1, G[fb, fs + 1], c1, c2,
                         (fs + 1 - fa) * inv)
        if v0 > pm:
            pm = v0
            fm = fs
        if v1 > pm1:
            pm1 = v1
            fm1 = fs + 1
        fs += 2
    if fs == f1:
        gt = G[fa, fs]
        vt = interp_term(gd[fs] - 2.0 * gt + gii, gt, G[fb, fs], c1, c2, (fs - fa) * inv)
        if vt > pm:
            pm = vt
            fm = fs
    if pm1 > pm:
        pm = pm1
        fm = fm1
    return pm, fm


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def interp_seed(G, gd, X, fa, fb, s, sym, invt, tiny, mi, mf, i, stats):
    """INTERP mode: a new entry (fa, fb)'s memo (row i) from its seed frame ``s`` alone, its
    Gram entry G[fa, s] read as G[s, fa] when G is symmetric (the seeds of neighbouring rows
    are often the same frame, so one cache line serves several rows); below TINY, the
    direct value too (see ARGD)."""
    gis = gd[fa]
    gjs = mf[i, GIJ]
    gs = G[s, fa] if sym else G[fa, s]
    vs0 = interp_term(gd[s] - 2.0 * gs + gis, gs, G[fb, s], 2.0 * gjs - 2.0 * gis, mf[i, C2],
                      (s - fa) * invt[fb - fa])
    stats[0] += 1
    mi[i, HI] = s
    mf[i, LB] = max2(vs0, 0.0)
    if mf[i, LB] <= tiny:
        stats[7] += 1
        mf[i, EV] = interp_sq_frame(X, fa, fb, s, (s - fa) * invt[fb - fa])


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def line_scan(G, gd, X, fa, fb, f0, f1, gii, gij, c2, tiny, rnd, pm, fm):
    """LINE mode: the partial maximum ``pm`` of entry (fa, fb) (at frame ``fm``) grown over
    frames f0..f1, as the table computes them; (pm, fm)."""
    gdj = gd[fb]
    if c2 > tiny:
        inv_c2 = 1.0 / c2
        for fl in range(f0, f1 + 1):
            gaf = G[fa, fl]
            q, delta = line_gram(G[fb, fl], gaf, gd[fl] - 2.0 * gaf + gii, gd[fl], gii, gij,
                                 gdj, inv_c2, rnd)
            vq = q - delta
            if vq > pm:
                fm = fl
            pm = max2(pm, vq)
    else:  # short chords directly, as the table
        for fl in range(f0, f1 + 1):
            vq = line_sq_frame(X, fa, fb, fl)
            if vq > pm:
                fm = fl
            pm = max2(pm, vq)
    return pm, fm


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def cubic_scan(G, gd, Am, F, nk, fa, fb, f0, f1, pm, fm):
    """CUBIC mode: the partial maximum ``pm`` of entry (fa, fb) (at frame ``fm``) grown over
    frames f0..f1, each the table's value (``cubic.frame_term`` on the frame moments ``Am``,
    the length's constants ``nk`` and the interval's record in ``F``, packed by columns, see
    ``cubic.cubic_fits``); (pm, fm)."""
    n = fb - fa
    k = interval_constants(nk[n], F[fb * (fb - 1) // 2 + fa], gd[fa], gd[fb])
    Ar = Am[fb - 1]
    Al = Am[fa + 1]
    gi = G[fa]
    gj = G[fb]
    for f in range(f0, f1 + 1):
        t = float(2 * (f - fa) - n) * k[0]
        v = frame_term(gd[f], gi[f], gj[f], Ar[f, 0], Ar[f, 1], Ar[f, 2], Ar[f, 3], Al[f, 0],
                       Al[f, 1], Al[f, 2], Al[f, 3], t, k)
        if v > pm:
            fm = f
        pm = max2(pm, v)
    return pm, fm


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def sphere_scan(G, gd, P, wr, arc, has_pos, fa, fb, f0, f1, gii, c1, c2, inv, w2, tiny, pm,
                fm):
    """SPHERES mode: as :func:`line_scan`, each frame's value exact (its position part a
    lower bound below TINY)."""
    sphere_arcs(P, fa, fb, arc)
    for fp in range(f0, f1 + 1):
        base = 0.0
        if has_pos:
            gaf = G[fa, fp]
            q = interp_term(gd[fp] - 2.0 * gaf + gii, gaf, G[fb, fp], c1, c2, (fp - fa) * inv)
            # above TINY the table keeps the Gram value; below it, 0 is a lower bound
            base = w2 * q if q > tiny else 0.0
        vp = base + sphere_exact(P, wr, fa, fb, fp, arc)
        if vp > pm:
            fm = fp
        pm = max2(pm, vp)
    return pm, fm


@njit(cache=True, nogil=True, fastmath=FASTMATH, no_cpython_wrapper=True,
      no_cfunc_wrapper=True)
def complete_entry(G, gd, X, P, wr, w2, scale2, scale, line, has_pos, fa, fb, scr,
                   arc):
    """The table's entry (fa, fb), in its units, in the LINE and SPHERES modes (INTERP
    completes from its Gram maximum, see ``settle``)."""
    out = scr[OUT]
    pf = scr[PF]
    gi = G[fa] if has_pos else G[0]
    gj = G[fb] if has_pos else G[0]
    if has_pos:
        gii = gd[fa]
        for f in range(fa, fb + 1):
            pf[f] = gd[f] - 2.0 * gi[f] + gii
    return interval_error(gj, 0, X, gd, fa, fb, line, scale2, gi, pf, out, has_pos, P, wr, w2, arc,
                     scr[SLO], scr[SHI]) * scale


@njit(cache=True, nogil=True, fastmath=FASTMATH, no_cpython_wrapper=True,
      no_cfunc_wrapper=True)
def cubic_complete(X, fa, fb, lb, scale2, wp, scale, out, ab, stats):
    """CUBIC mode: the table's entry (fa, fb), in its units, from its largest frame value
    ``lb`` (every frame scanned): where that is at most ``cubic.TINY`` n scale2, the direct
    fit's (``out``, ``ab`` scratch; counted in stats[7]), as the table has it."""
    if lb <= CUBIC_TINY * (fb - fa) * scale2:
        lb = cubic_direct(X, fa, fb, out, ab[0], ab[1])
        stats[7] += 1
    return wp * math.sqrt(lb) * scale


@njit(cache=True, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def merge_revived(alive, na, revived, nr, merged):
    """alive[:na] (ascending) merged with revived[:nr] (any order; sorted in place), in
    place; the new count. Plain loops, one function (np.sort and slice assignment cost ~6 s
    of compile; a heapsort and its sift as two functions, called with a literal 0 too, four
    compilations)."""
    # heapsort of revived[:nr]: build the heap (start > 0), then take its top (end > 1)
    start = nr // 2
    end = nr
    while end > 1:
        if start > 0:
            start -= 1
        else:
            end -= 1
            revived[0], revived[end] = revived[end], revived[0]
        root = start
        while True:  # sift revived[root] down in revived[:end]
            child = 2 * root + 1
            if child >= end:
                break
            if child + 1 < end and revived[child + 1] > revived[child]:
                child += 1
            if revived[root] >= revived[child]:
                break
            revived[root], revived[child] = revived[child], revived[root]
            root = child
    p = 0
    q = 0
    k = 0
    while p < na or q < nr:
        if q >= nr or (p < na and alive[p] < revived[q]):
            merged[k] = alive[p]
            p += 1
        else:
            merged[k] = revived[q]
            q += 1
        k += 1
    for c in range(k):
        alive[c] = merged[c]
    return k


@njit(cache=True, nogil=True, fastmath=FASTMATH, no_cpython_wrapper=True,
      no_cfunc_wrapper=True)
def held_candidate(V, vbuf, vb, flushed, runv, runs, m, hs, j):
    """(C, i): the least (C_{m-1}[i], i) over the frames i = max(hs, m - 2) .. j - 1 that
    equal frame j (their entries (i, j) are 0), level m's running minimum ``runv[m]``,
    ``runs[:, m]`` (RUN_START: the run's first frame hs, RUN_UPTO: the last frame in it,
    RUN_ARG: its frame) grown by the columns since; -1 for none. ``V[vb + i]`` is
    C_{m-1}[i] for i <= flushed, else in the ring ``vbuf`` (see lazy.py). O(1) per column
    and level along a run, where each held frame was a candidate of its own."""
    s_m = max2(hs, m - 2)
    if runs[RUN_START, m] != hs:
        runs[RUN_START, m] = hs
        runs[RUN_UPTO, m] = s_m - 1
        runs[RUN_ARG, m] = -1
        runv[m] = math.inf
    pr = runv[m]
    ir = runs[RUN_ARG, m]
    ring = vbuf.shape[0] - 1
    for ic in range(max2(runs[RUN_UPTO, m] + 1, s_m), j):
        pc = V[vb + ic] if ic <= flushed else vbuf[ic & ring, m - 1]
        if (pc < pr) | (ir < 0):
            pr = pc
            ir = ic
    runs[RUN_UPTO, m] = j - 1
    runs[RUN_ARG, m] = ir
    runv[m] = pr
    return pr, ir


@njit(cache=True, nogil=True, fastmath=FASTMATH, no_cpython_wrapper=True,
      no_cfunc_wrapper=True)
def direct_scan(X, fa, fb, f0, f1, inv, mi, mf, i):
    """INTERP mode, below TINY: the direct values' partial maximum of entry (fa, fb) in the
    memo (mf[i, EV] at frame mi[i, ARGD], see ARGD) grown over frames f0..f1, each as
    table.interp_sq_direct computes it (t = (f - fa) * inv), O(D) per frame."""
    dd = mf[i, EV]
    fdm = mi[i, ARGD]
    for fd in range(f0, f1 + 1):
        vd = interp_sq_frame(X, fa, fb, fd, (fd - fa) * inv)
        if vd > dd:
            dd = vd
            fdm = fd
    mf[i, EV] = dd
    mi[i, ARGD] = fdm
