"""The exact all-k minimax DP without the error table ("lazy" evaluation of its entries).

The DP needs an entry E[i, j] only to decide whether max(C_{m-1}[i], E[i, j]) beats the best
predecessor so far, and most candidates lose on C_{m-1}[i] alone or on a partial maximum over
a few frames. The columns j are swept once, all levels of column j in one go, and a per-column
memo keeps each entry's partial maximum (a lower bound), the frames it has scanned (grown
outward from a seed: where entry (i, j - 1) had its maximum) and, once complete, its exact
value. No (i, j, f) triple is evaluated twice within a column.

Results are bitwise those of ``error_table`` + ``salient_poses``: a completed entry is computed
by the table's own expressions (``table._interp_term``; ``table._interval`` for line error and
sphere parts) in the table's units, and every decision keeps the tie rule (smallest i wins
among bitwise-equal values), whatever the order in which candidates are visited.

Layouts (one segment: frames ``a .. a + n - 1`` of the take, local index i <-> frame a + i):

* ``G`` (N, N) float64: the Gram matrix ``X @ X.T`` of the prepared positions (not modified),
  ``gd`` its diagonal, ``scale2`` its largest diagonal entry; (1, 1) when there are no
  position parts. ``X`` (N, D), ``P`` (S, N, 3), ``wr`` (S,) as in ``table.py``.
* ``V``: the DP values of every level, packed by level: level m holds local frames
  m - 1 .. n - 1 at ``V[vo[m] + i - (m - 1)]``.
* ``off`` (m_max + 1, n) uint16/uint32: back-pointers ``off[m, j] = j - i``, as ``dp.py``.
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.cells import CELL_DONE, CELL_STOP, peek, publish
from keyposes._kernels.table import (
    LINE_ROUNDING,
    TINY,
    _interp_sq_direct,
    _interp_term,
    _interval,
    _line_gram,
    _line_sq_frame,
    _max_range,
    _sphere_arcs,
    _sphere_exact,
)

# Entry modes: interpolation error of positions only (Gram partial maxima, exact when
# complete), line error (Gram values minus their rounding bound), sphere parts (exact per
# frame, the table's bound-guided maximum when complete), no part with a weight (E = 0).
INTERP, LINE, SPHERES, ZERO = 0, 1, 2, 3
# Sphere parts: a partial maximum prunes only this far below its value. The table evaluates
# the exact arcsine form only where its cheaper slerp bounds reach the largest lower bound
# (table._sphere_interval), and those bounds round differently (measured: on a held pose the
# exact form's largest value, 1.9e-33, sat at a frame whose bound was 0, so the table's entry
# is 0). The bounds' slerp points are off by at most ~(n + 4) 4 eps on the unit sphere over
# an interval of n frames, which moves a squared chord by at most 4 times that: an absolute
# allowance of SPHERE_ROUND (n + 4) sum(wr^2), and a relative SPHERE_SLACK beyond
# table.BOUND_MARGIN.
SPHERE_SLACK = 1e-7
SPHERE_ROUND = 64.0 * 2.220446049250313e-16
# Memo of the column's entries, one record per local row i (one cache line each):
# mi[i, STAMP] (the column the rest is for), mi[i, STATE], the scanned frames mi[i, LO] ..
# mi[i, HI], the frame of the partial maximum mi[i, ARGF], and (across columns) the scan seed
# mi[i, SEED]; mf[i, LB] the partial maximum (squared kernel units), mf[i, EV] the complete
# entry (table units), mf[i, GIJ] = G[i, j] and mf[i, C2] = |X_j - X_i|^2 (_interp_term).
STAMP, STATE, LO, HI, ARGF, SEED = 0, 1, 2, 3, 4, 5
LB, EV, GIJ, C2 = 0, 1, 2, 3
UNTOUCHED, PARTIAL, DONE = 0, 1, 2
# Scratch rows of the table kernels (scr[OUT], ...), length N.
OUT, PF, SLO, SHI = 0, 1, 2, 3
# Columns of DP values buffered before they are written to V (a cache line of float64).
VCOLS = 8  # a power of two
# stats: triples (frames evaluated), candidate visits, redos, entries completed, entries
# touched.
N_STATS = 5


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _complete(G, gd, X, P, wr, w2, scale2, scale, line, has_pos, fa, fb, scr, arc):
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
    return _interval(gj, 0, X, gd, fa, fb, line, scale2, gi, pf, out, has_pos, P, wr, w2, arc,
                     scr[SLO], scr[SHI]) * scale


def lazy_dp(mode):
    """The lazy DP kernel for entry mode ``mode`` (see :func:`entry_mode`), compiled (or
    loaded from the cache) on its first use: each mode is its own kernel, which neither
    compiles nor runs the other modes' code."""
    kernel = _KERNELS.get(mode)
    if kernel is None:
        kernel = _KERNELS[mode] = _make_lazy_dp(mode)
    return kernel


