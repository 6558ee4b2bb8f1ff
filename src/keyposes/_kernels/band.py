"""Band-limited kernels for long takes: the error table for j - i <= L only, the minimax DP
over it, the lower bound behind its certificate, and a fast exact (max, min) convolution.

Layouts: the band table is stored by columns, ``Ec[j, d] = E[j - d, j]`` for 2 <= d <= L and
``d <= j`` (zeros elsewhere), shape (N, L + 1) float64, so the DP's scan over the predecessors
of ``j`` is contiguous. A chunk of rows ``i`` in ``[c0, c0 + n_rows)`` is computed from the
chunk's own frames ``Xs = X[c0 : c0 + n_rows + L]`` (detrended or centred by the caller);
inside the chunk frames are numbered locally. The chunk's Gram band is kept twice, by rows
``Gb[r, d] = Xs_r . Xs_{r+d}`` and by columns ``Gr[q, e] = Xs_{q-L+e} . Xs_q``, so that both
``G[i, f]`` and ``G[f, j]`` are contiguous in ``f``. Back-pointers ``off[m, j] = j - i`` fit
uint16 for every L < 65,536.

The entries come from ``table.py``'s own kernels (``interval_error``, ``interp_lanes``) on the
band's Gram rows, so a band entry equals the full table's entry to rounding.
"""


import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH, FASTMATH_FINITE
from keyposes._kernels.table import BLOCK, interp_lanes, interval_error, row_scratch

