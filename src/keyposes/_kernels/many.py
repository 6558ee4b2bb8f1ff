"""Many short windows in one compiled call: each window's table, its all-k DP and its results.

A task (one per thread, :mod:`keyposes._tasks`) takes the windows ``task, task + n_tasks,
...`` and, window by window, builds the window's error table in one (T, T) buffer, runs the
all-k DP of :mod:`keyposes._kernels.dp` on it and writes the window's row of every result
(skeleton windows with the additive objective and interval="max": the DP of
:mod:`keyposes._kernels.skeleton_dp`, the same results without the whole table).
No Python runs per window, and a thread holds one window's table at a time (never B x T x T).

Layouts (trusted: the wrapper validates):

* windows are stacked frame rows: window w is rows ``starts[w] .. starts[w + 1] - 1`` of ``X``
  (positions, (sum T, D)) or of ``lq`` (local quaternions, (sum T, J, 4)) and ``root``
  ((sum T, 3)), or (``TABLES``) its (T, T) error table is ``tab[tstarts[w]:tstarts[w + 1]]``
  flattened; ``kind`` says which (``POSITIONS``, ``SKELETON`` or ``TABLES``);
* the table buffer holds the Gram matrix in its upper triangle while the position table is
  made, and the table ``E[j, i]`` (i < j) in its lower triangle, so column j of the table is
  row j of the buffer, contiguous (``dp.minimax_dp(..., row=T)``);
* results, one row per window: ``errors`` (B, K + 1) C_k (NaN where not computed, left as
  given for skipped windows); ``sets`` (B, sum of ks) the optimal sets of the asked ``ks``
  back to back; ``counts`` (B, T_max) int64, how many k of ``kmask`` put frame f in their set;
  ``raw`` (B, T_max) the saliency diagram's raw values (the mean over those k of
  [f in S(k)] / k).
"""

import math

import numpy as np
from numba import njit

from keyposes._kernels._config import FASTMATH_FINITE
from keyposes._kernels.dp import backtrack, minimax_dp
from keyposes._kernels.skeleton import FRAME_MAX, scratch, skeleton_table
from keyposes._kernels.skeleton_dp import lazy_dp
from keyposes._kernels.table import TINY, interp_sq_frame, interp_term

POSITIONS = 0
SKELETON = 1
TABLES = 2


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def prepare_window(X, a, n):
    """(Xw, scale): rows a..a+n-1 of X detrended (least-squares line in time removed: the
    interpolation error does not change) and divided by a power of two, ``scale``, that
    brings the largest |value| to [0.5, 1) (exact)."""
    D = X.shape[1]
    top = 0.0
    for f in range(n):
        for d in range(D):
            top = max(top, abs(X[a + f, d]))
    scale = 1.0
    if top > 0.0:
        scale = math.ldexp(1.0, math.frexp(top)[1])
    inv = 1.0 / scale
    Xw = np.empty((n, D))
    mid = 0.5 * (n - 1)
    ff = 0.0
    for f in range(n):
        ff += (f - mid) * (f - mid)
    for d in range(D):
        mean = 0.0
        slope = 0.0
        for f in range(n):
            v = X[a + f, d] * inv
            mean += v
            slope += (f - mid) * v
        mean /= n
        slope = slope / ff if ff > 0.0 else 0.0
        for f in range(n):
            Xw[f, d] = X[a + f, d] * inv - mean - (f - mid) * slope
    return Xw, scale