def entry_mode(n_spheres, has_pos, line):
    """The entry mode of a curve: SPHERES with sphere parts, ZERO without any part with a
    weight, LINE for line error, INTERP otherwise."""
    if n_spheres > 0:
        return SPHERES
    if not has_pos:
        return ZERO
    return LINE if line else INTERP


_KERNELS = {}


def _make_lazy_dp(mode):
    """``_lazy_dp`` for one entry mode: ``mode`` is a constant of the closure, so Numba prunes
    every other mode's branches before typing them (each variant caches on its own)."""

    @njit(cache=True, nogil=True, fastmath=FASTMATH)
    def _lazy_dp(G, gd, scale2, X, P, wr, w2, scale, line, has_pos, sym, a, n, m_max, offT, stats,
                 cells):
        """C_m for m = 2..m_max of frames a .. a + n - 1 and the back-pointers ``off``, exactly as
        ``dp._minimax_dp`` over the error table of those frames (in the table's units: ``scale``
        multiplies the kernels' values, as ``errors._unscale`` does). See the module docstring.

        Per column j, level 2 is the entry (0, j) in full. Level m first tries the predecessor
        that column j - 1 chose at level m, then the column's live candidates in ascending order:
        a candidate whose C_{m-1}[i] cannot beat the best is passed over; the others have their
        entry settled against the best (``settle``); one that loses on its entry is dropped from
        the column's candidates, with its lower bound. C_m is not monotone in m: when a later
        level's best reaches the smallest dropped bound, that level is redone over the dropped
        candidates too (those that could win return to the live list). Every comparison orders
        by (value, index), so the smallest i wins among equal values in any visiting order.
        Returns C; ``stats`` gains triples, visits, redos and completed entries; ``cells``
        (see CELL_DONE, CELL_TOTAL, CELL_STOP) gains the work done, column by column, and can
        stop the run.

        The inner steps are closures over the arrays rather than functions: Numba inlines them
        without the two reference-count updates that each array argument of a call costs
        (which were half the run time).
        """
        N = X.shape[0]
        vo = np.zeros(m_max + 2, dtype=np.int64)
        for m in range(1, m_max + 1):
            vo[m + 1] = vo[m] + (n - m + 1)
        V = np.full(vo[m_max + 1], np.inf)  # level m, local frame i at vo[m] + i - (m - 1)
        V[0] = 0.0  # level 1: only the first frame
        # The last VCOLS columns' values stay in vbuf[j % VCOLS, m] (written column by column in
        # one place) until they go to V together, a cache line of each level at a time.
        vbuf = np.full((VCOLS, m_max + 1), np.inf)
        vbuf[0, 1] = 0.0
        flushed = np.int64(-1)  # V holds columns 0 .. flushed
        mi = np.zeros((n, 8), dtype=np.int32)
        mi[:, STAMP] = -1
        mi[:, SEED] = -1
        mf = np.zeros((n, 4))  # two records per cache line, as mi
        scr = np.zeros((4, N))
        arc = np.zeros((P.shape[0], 3))
        invt = np.zeros(n)  # invt[d] = 1 / d, as the table computes it
        for d in range(1, n):
            invt[d] = 1.0 / d
        alive = np.empty(n, dtype=np.int64)
        dropped = np.empty(n, dtype=np.int64)
        revived = np.empty(n, dtype=np.int64)
        merged = np.empty(n, dtype=np.int64)
        rnd = LINE_ROUNDING * (X.shape[1] + 4)
        tiny = TINY * scale2
        sph_abs = SPHERE_ROUND * (wr * wr).sum()
        inf = np.inf

        def lower(lb, sph_abs):
            """A lower bound, in the table's units, on an entry whose partial maximum is
            ``lb`` (``sph_abs``: the sphere parts' absolute allowance for this interval, see
            SPHERE_ROUND)."""
            if mode == INTERP:
                # below TINY the table recomputes the interval directly: no Gram bound
                return math.sqrt(w2 * lb) * scale if lb > tiny else 0.0
            elif mode == LINE:
                return math.sqrt(w2 * max(lb, 0.0)) * scale
            else:
                return math.sqrt(max(lb * (1.0 - SPHERE_SLACK) - sph_abs, 0.0)) * scale

        def scan(i, fa, fb, f0, f1, lb, arg):
            """Grow the partial maximum ``lb`` of entry (fa, fb) (global frames, squared kernel
            units; memo row i) over frames f0..f1; returns (lb, frame of the maximum). G is
            indexed in place (a row view costs a reference count)."""
            stats[0] += f1 - f0 + 1
            gii = gd[fa]
            gij = mf[i, GIJ]
            c1 = 2.0 * gij - 2.0 * gii
            c2 = mf[i, C2]
            inv = invt[fb - fa]
            if mode == INTERP:  # one loop per mode: the hot one stays small, in two chains
                lb1 = lb
                arg1 = arg
                f = f0
                while f < f1:
                    g0 = G[fa, f]
                    v0 = _interp_term(gd[f] - 2.0 * g0 + gii, g0, G[fb, f], c1, c2, (f - fa) * inv)
                    g1 = G[fa, f + 1]
                    v1 = _interp_term(gd[f + 1] - 2.0 * g1 + gii, g1, G[fb, f + 1], c1, c2,
                                      (f + 1 - fa) * inv)
                    if v0 > lb:
                        lb = v0
                        arg = f
                    if v1 > lb1:
                        lb1 = v1
                        arg1 = f + 1
                    f += 2
                if f == f1:
                    g0 = G[fa, f]
                    v0 = _interp_term(gd[f] - 2.0 * g0 + gii, g0, G[fb, f], c1, c2, (f - fa) * inv)
                    if v0 > lb:
                        lb = v0
                        arg = f
                if lb1 > lb:
                    lb = lb1
                    arg = arg1
                return lb, arg
            elif mode == LINE:
                gdj = gd[fb]
                if c2 > tiny:
                    inv_c2 = 1.0 / c2
                    for f in range(f0, f1 + 1):
                        g = G[fa, f]
                        q, delta = _line_gram(G[fb, f], g, gd[f] - 2.0 * g + gii, gd[f], gii,
                                              gij, gdj, inv_c2, rnd)
                        v = q - delta
                        if v > lb:
                            arg = f
                        lb = max(lb, v)
                else:  # the table measures short chords directly; so do the bounds
                    for f in range(f0, f1 + 1):
                        v = _line_sq_frame(X, fa, fb, f)
                        if v > lb:
                            arg = f
                        lb = max(lb, v)
            elif mode == SPHERES:
                _sphere_arcs(P, fa, fb, arc)
                for f in range(f0, f1 + 1):
                    base = 0.0
                    if has_pos:
                        g = G[fa, f]
                        q = _interp_term(gd[f] - 2.0 * g + gii, g, G[fb, f], c1, c2,
                                         (f - fa) * inv)
                        # above TINY the table keeps the Gram value; below it, 0 is a lower
                        # bound
                        base = w2 * q if q > tiny else 0.0
                    v = base + _sphere_exact(P, wr, fa, fb, f, arc)
                    if v > lb:
                        arg = f
                    lb = max(lb, v)
            return lb, arg

        def settle(i, j, thr, tie_loses):
            """Evaluate entry (i, j) of the column (local frames) far enough to compare it with
            ``thr``: True when it is complete (``mf[i, EV]``), False when its lower bound exceeds
            ``thr`` (or equals it and ``tie_loses``). Scans grow outward from the seed: the seed
            alone first, then a frame each side, then doubling the range; against ``thr = inf``
            the whole entry at once."""
            if mi[i, STAMP] != j:
                mi[i, STAMP] = j
                mi[i, STATE] = UNTOUCHED
            if mi[i, STATE] == DONE:
                return True
            fa = a + i
            fb = a + j
            if mi[i, STATE] == UNTOUCHED:
                if fb - fa < 2 or mode == ZERO:
                    mf[i, EV] = 0.0
                    mi[i, STATE] = DONE
                    return True
                s = np.int64(mi[i, SEED])
                s = (fa + fb) // 2 if s < 0 else min(max(s, fa + 1), fb - 1)
                mi[i, STATE] = PARTIAL
                stats[4] += 1
                if has_pos:
                    gii = gd[fa]
                    gij = G[fb, fa] if sym else G[fa, fb]  # row fb is the column's own
                    mf[i, GIJ] = gij
                    mf[i, C2] = gii + gd[fb] - 2.0 * gij  # |X_j - X_i|^2
                mi[i, LO] = s  # an empty range at the seed
                mi[i, HI] = s - 1
                mf[i, LB] = 0.0
                mi[i, ARGF] = s
                if mode == INTERP and thr < inf:
                    # the seed alone, its Gram entry G[fa, s] read as G[s, fa] when G is
                    # symmetric: the seeds of neighbouring rows are often the same frame, so
                    # one cache line serves several rows
                    gii = gd[fa]
                    gij = mf[i, GIJ]
                    g0 = G[s, fa] if sym else G[fa, s]
                    v0 = _interp_term(gd[s] - 2.0 * g0 + gii, g0, G[fb, s], 2.0 * gij - 2.0 * gii,
                                      mf[i, C2], (s - fa) * invt[fb - fa])
                    stats[0] += 1
                    mi[i, HI] = s
                    mf[i, LB] = max(v0, 0.0)
            while True:
                l0 = np.int64(mi[i, LO])
                h0 = np.int64(mi[i, HI])
                if h0 < l0:  # the first chunk: the seed alone (l0)
                    l1 = l0
                    h1 = l0
                elif l0 <= fa + 1 and h0 >= fb - 1:
                    lb = mf[i, LB]
                    if mode == INTERP:
                        if lb <= tiny:  # as the table: recompute the interval directly
                            out = scr[OUT]
                            _interp_sq_direct(X, fa, fb, out)
                            lb = _max_range(out, fa + 1, fb)
                        mf[i, EV] = math.sqrt(w2 * lb) * scale
                    elif mode == ZERO:
                        mf[i, EV] = 0.0
                    else:
                        mf[i, EV] = _complete(G, gd, X, P, wr, w2, scale2, scale, line,
                                              has_pos, fa, fb, scr, arc)
                    mi[i, STATE] = DONE
                    mi[i, SEED] = mi[i, ARGF]
                    stats[3] += 1
                    return True
                else:
                    v = lower(mf[i, LB], sph_abs * (fb - fa + 4))
                    if v > thr or (tie_loses and v >= thr):
                        mi[i, SEED] = mi[i, ARGF]
                        return False
                    ext = max(1, (h0 - l0 + 1) // 2)
                    l1 = max(fa + 1, l0 - ext)
                    h1 = min(fb - 1, h0 + ext)
                if thr == inf:
                    l1 = fa + 1
                    h1 = fb - 1
                b = mf[i, LB]
                arg = np.int64(mi[i, ARGF])
                for side in range(2):
                    f0, f1 = (l1, l0 - 1) if side == 0 else (h0 + 1, h1)
                    if f1 >= f0:
                        b, arg = scan(i, fa, fb, f0, f1, b, arg)
                mi[i, LO] = l1
                mi[i, HI] = h1
                mf[i, LB] = b
                mi[i, ARGF] = arg

        def bound(i, j):
            """The memo's lower bound on entry (i, j) (its value once complete; 0 if untouched)."""
            if mi[i, STAMP] != j or mi[i, STATE] == UNTOUCHED:
                return 0.0
            if mi[i, STATE] == DONE:
                return mf[i, EV]
            return lower(mf[i, LB], sph_abs * (j - i + 4))

        def consider(i, j, p, best, arg):
            """Candidate i with C_{m-1}[i] = p against (best, arg): (best, arg, dropped?)."""
            tie_loses = i > arg
            lb = bound(i, j)
            if (lb > best or (tie_loses and lb >= best)) or not settle(i, j, best, tie_loses):
                return best, arg, True
            e = mf[i, EV]
            v = p if p > e else e
            if v < best or (v == best and i < arg):
                return v, i, False
            return best, arg, e > best or (e == best and i > arg)

        done0 = peek(cells, CELL_DONE)
        for j in range(1, n):
            if peek(cells, CELL_STOP) != 0:
                break
            na = 0  # level 2 has the single candidate 0
            nd = 0
            dropmin = inf
            for m in range(2, min(j + 1, m_max) + 1):
                if m == 3:
                    for i in range(1, j):
                        alive[na] = i
                        na += 1
                lo_i = m - 2
                vb = vo[m - 1] - (m - 2)  # V[vb + i] = C_{m-1}[i]
                # first the predecessor column j - 1 chose at this level (r = -1)
                if m == 2:
                    g = np.int64(0)
                elif m <= j:
                    g = j - 1 - np.int64(offT[j - 1, m])
                else:
                    g = np.int64(j - 1)
                best = inf
                arg = g
                stats[1] += na + 1
                # pass 0: the live candidates; pass 1, only when the best reached the smallest
                # dropped bound: the dropped ones (one loop, so its steps are compiled once)
                for phase in range(2):
                    if phase == 1:
                        if dropmin > best:
                            break
                        stats[2] += 1
                        stats[1] += nd
                        dropmin = inf
                    src = alive if phase == 0 else dropped
                    count = na if phase == 0 else nd
                    w = 0
                    nr = 0
                    r = -1 if phase == 0 else 0
                    k0 = 0  # the live list is ascending: those below lo_i are its first entries
                    while phase == 0 and k0 < na and alive[k0] < lo_i:
                        k0 += 1
                    while r < count:
                        if phase == 0 and r >= 0:
                            # the fast path: pass over the live candidates that C_{m-1} rules out
                            r = max(r, k0)
                            while r < count:
                                i = alive[r]
                                p = V[vb + i] if i <= flushed else vbuf[i & (VCOLS - 1), m - 1]
                                if p < best or (p == best and i < arg):
                                    break
                                alive[w] = i
                                w += 1
                                r += 1
                            if r >= count:
                                break
                        i = g if r < 0 else src[r]
                        r += 1
                        if i < lo_i:
                            continue  # below every later level's range too
                        p = V[vb + i] if i <= flushed else vbuf[i & (VCOLS - 1), m - 1]
                        lost = False
                        if (r == 0 or i != g) and (p < best or (p == best and i < arg)):
                            best, arg, lost = consider(i, j, p, best, arg)
                        if phase == 0:
                            if lost:
                                dropped[nd] = i
                                nd += 1
                                dropmin = min(dropmin, bound(i, j))
                            elif r > 0:
                                alive[w] = i
                                w += 1
                            continue
                        lb = bound(i, j)
                        if not (lb > best or (lb == best and i > arg)):  # may win a later level
                            revived[nr] = i
                            nr += 1
                        else:
                            dropped[w] = i
                            w += 1
                            dropmin = min(dropmin, lb)
                    if phase == 0:
                        na = w
                    else:
                        nd = w
                        if nr:
                            na = _merge(alive, na, revived, nr, merged)
                vbuf[j & (VCOLS - 1), m] = best
                offT[j, m] = j - arg
            if j % VCOLS == VCOLS - 1 or j == n - 1:
                for m in range(1, min(j + 1, m_max) + 1):
                    for c in range(max(flushed + 1, m - 1), j + 1):
                        V[vo[m] + c - (m - 1)] = vbuf[c & (VCOLS - 1), m]
                flushed = j
            publish(cells, CELL_DONE, done0 + j * (j + 1) // 2)
        C = np.full(m_max + 1, np.nan)
        for m in range(2, m_max + 1):
            C[m] = V[vo[m] + n - m]
        return C

    return _lazy_dp


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def _merge(alive, na, revived, nr, merged):
    """alive[:na] (ascending) merged with revived[:nr] (any order; sorted in place), in
    place; the new count. Plain loops: np.sort and slice assignment cost ~6 s of compile."""
    _heapsort(revived, nr)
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


@njit(cache=True, nogil=True)
def _heapsort(a, n):
    """Sort a[:n] ascending in place (heapsort: O(n log n), no allocation)."""
    for start in range(n // 2 - 1, -1, -1):
        _sift(a, start, n)
    for end in range(n - 1, 0, -1):
        a[0], a[end] = a[end], a[0]
        _sift(a, 0, end)


@njit(cache=True, nogil=True)
def _sift(a, root, n):
    while True:
        child = 2 * root + 1
        if child >= n:
            return
        if child + 1 < n and a[child + 1] > a[child]:
            child += 1
        if a[root] >= a[child]:
            return
        a[root], a[child] = a[child], a[root]
        root = child
