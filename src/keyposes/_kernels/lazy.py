"""The exact all-k minimax DP without the error table ("lazy" evaluation of its entries).

The DP needs an entry E[i, j] only to decide whether max(C_{m-1}[i], E[i, j]) beats the best
predecessor so far, and most candidates lose on C_{m-1}[i] alone or on a partial maximum over
a few frames. The columns j are swept once, all levels of column j in one go, and a per-column
memo keeps each entry's partial maximum (a lower bound), the frames it has scanned (grown
outward from a seed: where entry (i, j - 1) had its maximum) and, once complete, its exact
value. No (i, j, f) triple is evaluated twice within a column.

Results are bitwise those of ``error_table`` + ``salient_poses``: a completed entry is computed
by the table's own expressions (``table.interp_term``; ``table.interval_error`` for line error and
sphere parts) in the table's units, and every decision keeps the tie rule (smallest i wins
among bitwise-equal values), whatever the order in which candidates are visited.

Two threads (``nth = 2``, one kernel call each, ``tid`` 0 and 1) share the columns by parity,
as a pipeline: level m of column j needs C_{m-1} of every earlier column, so it waits (an
acquire load of ``prog``, spinning, then ``sched_yield``) until column j - 1 has done level
m - 1; level 2 (the entry (0, j) in full) waits for nothing. Each thread keeps its own memo,
so its seeds come from column j - 2 (about 20% more triples than one thread); the first
candidate is at column j - 1's offset if that level is done, else column j - 2's. Which
candidates are visited first changes the work, never the result.

Layouts (one segment: frames ``a .. a + n - 1`` of the take, local index i <-> frame a + i):

* ``G`` (N, N) float64: the Gram matrix ``X @ X.T`` of the prepared positions (not modified),
  ``gd`` its diagonal, ``scale2`` its largest diagonal entry; (1, 1) when there are no
  position parts. ``X`` (N, D), ``P`` (S, N, 3), ``wr`` (S,) as in ``table.py``.
* ``V``: the DP values of every level, packed by level: level m holds local frames
  m - 1 .. n - 1 at ``V[vo[m] + i - (m - 1)]`` (``level_offsets``); the latest columns are in
  the ring ``vbuf`` until their block of VCOLS columns is in V (``prog[PROG_FLUSHED]``).
* ``off`` (m_max + 1, n) uint16/uint32: back-pointers ``off[m, j] = j - i``, as ``dp.py``.
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.cells import (
    CELL_DONE,
    CELL_STOP,
    acquire,
    peek,
    prefetch,
    publish,
    release,
    yield_cpu,
)
from keyposes._kernels.entries import (
    ARGD,
    ARGF,
    C2,
    DONE,
    EV,
    GIJ,
    HI,
    INTERP,
    LB,
    LINE,
    LO,
    PARTIAL,
    SEED,
    SPHERES,
    STAMP,
    STATE,
    UNTOUCHED,
    ZERO,
    complete_entry,
    direct_scan,
    held_candidate,
    line_scan,
    lower_bound,
    memo_bound,
    merge_revived,
    sphere_scan,
)
from keyposes._kernels.lazy_ops import max2, min2
from keyposes._kernels.table import (
    LINE_ROUNDING,
    TINY,
    interp_sq_frame,
    interp_term,
)

# The DP values of the last columns stay in a ring, vbuf[j % RING, m] (written column by
# column in one place), until a block of VCOLS columns goes to V together, a cache line of
# each level at a time. The ring is longer than the block: with two threads, a column may
# read the values of columns up to 2 VCOLS + 1 back from it before they are in V.
VCOLS = 8  # a power of two
RING = 64  # a power of two
# Threads' progress cells (int64, see cells.release/acquire): prog[PROG_FLUSHED] the last column
# in V, prog[PROG_STRIDE * (t + 1)] thread t's (column * (m_max + 2) + level), a cache line
# apart.
PROG_FLUSHED = 0
PROG_STRIDE = 8
# A thread waiting for the other gives way (sched_yield) after this many reads.
SPINS = 200
# Live candidates after one that passes whose seed's Gram line is prefetched.
SEED_AHEAD = 2
# Live candidates whose next-level DP values are prefetched at each level.
PREFETCH = 16
# stats: triples (frames evaluated), candidate visits, redos, entries completed, entries
# touched, levels that waited for the other thread, times it gave way (sched_yield).
N_STATS = 7


def lazy_dp(mode, threads=1, full=False):
    """The lazy DP kernel for entry mode ``mode`` (see :func:`entry_mode`) run by up to
    ``threads`` calls together (1, or more: the pipeline's waits, which a single call with
    ``nth = 1`` passes at once), compiled (or loaded from the cache) on its first use: each
    variant is its own kernel, which neither compiles nor runs the others' code.

    ``full``: the kernel with the sweep's rare step, the redo of a level over its dropped
    candidates (measured: none on smooth or random-walk curves, the bundled clip or noise;
    they come with ties and rounded data). Without it (the default) the kernel stops at the
    first column that needs one and returns that column, from which the full kernel goes on:
    what most runs compile is the smaller kernel only."""
    key = (mode, threads > 1, full)
    kernel = _KERNELS.get(key)
    if kernel is None:
        kernel = _KERNELS[key] = _make_lazy_dp(*key)
    return kernel


_KERNELS = {}


def _make_lazy_dp(mode, par, full):
    """``_lazy_dp`` for one entry mode, on one thread or several (``par``, then ``nth`` > 1),
    with the rare steps or without (``full``; ``fast`` = not full): constants of the closure,
    so Numba prunes the other branches before typing them (each variant caches on its own)."""
    fast = not full

    @njit(cache=True, nogil=True, fastmath=FASTMATH, error_model="numpy", no_cfunc_wrapper=True)
    def _lazy_dp(G, gd, scale2, X, P, wr, w2, scale, line, has_pos, sym, a, n, m_max, offT, stats,
                 cells, V, vbuf, prog, tid, nth, done0, vo, mi, mf, scr, arc, alive, dropped,
                 revived, merged, invt, sph_abs, hold, hstart, runv, runs, j0):
        """The DP values C_m[i] (into ``V``, ``vbuf``) for m = 2..m_max of frames a .. a + n - 1
        and the back-pointers ``offT``, exactly as ``dp.minimax_dp`` over the error table of
        those frames (in the table's units: ``scale`` multiplies the kernels' values, as
        ``errors._unscale`` does), for the columns j = 1 + tid, 1 + tid + nth, ... (see the
        module docstring: ``nth`` calls together do every column) from column ``j0`` = 1 + tid
        on, or from the column the kernel without the rare steps stopped at (its return value,
        see :func:`lazy_dp`; 0 once the columns are done). C_k of the segment is then
        ``V[vo[k] + n - k]``. The caller sets V[0] = vbuf[0, 1] = 0 (level 1), the rest of
        ``V``, ``vbuf`` to inf, ``prog`` to 0 but ``prog[PROG_FLUSHED] = -1``, and ``done0`` to
        ``cells[CELL_DONE]`` before the call; and gives the call its own workspace
        (``_lazy.workspace``): the memo ``mi``, ``mf``, the scratch ``scr``, ``arc``, the candidate
        lists, with ``vo = level_offsets(n, m_max)``, ``invt[d] = 1 / d`` and ``sph_abs`` =
        SPHERE_ROUND * sum(wr^2).

        Per column j, level 2 is the entry (0, j) in full. Level m first tries the predecessor
        at the offset (j - i) column j - 1 chose at level m, then the column's live candidates
        in ascending order:
        a candidate whose C_{m-1}[i] cannot beat the best is passed over; the others have their
        entry settled against the best (settle, below); one that loses on its entry is dropped
        from the column's candidates, with its lower bound. C_m is not monotone in m: when a
        later level's best reaches the smallest dropped bound, that level is redone over the
        dropped candidates too (those that could win return to the live list), only when the
        least (bound, frame) of the dropped beats (best, arg): ties by frame, as on a hold's
        zeros, need none. Frames equal to frame j (a hold, ``hstart``; their
        entries are 0, as ``hold`` gives the table) enter each level as one candidate, their
        least (C_{m-1}[i], i) (entries.held_candidate), not one by one. Every
        comparison orders by (value, index), so the smallest i wins among equal values in any
        visiting order.
        ``stats`` gains triples, visits, redos, completed entries and waits; ``cells``
        (see CELL_DONE, CELL_TOTAL, CELL_STOP) gains the work done, column by column, and can
        stop the run.
        """
        big = np.int64(m_max + 2)  # progress of column c at level m: c * big + m
        myslot = PROG_STRIDE * (tid + 1)
        seen = np.int64(-1)  # the last progress read of the other thread
        rnd = LINE_ROUNDING * (X.shape[1] + 4)
        tiny = TINY * scale2
        inf = np.inf
        stop = False
        for j in range(j0, n, nth):
            if stop | (peek(cells, CELL_STOP) != 0):
                break
            na = np.int64(0)  # level 2 has the single candidate 0
            nd = np.int64(0)
            dropmin = inf  # the least (bound, frame) of the dropped candidates
            dropi = np.int64(n)
            flushed = acquire(prog, PROG_FLUSHED)  # V holds columns 0 .. flushed
            # frames hs .. j - 1 (local) are equal to frame j: their entries are 0, and they
            # enter each level as one candidate, the least (C_{m-1}[i], i) over them (the
            # running minimum runv[m], runs[RUN_ARG, m]), not one by one
            hs = max2(np.int64(hstart[a + j]), a) - a
            if hs >= j:
                hs = j  # (no earlier frame equals frame j)
            slot = j & (RING - 1)
            vbuf[slot, 1] = inf  # level 1: only the first frame
            # column j - 1 (another thread's when nth > 1): level m > 2 here needs its level
            # m - 1 (C_{m-1}[j - 1]); its choice at level m, the first candidate, only if it is
            # there already (else column j - 2's); and column j is complete only once column
            # j - 1 is (the extra step m = last + 1)
            pslot = PROG_STRIDE * ((j - 2) % nth + 1)
            wait = j >= 2  # (with par)
            last = min2(j + 1, m_max)
            for m in range(2, last + 2):
                if par and wait and m > 2:
                    need = (j - 1) * big + (m - 1 if m <= last else min2(j, m_max))
                    spins = 0
                    if seen < need:
                        seen = acquire(prog, pslot)
                        if seen < need:
                            stats[5] += 1
                    while seen < need:
                        seen = acquire(prog, pslot)
                        if seen < need:
                            spins += 1
                            if spins >= SPINS:
                                stats[6] += 1
                                if peek(cells, CELL_STOP) != 0:
                                    stop = True
                                    break
                                yield_cpu()
                                spins = 0
                    if stop:
                        break
                if m > last:
                    break
                if m == 3:
                    for i1 in range(1, max2(hs, 1)):
                        alive[na] = i1
                        na += 1
                lo_i = m - 2
                vb = vo[m - 1] - (m - 2)  # V[vb + i] = C_{m-1}[i]
                if m < m_max:
                    # the next level's C_m of the first live candidates: from memory while
                    # this level runs (the lines were last read a column ago)
                    vn = vo[m] - (m - 1)  # (a stale flushed only skips some)
                    for rp in range(min2(na, PREFETCH)):
                        if alive[rp] <= flushed:
                            prefetch(V, vn + alive[rp])
                # first (r = -1) the predecessor at the offset column j - 1 chose at this level:
                # its frame + 1 (measured: the winner 95% of the time on smooth motion, 60% on
                # the bundled clip, against 3% and 23% for its frame)
                if m == 2:
                    g = np.int64(0)
                elif m <= j:
                    there = True
                    if par and wait:
                        if seen < (j - 1) * big + m:
                            seen = acquire(prog, pslot)
                        there = seen >= (j - 1) * big + m
                    if there:
                        g = j - np.int64(offT[j - 1, m])
                    elif m < j:
                        g = j - np.int64(offT[j - 2, m])
                    else:
                        g = np.int64(j - 1)
                else:
                    g = np.int64(j - 1)
                best = inf
                arg = g
                stats[1] += na + 1
                if (m >= 3) & (hs < j):
                    # the held frames as one candidate (its entry is 0): the least
                    # (C_{m-1}[i], i) over i = max(hs, m - 2) .. j - 1, kept level by level
                    # as the run grows column by column
                    pr, ir = held_candidate(V, vbuf, vb, flushed, runv, runs, m, hs, j)
                    stats[1] += 1
                    vc = pr if pr > 0.0 else 0.0  # max(C_{m-1}[i], E[i, j] = 0), as settle
                    best = vc
                    arg = ir
                # pass 0: the live candidates; pass 1, only when the best reached the smallest
                # dropped bound: the dropped ones (one loop, so its steps are compiled once; the
                # kernel without the rare steps stops at this column instead)
                for phase in range(1 + full):
                    if full and phase == 1:
                        if (dropmin > best) | ((dropmin == best) & (dropi >= arg)):
                            break
                        stats[2] += 1
                        stats[1] += nd
                        dropmin = inf
                        dropi = n
                    src = dropped if full and phase == 1 else alive
                    count = na + phase * (nd - na)
                    w = np.int64(0)
                    nr = np.int64(0)
                    r = np.int64(phase - 1)  # (-1: the first candidate g, in phase 0)
                    k0 = np.int64(0)  # the live list is ascending: those below lo_i come first
                    while (phase == 0) & (k0 < na) & (alive[k0] < lo_i):  # (alive[na] exists)
                        k0 += 1
                    while r < count:
                        if (phase == 0) & (r >= 0):
                            # the fast path: pass over the live candidates that C_{m-1} rules out
                            r = max2(r, k0)
                            while r < count:
                                ia = alive[r]
                                pa = V[vb + ia] if ia <= flushed else vbuf[ia & (RING - 1), m - 1]
                                if (pa < best) | ((pa == best) & (ia < arg)):
                                    break
                                alive[w] = ia
                                w += 1
                                r += 1
                            if r >= count:
                                break
                            if mode == INTERP and sym:
                                # the seeds of the next live candidates, often the next to
                                # pass: their Gram lines from memory meanwhile
                                for r2 in range(r + 1, min2(r + 1 + SEED_AHEAD, count)):
                                    i2 = alive[r2]
                                    if (mi[i2, STAMP] != j) & (j - i2 >= 2):
                                        s2 = min2(max2(np.int64(mi[i2, SEED]), i2 + 1), j - 1)
                                        prefetch(G, (a + s2, a + i2))
                        i = g if r < 0 else src[r]
                        r += 1
                        if i < lo_i:
                            continue  # below every later level's range too
                        p = V[vb + i] if i <= flushed else vbuf[i & (RING - 1), m - 1]
                        # the memo's bound on the entry, kept up to date by settle below: the
                        # bound of a dropped candidate (the only copy of memo_bound: each
                        # inlined copy costs compile time)
                        lbc = memo_bound(mode, mi, mf, i, j, sph_abs, w2, scale, tiny)
                        lost = False
                        if ((r == 0) | (i != g)) & ((p < best) | ((p == best) & (i < arg))):
                            # the candidate against (best, arg): passed over on its bound, else
                            # its entry settled against the best; lost when it cannot win
                            tie_loses = i > arg
                            lost = (lbc > best) | (tie_loses & (lbc >= best))
                            if not lost:
                                # settle: evaluate entry (i, j) far enough to compare it with
                                # thr = best: complete (mf[i, EV]), or its lower bound exceeds
                                # thr (or equals it and tie_loses). Scans grow outward from
                                # the seed: the seed alone first, then a frame each side, then
                                # doubling the range; against thr = inf the whole entry at once
                                thr = best
                                if mi[i, STAMP] != j:
                                    mi[i, STAMP] = j
                                    mi[i, STATE] = UNTOUCHED
                                complete = mi[i, STATE] == DONE
                                fa = a + i
                                fb = a + j
                                if not complete and mi[i, STATE] == UNTOUCHED:
                                    if fb - fa < 2 or mode == ZERO or hold[fa] >= fb:
                                        # (frames fa..fb all equal: E = 0, as the table)
                                        mf[i, EV] = 0.0
                                        mi[i, STATE] = DONE
                                        complete = True
                                    else:
                                        s0 = np.int64(mi[i, SEED])
                                        s = (fa + fb) // 2 if s0 < 0 else min2(max2(s0, fa + 1),
                                                                              fb - 1)
                                        mi[i, STATE] = PARTIAL
                                        stats[4] += 1
                                        if has_pos:
                                            gi0 = gd[fa]
                                            # row fb is the column's own
                                            gj0 = G[fb, fa] if sym else G[fa, fb]
                                            mf[i, GIJ] = gj0
                                            mf[i, C2] = gi0 + gd[fb] - 2.0 * gj0  # |X_j - X_i|^2
                                        mi[i, LO] = s  # an empty range at the seed
                                        mi[i, HI] = s - 1
                                        mf[i, LB] = 0.0
                                        mi[i, ARGF] = s
                                        mf[i, EV] = 0.0  # (the direct values', see ARGD)
                                        mi[i, ARGD] = s
                                        if mode == INTERP and thr < inf:
                                            # the seed alone, its Gram entry G[fa, s] read as
                                            # G[s, fa] when G is symmetric: the seeds of
                                            # neighbouring rows are often the same frame, so
                                            # one cache line serves several rows
                                            gis = gd[fa]
                                            gjs = mf[i, GIJ]
                                            gs = G[s, fa] if sym else G[fa, s]
                                            vs0 = interp_term(gd[s] - 2.0 * gs + gis, gs,
                                                               G[fb, s], 2.0 * gjs - 2.0 * gis,
                                                               mf[i, C2], (s - fa) * invt[fb - fa])
                                            stats[0] += 1
                                            mi[i, HI] = s
                                            mf[i, LB] = max2(vs0, 0.0)
                                            if mf[i, LB] <= tiny:
                                                mf[i, EV] = interp_sq_frame(
                                                    X, fa, fb, s, (s - fa) * invt[fb - fa])
                                while not complete:
                                    l0 = np.int64(mi[i, LO])
                                    h0 = np.int64(mi[i, HI])
                                    if h0 < l0:  # the first chunk: the seed alone (l0)
                                        l1 = l0
                                        h1 = l0
                                    elif (l0 <= fa + 1) & (h0 >= fb - 1):
                                        lb = mf[i, LB]  # (complete: the entry's maximum)
                                        if mode == INTERP:
                                            if lb <= tiny:  # as the table: directly
                                                # the maximum of table.interp_sq_direct's
                                                # values (>= 0: in any order), every frame
                                                # scanned (the Gram maximum never exceeded
                                                # TINY on the way)
                                                lb = mf[i, EV]
                                                mi[i, ARGF] = mi[i, ARGD]
                                            mf[i, EV] = math.sqrt(w2 * lb) * scale
                                        elif mode == ZERO:
                                            mf[i, EV] = 0.0
                                        else:
                                            mf[i, EV] = complete_entry(
                                                G, gd, X, P, wr, w2, scale2, scale, line,
                                                has_pos, fa, fb, scr, arc)
                                        mi[i, STATE] = DONE
                                        mi[i, SEED] = mi[i, ARGF]
                                        stats[3] += 1
                                        complete = True
                                        break
                                    else:
                                        vl = lower_bound(mode, mf[i, LB], mf[i, EV],
                                                         sph_abs * (fb - fa + 4), w2, scale, tiny)
                                        if (vl > thr) | (tie_loses & (vl >= thr)):
                                            tin = (mode == INTERP) & (mf[i, LB] <= tiny)
                                            mi[i, SEED] = mi[i, ARGD] if tin else mi[i, ARGF]
                                            lbc = vl  # (= memo_bound now)
                                            break
                                        ext = max2(1, (h0 - l0 + 1) // 2)
                                        l1 = max2(fa + 1, l0 - ext)
                                        h1 = min2(fb - 1, h0 + ext)
                                    if thr == inf:
                                        l1 = fa + 1
                                        h1 = fb - 1
                                    pm = mf[i, LB]
                                    fm = np.int64(mi[i, ARGF])
                                    for side in range(2):
                                        # (l1 .. l0 - 1, then h0 + 1 .. h1: arithmetic, not
                                        # branches)
                                        f0 = l1 + side * (h0 + 1 - l1)
                                        f1 = l0 - 1 + side * (h1 - l0 + 1)
                                        if f1 < f0:
                                            continue
                                        # scan: grow the partial maximum pm of entry (fa, fb)
                                        # (global frames, squared kernel units) over frames
                                        # f0..f1, fm its frame. G is indexed in place (a row
                                        # view costs a reference count)
                                        stats[0] += f1 - f0 + 1
                                        gii = gd[fa]
                                        gij = mf[i, GIJ]
                                        c1 = 2.0 * gij - 2.0 * gii
                                        c2 = mf[i, C2]
                                        inv = invt[fb - fa]
                                        if mode == INTERP:  # one loop per mode: in two chains
                                            pm1 = pm
                                            fm1 = fm
                                            fs = f0
                                            while fs < f1:
                                                g0 = G[fa, fs]
                                                v0 = interp_term(gd[fs] - 2.0 * g0 + gii, g0,
                                                                  G[fb, fs], c1, c2,
                                                                  (fs - fa) * inv)
                                                g1 = G[fa, fs + 1]
                                                v1 = interp_term(gd[fs + 1] - 2.0 * g1 + gii,
                                                                  g1, G[fb, fs + 1], c1, c2,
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
                                                vt = interp_term(gd[fs] - 2.0 * gt + gii, gt,
                                                                  G[fb, fs], c1, c2,
                                                                  (fs - fa) * inv)
                                                if vt > pm:
                                                    pm = vt
                                                    fm = fs
                                            if pm1 > pm:
                                                pm = pm1
                                                fm = fm1
                                            if pm <= tiny:
                                                # the Gram form has cancelled (a hold, a
                                                # steady drift): the direct values too, a
                                                # lower bound the Gram values are not
                                                stats[0] += f1 - f0 + 1
                                                direct_scan(X, fa, fb, f0, f1, inv, mi, mf, i)
                                        elif mode == LINE:
                                            pm, fm = line_scan(G, gd, X, fa, fb, f0, f1, gii,
                                                               gij, c2, tiny, rnd, pm, fm)
                                        elif mode == SPHERES:
                                            pm, fm = sphere_scan(G, gd, P, wr, arc, has_pos, fa,
                                                                 fb, f0, f1, gii, c1, c2, inv,
                                                                 w2, tiny, pm, fm)
                                    mi[i, LO] = l1
                                    mi[i, HI] = h1
                                    mf[i, LB] = pm
                                    mi[i, ARGF] = fm
                                if not complete:
                                    lost = True
                                else:
                                    e = mf[i, EV]
                                    lbc = e  # (= memo_bound now)
                                    vc = p if p > e else e
                                    if (vc < best) | ((vc == best) & (i < arg)):
                                        best = vc
                                        arg = i
                                    else:
                                        lost = (e > best) | ((e == best) & (i > arg))
                        if (phase == 0) & (not lost):
                            if r > 0:
                                alive[w] = i
                                w += 1
                            continue
                        # dropped at this level (phase 0), or back from the dropped (phase 1)
                        if fast or phase == 0:
                            dropped[nd] = i
                            nd += 1
                            if (lbc < dropmin) | ((lbc == dropmin) & (i < dropi)):
                                dropmin = lbc
                                dropi = i
                        elif not ((lbc > best) | ((lbc == best) & (i > arg))):  # may win later
                            revived[nr] = i
                            nr += 1
                        else:
                            dropped[w] = i
                            w += 1
                            if (lbc < dropmin) | ((lbc == dropmin) & (i < dropi)):
                                dropmin = lbc
                                dropi = i
                    if fast or phase == 0:
                        na = w
                    else:
                        nd = w
                        if nr:
                            na = merge_revived(alive, na, revived, nr, merged)
                if fast and ((dropmin < best) | ((dropmin == best) & (dropi < arg))):
                    return j  # a redo (a rare step): a dropped candidate may win
                vbuf[slot, m] = best
                offT[j, m] = j - arg
                if par:
                    release(prog, myslot, j * big + m)
            if stop:
                break
            # (column j - 1 is complete: the count never goes back)
            publish(cells, CELL_DONE, done0 + j * (j + 1) // 2)
            if (j % VCOLS == VCOLS - 1) | (j == n - 1):
                # columns j - j % VCOLS .. j are complete (column j waited for column j - 1,
                # which waited for j - 2, ...): to V, then say so
                for m in range(1, last + 1):
                    for c in range(max2(j - j % VCOLS, m - 1), j + 1):
                        V[vo[m] + c - (m - 1)] = vbuf[c & (RING - 1), m]
                release(prog, PROG_FLUSHED, j)
        return 0

    return _lazy_dp