@njit(cache=True, nogil=True, fastmath=FASTMATH_FINITE)
def interp_lower(Xw, E, n, scale, frame_mode):
    """E[j, i] = scale * the largest (``FRAME_MAX``) or the mean (``FRAME_MEAN``) over
    i < f < j of |X_f - lerp(X_i, X_j)|, from the Gram matrix in E's upper triangle and
    diagonal (read only there), each frame by the expression every interpolation kernel
    uses (``table.interp_term``). Where the Gram form has lost its digits it is recomputed
    directly, as ``error_table`` does: an interval whose largest squared residual is below
    TINY of the data's (max), or such a frame (mean)."""
    scale2 = 0.0
    for f in range(n):
        scale2 = max(scale2, E[f, f])
    small = TINY * scale2
    for i in range(n - 2):
        gii = E[i, i]
        for j in range(i + 2, n):
            gij = E[i, j]
            c2 = gii + E[j, j] - 2.0 * gij
            c1 = 2.0 * gij - 2.0 * gii
            inv = 1.0 / (j - i)
            s = 0.0
            for f in range(i + 1, j):
                t = (f - i) * inv
                gif = E[i, f]
                r2 = interp_term(E[f, f] - 2.0 * gif + gii, gif, E[f, j], c1, c2, t)
                if frame_mode == FRAME_MAX:
                    s = max(s, r2)
                else:
                    if r2 <= small:
                        r2 = interp_sq_frame(Xw, i, j, f, t)
                    s += math.sqrt(max(r2, 0.0))
            if frame_mode == FRAME_MAX:
                if s <= small:
                    s = 0.0
                    for f in range(i + 1, j):
                        s = max(s, interp_sq_frame(Xw, i, j, f, (f - i) * inv))
                E[j, i] = scale * math.sqrt(s)
            else:
                E[j, i] = scale * s / (j - i - 1)


@njit(cache=True, nogil=True)
def position_table(X, a, n, frame_mode):
    """A position window's table, in the lower triangle of an (n, n) buffer (returned): the
    largest or the mean in-between interpolation error (see :func:`interp_lower`)."""
    Xw, scale = prepare_window(X, a, n)
    E = np.dot(Xw, Xw.T)
    interp_lower(Xw, E, n, scale, frame_mode)
    return E


@njit(cache=True, nogil=True)
def lower_valid(E, n):
    """Zero the lower triangle's first subdiagonal (no in-betweens) and test the inclusion
    bound per column: valid[j] when E[j, i] >= E[j, i'] / 2 for every i < i' < j."""
    valid = np.zeros(n, dtype=np.bool_)
    for j in range(1, n):
        E[j, j - 1] = 0.0
        ok = True
        run = 0.0
        for i in range(j - 1, -1, -1):
            e = E[j, i]
            if e < 0.5 * run:
                ok = False
            run = max(run, e)
        valid[j] = ok
    return valid


# Window status codes (``status[w] = (code, frame, joint)``).
OK = 0
NOT_FINITE = 1  # NaN or inf in the window's data (frame)
ZERO_QUATERNION = 2  # a quaternion of length 0 (frame, joint)
NEGATIVE = 3  # a table entry below 0 (row, column)


@njit(cache=True, nogil=True)
def check_positions(X, a, n, status):
    """status = (NOT_FINITE, frame, 0) for the first frame with NaN or inf; True if fine."""
    for f in range(n):
        for d in range(X.shape[1]):
            if not np.isfinite(X[a + f, d]):
                status[0] = NOT_FINITE
                status[1] = f
                return False
    return True


@njit(cache=True, nogil=True)
def unit_window(lq, root, a, n, scalar_first, q, status):
    """q[:n] = the window's quaternions scaled to unit length (reordered to scalar-last when
    ``scalar_first``); False with ``status`` set for NaN/inf (rotations or root) or a
    quaternion of zero length."""
    J = lq.shape[1]
    for f in range(n):
        for c in range(3):
            if not np.isfinite(root[a + f, c]):
                status[0] = NOT_FINITE
                status[1] = f
                return False
        for b in range(J):
            s = 0.0
            for c in range(4):
                v = lq[a + f, b, (c + 1) % 4] if scalar_first else lq[a + f, b, c]
                if not np.isfinite(v):
                    status[0] = NOT_FINITE
                    status[1] = f
                    status[2] = b
                    return False
                q[f, b, c] = v
                s += v * v
            if not s > 0.0:
                status[0] = ZERO_QUATERNION
                status[1] = f
                status[2] = b
                return False
            inv = 1.0 / math.sqrt(s)
            for c in range(4):
                q[f, b, c] *= inv
    return True