# The DP bounds predecessors in blocks of 2**BLOCK_SHIFT (see band_block_bounds).
BLOCK_SHIFT = 4


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def band_gram_rows(Xs, L, Gb, r0, r1):
    """Rows r0..r1-1 of the Gram band by rows, ``Gb[r, d] = Xs_r . Xs_{r+d}`` (zeros past
    the last frame): a task of the band's Gram matrix (see the module layout)."""
    M, D = Xs.shape
    for r in range(r0, r1):
        for d in range(min(L, M - 1 - r) + 1):
            s = 0.0
            for c in range(D):
                s += Xs[r, c] * Xs[r + d, c]
            Gb[r, d] = s


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def band_gram_cols(Gb, L, Gr, q0, q1):
    """Rows q0..q1-1 of the Gram band by columns, ``Gr[q, e] = Gb[q - L + e, L - e]``."""
    for q in range(q0, q1):
        for e in range(L + 1):
            p = q - L + e
            if p >= 0:
                Gr[q, e] = Gb[p, q - p]


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def band_chunk_task(Xs, wp, Ps, wr, line, n_rows, L, Ec, c0, Gb, Gr, gd, scale2, task,
                     n_tasks, count):
    """Task ``task`` of ``n_tasks`` of the band table rows ``c0 .. c0 + n_rows - 1`` into
    ``Ec`` (column form, global rows): blocks ``task, task + n_tasks, ...`` of ``BLOCK``
    rows, run on threads (:mod:`keyposes._tasks`).

    ``Xs`` (M, D) and ``Ps`` (S, M, 3) hold the chunk's frames ``c0 .. c0 + M - 1``; ``Gb``
    and ``Gr`` their Gram band (``band_gram_rows``, ``band_gram_cols``; zeros without a
    position part), ``gd`` its diagonal and ``scale2`` the largest of it. Each interval
    (i, j) is written once, to ``Ec[c0 + j, j - i]``: race-free. ``count`` is the task's
    progress counter ``[rows done, rows]`` (:mod:`keyposes._progress`).
    """
    M = Xs.shape[0]
    has_pos = Xs.shape[1] > 0 and wp > 0.0
    has_sph = Ps.shape[0] > 0
    w2 = wp * wp
    n_blocks = (n_rows + BLOCK - 1) // BLOCK
    count[1] = len(range(task, n_blocks, n_tasks)) * BLOCK
    gi, pf, out, lo, hi, arc, gT, pT, lanes, inv, c1, c2, e = row_scratch(M, Ps.shape[0])
    for blk in range(task, n_blocks, n_tasks):
        i0 = blk * BLOCK
        i1 = min(i0 + BLOCK, n_rows)
        if has_pos:
            for i in range(i0, i1):
                gii = gd[i]
                for f in range(i, min(i + L + 1, M)):
                    g = Gb[i, f - i]
                    gi[i - i0, f] = g
                    pf[i - i0, f] = gd[f] - 2.0 * g + gii
        # Columns every row of the block reaches inside the band go as vector lanes.
        lanes_ok = has_pos and not has_sph and not line and i1 - i0 == BLOCK
        if lanes_ok:
            for b in range(BLOCK):
                for f in range(i0 + b, min(i0 + b + L + 1, M)):
                    gT[f, b] = gi[b, f]
                    pT[f, b] = pf[b, f]
        for j in range(i0 + 2, min(i1 - 1 + L, M - 1) + 1):
            if lanes_ok and i1 <= j <= i0 + L:
                interp_lanes(Gr[j], L - j, Xs, gd, i0, j, scale2, gT, pT, lanes, inv,
                              c1, c2, e, w2, out)
                for b in range(BLOCK):
                    Ec[c0 + j, j - i0 - b] = e[b]
                continue
            for i in range(max(i0, j - L), min(i1, j - 1)):
                # Gr[j, f + L - j] = G[f, j]: the core kernel on the band layout
                Ec[c0 + j, j - i] = interval_error(Gr[j], L - j, Xs, gd, i, j, line, scale2,
                                              gi[i - i0], pf[i - i0], out, has_pos, Ps,
                                              wr, w2, arc, lo, hi)
        count[0] += BLOCK


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def band_lower_bound(Ec, L):
    """Half the smallest window maximum: a lower bound on E[i, j] for every j - i > L.

    An interval longer than L contains [i, i + L + 1], hence the intervals of rows i and i + 1
    and of columns i + L and i + L + 1 that lie in the band; by the inclusion bound
    E[i, j] >= E[a, b] / 2 for each of them (interpolation error on position parts only).
    Returns inf when N <= L + 1 (there is no longer interval).
    """
    N = Ec.shape[0]
    n_win = N - L - 1
    if n_win <= 0:
        return np.inf
    colmax = np.zeros(N)
    rowmax = np.zeros(N)
    for j in range(N):
        m = 0.0
        for d in range(1, min(L, j) + 1):
            m = max(m, Ec[j, d])
        colmax[j] = m
    for i in range(N):
        m = 0.0
        for d in range(1, min(L, N - 1 - i) + 1):
            m = max(m, Ec[i + d, d])
        rowmax[i] = m
    mu = np.inf
    for i in range(n_win):
        w = max(max(rowmax[i], rowmax[i + 1]), max(colmax[i + L], colmax[i + L + 1]))
        mu = min(mu, w)
    return 0.5 * mu


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def band_block_bounds(Ec, a, n, L):
    """(Emin, Emax, Tail): bounds on a column's errors by blocks of predecessors.

    Predecessors of local column j are grouped by block ``b = i >> BLOCK_SHIFT`` and
    addressed by the block distance ``r = (j >> BLOCK_SHIFT) - b``. ``Emin[j, r]`` and
    ``Emax[j, r]`` are the smallest and largest E[i, j] of block b inside the band
    (0 <= i, j - L <= i < j), inf and -inf if there is none; ``Tail[j, r]`` is the smallest
    over blocks r, r + 1, ... (block b and every block before it). Frames a .. a + n - 1
    of ``Ec``; O(n L), 3 n (L / 16 + 2) float64.
    """
    nb = (L >> BLOCK_SHIFT) + 2
    Emin = np.full((n, nb), np.inf)
    Emax = np.full((n, nb), -np.inf)
    Tail = np.full((n, nb), np.inf)
    for j in range(1, n):
        col = a + j
        bj = j >> BLOCK_SHIFT
        for i in range(max(0, j - L), j):
            r = bj - (i >> BLOCK_SHIFT)
            e = Ec[col, j - i]
            Emin[j, r] = min(Emin[j, r], e)
            Emax[j, r] = max(Emax[j, r], e)
        run = np.inf
        for r in range(nb - 1, -1, -1):
            run = min(run, Emin[j, r])
            Tail[j, r] = run
    return Emin, Emax, Tail


