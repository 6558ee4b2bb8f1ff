"""The exact all-k minimax DP without the error table ("lazy" evaluation of its entries).

The columns j are swept once, all levels of column j in one go, with a per-column memo of each
entry's partial maximum, so that most candidates lose on C_{m-1}[i] or a partial maximum over a
few frames; on two threads the columns are shared by parity, as a pipeline. Results are bitwise
those of ``error_table`` + ``salient_poses`` (the table's own expressions, its tie rule).
docs/lazy.md describes the algorithm, the pipeline and the layouts (``G``, ``V``, ``off``).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH
from keyposes._kernels.cells import CELL_DONE, CELL_STOP, acquire, peek, prefetch, publish, release
from keyposes._kernels.entries import (
    ARGD,
    ARGF,
    C2,
    CUBIC,
    CUBIC_SPAN,
    DONE,
    EV,
    GIJ,
    HI,
    INTERP,
    LB,
    LINE,
    LO,
    PARTIAL,
    QRUN,
    SEED,
    SPHERES,
    STAMP,
    STATE,
    UNTOUCHED,
    ZERO,
    complete_entry,
    cubic_complete,
    cubic_scan,
    direct_scan,
    held_candidate,
    interp_scan,
    interp_seed,
    line_scan,
    lower_bound,
    memo_bound,
    merge_revived,
    sphere_scan,
)
from keyposes._kernels.lazy_ops import max2, min2
from keyposes._kernels.pipeline import PROG_FLUSHED, PROG_STRIDE, RING, VCOLS, flush, wait_for
from keyposes._kernels.quiet import (
    quiet_candidate,
    quiet_column,
    quiet_exact,
    quiet_grow,
    quiet_start,
)
from keyposes._kernels.table import (
    LINE_ROUNDING,
    TINY,
)

# Live candidates after one that passes whose seed's Gram line is prefetched.
SEED_AHEAD = 2
# Live candidates whose next-level DP values are prefetched at each level.
PREFETCH = 16


def lazy_dp(mode, threads=1, full=False, quiet=False):
    """The lazy DP kernel for entry mode ``mode`` (see :func:`entry_mode`) run by up to
    ``threads`` calls together, compiled (or loaded from the cache) on its first use, each
    variant its own kernel. ``full``: with the rare step, the redo (docs/lazy.md); without it
    (the default) the kernel stops at the first column that needs one and returns it.
    ``quiet``: with quiet runs (INTERP only, ``quiet.py``)."""
    key = (mode, threads > 1, full, quiet and mode == INTERP)
    kernel = _KERNELS.get(key)
    if kernel is None:
        kernel = _KERNELS[key] = _make_lazy_dp(*key)
    return kernel


_KERNELS = {}


def _make_lazy_dp(mode, par, full, quiet):
    """``_lazy_dp`` for one entry mode, on one thread or several (``par``), with the rare steps
    or without (``full``; ``fast`` = not full), with quiet runs or without (``quiet``):
    constants Numba prunes by (docs/lazy.md)."""
    fast = not full

    # _nrt=False: no reference counts (the kernel allocates nothing; its arrays are the
    # caller's), so an inlined helper's array arguments cost no atomic increment (docs/lazy.md)
    @njit(cache=True, nogil=True, fastmath=FASTMATH, error_model="numpy", no_cfunc_wrapper=True,
          _nrt=False)
    def _lazy_dp(G, gd, scale2, X, P, wr, w2, scale, line, has_pos, sym, a, n, m_max, offT, stats,
                 cells, V, vbuf, prog, tid, nth, done0, vo, mi, mf, scr, arc, alive, dropped,
                 revived, merged, invt, sph_abs, hold, hstart, runv, runs, qid, qrow, qc, GQ,
                 gq, qrunv, qruns, cub, j0):
        """The DP values C_m[i] (into ``V``, ``vbuf``) for m = 2..m_max of frames a .. a + n - 1
        and the back-pointers ``offT``, as ``dp.minimax_dp`` over their error table, for the
        columns j = 1 + tid, 1 + tid + nth, ... from ``j0`` on: 0 once done, else (without the
        rare steps) the column to go on from. docs/lazy.md says what the caller sets, ``stats``
        (pipeline.N_STATS) and ``cells`` (CELL_DONE, CELL_TOTAL, CELL_STOP: stops the run).
        ``cub``: CUBIC mode's (frame moments, records, length constants, (2, D) scratch, the
        position weight) (``values.cubic.lazy_args``); small placeholders otherwise."""
        Am, F, nk, ab, wp = cub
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
            qsl = quiet_column(qid, qc, a, j) if quiet else j  # its quiet run: qsl .. j - 1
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
                    seen, stop = wait_for(prog, pslot, need, seen, stats, cells)
                    if stop:
                        break
                if m > last:
                    break
                if m == 3:  # (the column's quiet run as one candidate: from qsl on)
                    for i1 in range(1, max2(min2(hs, qsl), 1)):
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
                if quiet and (m >= 3) & (qsl < j):  # the quiet run as one candidate (or not)
                    best, arg, na, qsl = quiet_candidate(V, vbuf, vb, flushed, qrunv, qruns, m,
                                                         qsl, hs, j, qc, qid[a + j], best, arg,
                                                         alive, na, stats)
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
                                    if (fb - fa < 2 or mode == ZERO or hold[fa] >= fb
                                            or (mode == CUBIC and fb - fa < CUBIC_SPAN)):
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
                                        q = np.int64(-1)
                                        if quiet:  # a quiet run's entry: its own Gram
                                            q = quiet_start(qid, GQ, gq, qrow, fa, fb, mi, mf, scr,
                                                            i)
                                        mi[i, LO] = s  # an empty range at the seed
                                        mi[i, HI] = s - 1
                                        mf[i, LB] = 0.0
                                        mi[i, ARGF] = s
                                        mf[i, EV] = 0.0  # (the direct values', see ARGD)
                                        mi[i, ARGD] = s
                                        if mode == INTERP and thr < inf and q < 0:
                                            interp_seed(G, gd, X, fa, fb, s, sym, invt, tiny,
                                                        mi, mf, i, stats)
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
                                                if quiet and mi[i, QRUN] >= 0:
                                                    quiet_exact(X, GQ, gq, qrow, qc, fa, fb,
                                                                invt[fb - fa], mi, mf, scr, i,
                                                                stats)
                                                # the maximum of table.interp_sq_direct's
                                                # values (>= 0: in any order), every frame
                                                # scanned (the Gram maximum never exceeded
                                                # TINY on the way)
                                                lb = mf[i, EV]
                                                mi[i, ARGF] = mi[i, ARGD]
                                            mf[i, EV] = math.sqrt(w2 * lb) * scale
                                        elif mode == ZERO:
                                            mf[i, EV] = 0.0
                                        elif mode == CUBIC:
                                            mf[i, EV] = cubic_complete(X, fa, fb, lb, scale2, wp,
                                                                       scale, scr[0], ab, stats)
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
                                        q = mi[i, QRUN] if quiet else np.int64(-1)
                                        if q >= 0:  # (see quiet.py)
                                            pm, fm = quiet_grow(GQ, gq, qrow, qc, q, fa, fb, f0,
                                                                f1, inv, pm, fm, mi, mf, scr, i)
                                        elif mode == INTERP:  # one loop per mode
                                            pm, fm = interp_scan(G, gd, fa, fb, f0, f1, gii, c1,
                                                                 c2, inv, pm, fm)
                                            if pm <= tiny:
                                                # the Gram form has cancelled (a hold, a
                                                # steady drift): the direct values too, a
                                                # lower bound the Gram values are not
                                                stats[7] += f1 - f0 + 1
                                                direct_scan(X, fa, fb, f0, f1, inv, mi, mf, i)
                                        elif mode == LINE:
                                            pm, fm = line_scan(G, gd, X, fa, fb, f0, f1, gii,
                                                               gij, c2, tiny, rnd, pm, fm)
                                        elif mode == CUBIC:
                                            pm, fm = cubic_scan(G, gd, Am, F, nk, fa, fb, f0,
                                                                f1, pm, fm)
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
                flush(V, vbuf, vo, prog, j, last)
        return 0

    return _lazy_dp