@njit(cache=True, nogil=True)
def table_lower(tab, t0, n, status):
    """The (n, n) table at ``tab[t0:]``, strict upper triangle (j - i >= 2) into the lower
    one; None with ``status`` set for a value that is not finite or negative."""
    E = np.empty((n, n))
    for j in range(n):
        for i in range(j - 1):
            e = tab[t0 + i * n + j]
            if not (e >= 0.0 and e < np.inf):
                status[0] = NEGATIVE if e < 0.0 else NOT_FINITE
                status[1] = i
                status[2] = j
                return None
            E[j, i] = e
    return E


@njit(cache=True, nogil=True)
def many_task(kind, X, lq, root, offsets, parents, tab, tstarts, starts, scalar_first,
              joint_mode, frame_mode, additive, k_cap, ks, kmask, errors, sets, counts, raw,
              blur, saliency, status, task, n_tasks):
    """Windows task, task + n_tasks, ...: table, all-k DP (k up to min(T, k_cap)), results
    (see the module's layouts). ``ks`` sorted; ``kmask[k]``: k counts for ``counts`` and
    ``raw``. A window of ``blur.shape[0]`` frames also gets ``saliency[w] = raw[w] @ blur``
    divided by its sum (the blurred diagram). A window whose data is bad gets ``status[w]``
    (code, frame, joint) and no results; the others are computed."""
    B = starts.shape[0] - 1
    t_max = 0
    for w in range(B):
        t_max = max(t_max, starts[w + 1] - starts[w])
    J = lq.shape[1]
    work = scratch(t_max if kind == SKELETON else 1, J if kind == SKELETON else 1)
    qbuf = np.empty((t_max if kind == SKELETON else 1, J, 4))
    for w in range(task, B, n_tasks):
        a = starts[w]
        n = starts[w + 1] - a
        if kind == POSITIONS:
            if not check_positions(X, a, n, status[w]):
                continue
            E = position_table(X, a, n, frame_mode)
        elif kind == TABLES:
            E = table_lower(tab, tstarts[w], n, status[w])
            if E is None:
                continue
        elif not unit_window(lq, root, a, n, scalar_first, qbuf, status[w]):
            continue
        k_max = min(n, k_cap)
        off = np.zeros((k_max + 1, n), dtype=np.uint16)
        if kind == SKELETON and additive and frame_mode == FRAME_MAX:
            C, _, _ = lazy_dp(qbuf[:n], root[a : a + n], offsets, parents, joint_mode,
                              frame_mode, k_max, off, work, additive)  # without the table
        else:
            if kind == SKELETON:
                E = np.empty((n, n))
                skeleton_table(qbuf[:n], root[a : a + n], offsets, parents, joint_mode,
                               frame_mode, E, work, True)
            valid = lower_valid(E, n)
            C, _ = minimax_dp(E.reshape(n * n), valid, n, k_max, True, off, additive, n)
        for k in range(2, k_max + 1):
            errors[w, k] = C[k]
        pos = 0
        for q in range(ks.shape[0]):
            k = ks[q]
            if k <= k_max:
                frames = backtrack(off, k, n - 1)
                for r in range(k):
                    sets[w, pos + r] = frames[r]
            pos += k
        used = 0
        for k in range(2, k_max + 1):
            if not kmask[k]:
                continue
            used += 1
            wk = 1.0 / k
            j = n - 1
            counts[w, j] += 1
            raw[w, j] += wk
            for level in range(k, 1, -1):
                j -= np.int64(off[level, j])
                counts[w, j] += 1
                raw[w, j] += wk
        if used:
            for f in range(n):
                raw[w, f] /= used
        if n == blur.shape[0] and used:
            total = 0.0
            for c in range(n):
                v = 0.0
                for f in range(n):
                    v += raw[w, f] * blur[f, c]
                saliency[w, c] = v
                total += v
            for c in range(n):
                saliency[w, c] /= total