@njit(cache=True, nogil=True, fastmath=FASTMATH, inline="always")
def _band_column(Ec, a, j, lo, L, cap, cap_below, top, V, t, bmin, bmax, Emin, Emax, Tail,
                 guess):
    """Best predecessor of local column j at level t + 1 from level t (row ``V[t]``):
    (value, index, predecessors scanned).

    Exact for any table: blocks of predecessors are visited only while a lower bound says
    they might hold a value <= the best so far. The previous column's choice, shifted
    (``guess``), is tried first; from its block the walk goes up to ``top``, and down while
    the column's smallest E at or below the block (``Tail``) is low enough; a block is
    scanned only if neither its smallest previous value (``bmin[t]``) nor its smallest E
    (``Emin``) exceeds the best. Every test is strict and ties go to the smaller index
    explicitly, so the tie rule holds whatever the visiting order. A block whose lower
    bound equals the best holds ties at most: it is passed over if it starts after the
    best index, and if its upper bounds (``bmax[t]``, ``Emax``) say every entry ties, its
    first index is taken without a scan (plateaus of the previous level, where many
    predecessors tie, cost O(1) per block). Values >= ``cap`` are never accepted;
    ``cap_below`` is the largest float below it.
    """
    col = a + j
    ilo = max(lo, j - L)
    best = np.inf
    arg = j - 1
    if top < ilo:
        return best, arg, 0
    if guess < ilo or guess > top:
        guess = top
    e = Ec[col, j - guess]
    p = V[t, guess]
    v = p if p > e else e
    if v < cap:
        best = v
        arg = guess
    steps = 1
    bj = j >> BLOCK_SHIFT
    bg = guess >> BLOCK_SHIFT
    size = 1 << BLOCK_SHIFT
    for direction in range(2):
        if direction == 0:
            b, b_end, step = bg + 1, (top >> BLOCK_SHIFT) + 1, 1
        else:
            b, b_end, step = bg, (ilo >> BLOCK_SHIFT) - 1, -1
        while b != b_end:
            thr = min(best, cap_below)
            if direction == 1 and Tail[j, bj - b] > thr:
                break
            r = bj - b
            lb = max(bmin[t, b], Emin[j, r])
            i0 = max(b * size, ilo)
            if lb > thr or (lb >= best and i0 >= arg):
                pass  # nothing to accept here: all worse, or ties after the best index
            elif lb >= best and max(bmax[t, b], Emax[j, r]) <= best:
                arg = i0  # every entry ties with the best: the first one wins
            else:
                i1 = min(b * size + size - 1, top)
                # the block's smallest value first (a branch-free, vectorisable pass) ...
                bm = np.inf
                for i in range(i0, i1 + 1):
                    e = Ec[col, j - i]
                    p = V[t, i]
                    v = p if p > e else e
                    bm = v if v < bm else bm
                steps += i1 - i0 + 1
                # ... then its first index, only if it beats or may tie the best
                if bm < cap and (bm < best or (bm == best and i0 < arg)):
                    for i in range(i0, i1 + 1):
                        e = Ec[col, j - i]
                        p = V[t, i]
                        v = p if p > e else e
                        if v == bm:
                            if bm < best or i < arg:
                                best = bm
                                arg = i
                            break
            b += step
    return best, arg, steps


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def band_dp(Ec, a, n, L, m0, m1, m_max, cap, reach, Emin, Emax, Tail, prev, C, off):
    """Levels m = m0 .. m1 - 1 of the minimax DP on frames a .. a + n - 1 over the band.

    Resumable: ``prev`` holds level m0 - 1 on entry (``prev[0] = 0`` and inf elsewhere for
    m0 = 2) and level m1 - 1 on exit. Fills ``C[m]`` and ``off[m, :]``. Tie rule as
    ``dp.minimax_dp`` (smallest predecessor wins); each column is solved by
    ``_band_column`` from the block bounds ``Emin``, ``Emax``, ``Tail`` of
    ``band_block_bounds``, so the work per column does not grow with the spacing of the
    keyframes and no property of the table is assumed.

    One sweep over the columns computes all the levels: column j of level m needs level
    m - 1 at columns j - L .. j - 1 only, which the sweep has already passed, so each band
    row is read from memory once per call instead of once per level.

    Values >= ``cap`` are dropped (inf): with ``cap`` at most the certificate's bound, every
    result below ``cap`` is unchanged (its whole path is below ``cap``); a column farther
    than L from every value below ``cap`` of the level before is skipped. ``cap = inf``
    gives the plain banded DP. Column j is also skipped at levels m > m_max - reach[j]
    (``reach[j]``: fewest intervals below ``cap`` from j to the last frame, see
    ``band_reach``): no set of at most m_max keyframes through it exists, and every
    predecessor that could give a value below ``cap`` to a column that is kept is kept
    too, so nothing else changes. Skipped columns stay inf (their ``off`` untouched).
    Serial (one core). ``FASTMATH`` flags (no nnan/ninf): the inf sentinels compare
    exactly. Returns the predecessors scanned.
    """
    T = m1 - m0
    if T <= 0:
        return 0
    cap_below = np.nextafter(cap, -np.inf) if cap < np.inf else np.inf
    nbk = (n >> BLOCK_SHIFT) + 1
    V = np.full((T + 1, n), np.inf)  # V[t]: level m0 - 1 + t
    bmin = np.full((T + 1, nbk), np.inf)  # block minima and maxima of V[t] over the
    bmax = np.full((T + 1, nbk), -np.inf)  # columns the sweep has passed
    hi = np.full(T + 1, -1, dtype=np.int64)  # last column so far of V[t] below cap
    guess_d = np.ones(T + 1, dtype=np.int64)  # j - (the previous column's choice)
    for j in range(n):
        v = prev[j]
        V[0, j] = v
        b = j >> BLOCK_SHIFT
        bmin[0, b] = min(bmin[0, b], v)
        bmax[0, b] = max(bmax[0, b], v)
        if v < cap:
            hi[0] = j
    iters = 0
    for j in range(n):
        b = j >> BLOCK_SHIFT
        for t in range(T):
            m = m0 + t
            if j < m - 1 or j > (m - 1) * L or j > hi[t] + L or reach[j] > m_max - m:
                bmax[t + 1, b] = np.inf
                continue
            top = min(j - 1, hi[t])
            best, arg, k = _band_column(Ec, a, j, m - 2, L, cap, cap_below, top, V, t, bmin,
                                        bmax, Emin, Emax, Tail, j - guess_d[t + 1])
            iters += k
            off[m, j] = j - arg
            guess_d[t + 1] = j - arg
            if best < cap:
                V[t + 1, j] = best
                hi[t + 1] = j
                bmin[t + 1, b] = min(bmin[t + 1, b], best)
                bmax[t + 1, b] = max(bmax[t + 1, b], best)
            else:
                bmax[t + 1, b] = np.inf
    for t in range(T):
        C[m0 + t] = V[t + 1, n - 1]
    for j in range(n):
        prev[j] = V[T, j]
    return iters


@njit(cache=True, nogil=True)
def minmax_convolve_scan(F, C, n_max):
    """Same result as ``dp.minmax_convolve`` (H[n] = min over c of max(F[n - c], C[c]),
    ties to the smallest c, (inf, 0) where nothing is finite), in far fewer steps.

    For each n the scan starts at the previous n's choice and walks outward; it stops going
    up once the prefix minimum of F below n - c exceeds the best value, and going down once
    the prefix minimum of C up to c does: every unvisited c is then strictly worse, so the
    result, ties included, is exact. Only the finite ranges of F and C are visited.
    """
    H = np.full(n_max + 1, np.inf)
    choice = np.zeros(n_max + 1, dtype=np.int64)
    nF = F.shape[0]
    nC = C.shape[0]
    Flo = -1
    Fhi = -1
    for q in range(nF):
        if F[q] < np.inf:
            if Flo < 0:
                Flo = q
            Fhi = q
    Clo = -1
    Chi = -1
    for q in range(1, nC):
        if C[q] < np.inf:
            if Clo < 0:
                Clo = q
            Chi = q
    if Flo < 0 or Clo < 0:
        return H, choice
    Fpm = np.empty(nF)
    run = np.inf
    for q in range(nF):
        run = min(run, F[q])
        Fpm[q] = run
    Cpm = np.empty(nC)
    run = np.inf
    for q in range(nC):
        run = min(run, C[q])
        Cpm[q] = run
    last = Clo
    for n in range(n_max + 1):
        clo = max(Clo, n - Fhi)
        chi = min(Chi, n - Flo)
        if clo > chi:
            continue
        c0 = min(max(last, clo), chi)
        best = max(F[n - c0], C[c0])
        arg = c0
        for c in range(c0 + 1, chi + 1):
            if Fpm[n - c] > best:
                break
            v = max(F[n - c], C[c])
            if v < best:
                best = v
                arg = c
        for c in range(c0 - 1, clo - 1, -1):
            if Cpm[c] > best:
                break
            v = max(F[n - c], C[c])
            if v <= best and v < np.inf:
                best = v
                arg = c
        if best < np.inf:
            H[n] = best
            choice[n] = arg
        last = arg
    return H, choice


@njit(cache=True, nogil=True)
def path_costs(off, E, last, m_max):
    """C[m] = the largest E over the optimal m-set ending at ``last`` (back-pointers ``off``
    of an all-k DP from frame 0), m = 2..m_max: a prefix's C curve without rerunning the DP.
    Max is exact, so C[m] is bitwise the DP's own value."""
    C = np.full(m_max + 1, np.nan)
    for m in range(2, m_max + 1):
        j = last
        c = 0.0
        for level in range(m, 1, -1):
            i = j - np.int64(off[level, j])
            c = max(c, E[i, j])
            j = i
        C[m] = c
    return C


@njit(cache=True, nogil=True)
def band_reach(Ec, a, n, L, cap):
    """reach[j] = fewest intervals (i, i') of the band with E < ``cap`` leading from local
    frame j to the last frame n - 1 (a large number where there is none): a backward
    shortest path over the band, O(n L)."""
    big = np.int64(1) << 40
    reach = np.full(n, big, dtype=np.int64)
    reach[n - 1] = 0
    for i in range(n - 2, -1, -1):
        best = big
        for j in range(i + 1, min(i + L, n - 1) + 1):
            if reach[j] + 1 < best and Ec[a + j, j - i] < cap:
                best = reach[j] + 1
        reach[i] = best
    return reach
