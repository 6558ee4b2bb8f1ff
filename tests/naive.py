"""Slow, obviously-correct reference implementations of docs/definitions.md.

Plain Python loops over frames, intervals and subsets. Imports nothing from ``keyposes``: this
module is the oracle the package is checked against, so it must not share code with it.

Contents
--------
error_table(positions, spheres=None, *, weights=None, error="interp", time_weight=0.0)
    E[i][j] = max over i < f < j of the frame error (zeros elsewhere).
cubic_table(positions), cubic_fit(X, i, j)
    The "cubic" error: the least-squares Hermite through each interval's ends.
salient_poses_dp(E, k_max=None)
    The all-k minimax DP with the contract's tie rule (smallest predecessor wins).
brute_force(E, fixed=(), return_sets=False)
    Minimax cost for every k over all subsets containing 0, N-1 and the pins (small N only).
set_cost(E, frames)
    Largest E over consecutive chosen frames.
saliency_raw(sets, ks, n_frames)
    h[f] = (1/|K|) * sum over k in K of [f in S(k)] / k.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

# Slerp thresholds, as in docs/definitions.md (Exactness notes).
LERP_SIN = 1e-12  # sin(omega) below this (endpoints nearly equal): normalised lerp
ANTIPODAL_SIN = 1e-6  # sin(omega) below this with p_i . p_j < 0: no unique slerp


# ----------------------------------------------------------------------------------------------
# small vector helpers on plain Python floats
# ----------------------------------------------------------------------------------------------


def _sub(a, b):
    return [x - y for x, y in zip(a, b, strict=True)]


def _dot(a, b):
    return math.fsum(x * y for x, y in zip(a, b, strict=True))


def _norm(a):
    return math.sqrt(_dot(a, a))


def _cross(a, b):
    return [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]


def _lerp(a, b, t):
    return [(1.0 - t) * x + t * y for x, y in zip(a, b, strict=True)]


# ----------------------------------------------------------------------------------------------
# frame errors
# ----------------------------------------------------------------------------------------------


def interp_position_error(xi, xj, xf, t):
    """|x_f - ((1-t) x_i + t x_j)|."""
    return _norm(_sub(xf, _lerp(xi, xj, t)))


def slerp(pi, pj, t):
    """Spherical interpolation of unit vectors; None when the endpoints are antipodal."""
    s = _norm(_cross(pi, pj))
    c = _dot(pi, pj)
    if s < ANTIPODAL_SIN and c < 0.0:
        return None
    if s < LERP_SIN:
        q = _lerp(pi, pj, t)
        n = _norm(q)
        return [x / n for x in q]
    w = math.atan2(s, c)
    sw = math.sin(w)
    a = math.sin((1.0 - t) * w) / sw
    b = math.sin(t * w) / sw
    return [a * x + b * y for x, y in zip(pi, pj, strict=True)]


def sphere_error(pi, pj, pf, t, r):
    """Geodesic arc length r * angle(p_f, slerp(p_i, p_j, t)); pi * r if antipodal."""
    s = slerp(pi, pj, t)
    if s is None:
        return math.pi * r
    chord = _norm(_sub(pf, s))
    return r * 2.0 * math.asin(min(1.0, chord / 2.0))


def line_error(xi, xj, xf):
    """Distance from x_f to the infinite line through x_i and x_j (to the point if equal)."""
    v = _sub(xj, xi)
    u = _sub(xf, xi)
    vv = _dot(v, v)
    if vv == 0.0:
        return _norm(u)
    s = _dot(u, v) / vv
    return _norm([a - s * b for a, b in zip(u, v, strict=True)])


# ----------------------------------------------------------------------------------------------
# error table
# ----------------------------------------------------------------------------------------------


def _as_rows(a):
    a = np.asarray(a, dtype=np.float64)
    return [list(map(float, row)) for row in a]


def error_table(positions, spheres=None, *, weights=None, error="interp", time_weight=0.0):
    """Reference error table, (N, N) float64, E[i, j] for i < j and zeros elsewhere.

    positions : (N, D) array or None.  spheres : sequence of (N, 3) arrays of constant norm.
    weights : one weight per part present, positions first (default all 1).
    error : "interp" (lerp/slerp, combined root of weighted squares), "line" (positions only;
    time_weight * f is appended to frame f as an extra coordinate) or "cubic" (positions only:
    see :func:`cubic_table`).
    """
    if error == "cubic":
        if spheres or positions is None:
            raise ValueError("cubic error takes position parts only")
        w = 1.0 if weights is None else float(list(weights)[0])
        return w * cubic_table(positions)
    spheres = [] if spheres is None else list(spheres)
    parts = []  # (kind, rows, radius)
    if positions is not None:
        parts.append(("pos", _as_rows(positions), None))
    for u in spheres:
        u = np.asarray(u, dtype=np.float64)
        norms = np.sqrt(np.sum(u * u, axis=1))
        r = float(np.mean(norms))
        unit = [[float(x) / float(n) for x in row] for row, n in zip(u, norms, strict=True)]
        parts.append(("sph", unit, r))
    if not parts:
        raise ValueError("no curve parts")
    n = len(parts[0][1])
    if weights is None:
        weights = [1.0] * len(parts)
    weights = [float(w) for w in weights]
    if len(weights) != len(parts):
        raise ValueError("one weight per part")

    if error == "line":
        if spheres or positions is None:
            raise ValueError("line error takes position parts only")
        rows = parts[0][1]
        if time_weight:
            rows = [row + [time_weight * f] for f, row in enumerate(rows)]
        w = weights[0]
        E = np.zeros((n, n))
        for i in range(n):
            for j in range(i + 2, n):
                E[i, j] = max(w * line_error(rows[i], rows[j], rows[f]) for f in range(i + 1, j))
        return E

    if error != "interp":
        raise ValueError(f"unknown error {error!r}")
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            worst = 0.0
            for f in range(i + 1, j):
                t = (f - i) / (j - i)
                total = 0.0
                for (kind, rows, r), w in zip(parts, weights, strict=True):
                    if kind == "pos":
                        d = interp_position_error(rows[i], rows[j], rows[f], t)
                    else:
                        d = sphere_error(rows[i], rows[j], rows[f], t, r)
                    total += (w * d) ** 2
                worst = max(worst, math.sqrt(total))
            E[i, j] = worst
    return E


def mean_error_table(positions):
    """Reference table of interpolation error with the interval error the mean (not the
    largest) of its in-between frames' distances |x_f - lerp(x_i, x_j, t)|."""
    rows = _as_rows(positions)
    n = len(rows)
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            d = [interp_position_error(rows[i], rows[j], rows[f], (f - i) / (j - i))
                 for f in range(i + 1, j)]
            E[i, j] = math.fsum(d) / len(d)
    return E


def hermite_basis(t):
    """(H00, H01, H10, H11) of the cubic Hermite on [0, 1] at t: h(t) = H00 p0 + H01 p1 +
    H10 m0 + H11 m1 for end values p0, p1 and end slopes m0, m1."""
    return (2 * t**3 - 3 * t**2 + 1, -2 * t**3 + 3 * t**2, t**3 - 2 * t**2 + t, t**3 - t**2)


def cubic_fit(X, i, j):
    """The cubic of DESIGN.md's "cubic" error on interval (i, j): per coordinate the Hermite
    with h(0) = X_i, h(1) = X_j and both end slopes chosen by least squares against the
    in-between frames (one 2 x 2 system shared by all coordinates; numpy's lstsq, which takes
    the minimum-norm solution when j - i = 2 leaves one frame for two slopes). Returns
    (slopes (2, D), fitted values (j - i - 1, D) at the in-between frames)."""
    X = np.asarray(X, dtype=np.float64)
    f = np.arange(i + 1, j)
    t = (f - i) / (j - i)
    h00, h01, h10, h11 = hermite_basis(t)
    rhs = X[f] - np.outer(h00, X[i]) - np.outer(h01, X[j])
    A = np.column_stack([h10, h11])
    slopes = np.linalg.lstsq(A, rhs, rcond=None)[0]
    return slopes, np.outer(h00, X[i]) + np.outer(h01, X[j]) + A @ slopes


def cubic_table(positions):
    """E[i, j] = max over i < f < j of |X_f - h(t)|, h the least-squares Hermite of
    :func:`cubic_fit` (Euclidean over the coordinates); zeros elsewhere."""
    X = np.asarray(positions, dtype=np.float64)
    if X.ndim == 1:
        X = X[:, None]
    n = X.shape[0]
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            _, fit = cubic_fit(X, i, j)
            worst = 0.0
            for q, f in enumerate(range(i + 1, j)):
                worst = max(worst, _norm([float(v) for v in X[f] - fit[q]]))
            E[i, j] = worst
    return E


# ----------------------------------------------------------------------------------------------
# selection
# ----------------------------------------------------------------------------------------------


def salient_poses_dp(E, k_max=None, fixed=(), objective="max"):
    """The all-k minimax DP of docs/definitions.md (Selections), literally.

    C_1[0] = 0; C_m[j] = min over i < j of max(C_{m-1}[i], E[i][j]); C_k = C_k[N-1].
    With objective="sum" the additive DP: C_m[j] = min over i < j of C_{m-1}[i] + E[i][j].
    Ties: among predecessors with (bitwise) equal value the smallest i wins.
    With pinned frames ``fixed``, a step i -> j that skips a pinned frame (i < p < j) is not
    allowed, so exactly the sets containing every pin are searched.

    Returns (C, sets): C is a float64 array of length k_max + 1 indexed by k (NaN for k < 2,
    inf where no set of k frames contains the pins), sets maps every finite k -> sorted list of
    the k chosen frames.
    """
    E = np.asarray(E, dtype=np.float64)
    n = E.shape[0]
    if k_max is None:
        k_max = n
    pins = set(map(int, fixed))
    inf = math.inf
    prev = [0.0] + [inf] * (n - 1)  # C_1
    back = {}  # m -> list of predecessors per j
    C = np.full(k_max + 1, np.nan)
    for m in range(2, k_max + 1):
        cur = [inf] * n
        pred = [-1] * n
        for j in range(1, n):
            best = inf
            arg = -1
            for i in range(j):  # ascending: a later i replaces only if strictly smaller
                if any(i < p < j for p in pins):
                    continue
                if objective == "sum":
                    v = prev[i] + float(E[i, j])
                else:
                    v = max(prev[i], float(E[i, j]))
                if v < best:
                    best = v
                    arg = i
            cur[j] = best
            pred[j] = arg
        back[m] = pred
        C[m] = cur[n - 1]
        prev = cur
    sets = {}
    for k in range(2, k_max + 1):
        if C[k] == inf:
            continue
        frames = [n - 1]
        j = n - 1
        for m in range(k, 1, -1):
            j = back[m][j]
            frames.append(j)
        frames.reverse()
        assert frames[0] == 0, "back-pointers must end at frame 0"
        sets[k] = frames
    return C, sets


def set_cost(E, frames):
    """max over consecutive chosen frames (a, b) of E[a][b]."""
    frames = sorted(frames)
    return max(float(E[a, b]) for a, b in itertools.pairwise(frames))


def curve_set_cost(positions, frames, spheres=None, *, weights=None):
    """max over consecutive chosen frames (a, b) of the interpolation error E[a][b], from the
    curve itself (as error_table, without the table: O(N D) for a set)."""
    spheres = [] if spheres is None else list(spheres)
    parts = []
    if positions is not None:
        parts.append(("pos", _as_rows(positions), None))
    for u in spheres:
        u = np.asarray(u, dtype=np.float64)
        norms = np.sqrt(np.sum(u * u, axis=1))
        unit = [[float(x) / float(n) for x in row] for row, n in zip(u, norms, strict=True)]
        parts.append(("sph", unit, float(np.mean(norms))))
    weights = [1.0] * len(parts) if weights is None else [float(w) for w in weights]
    worst = 0.0
    for i, j in itertools.pairwise(sorted(int(f) for f in frames)):
        for f in range(i + 1, j):
            t = (f - i) / (j - i)
            total = 0.0
            for (kind, rows, r), w in zip(parts, weights, strict=True):
                if kind == "pos":
                    d = interp_position_error(rows[i], rows[j], rows[f], t)
                else:
                    d = sphere_error(rows[i], rows[j], rows[f], t, r)
                total += (w * d) ** 2
            worst = max(worst, math.sqrt(total))
    return worst


def set_sum(E, frames):
    """Sum over consecutive chosen frames (a, b) of E[a][b], added from the first interval
    on (the order in which a DP over frames adds them)."""
    frames = sorted(frames)
    total = 0.0
    for a, b in itertools.pairwise(frames):
        total = total + float(E[a, b])
    return total


def brute_force_sum(E, fixed=(), return_sets=False):
    """The additive objective by brute force: per k the least sum of interval errors over all
    subsets containing 0, N-1 and every frame in ``fixed``; as :func:`brute_force` returns."""
    return brute_force(E, fixed, return_sets, cost=set_sum)


def brute_force(E, fixed=(), return_sets=False, cost=None):
    """Minimax cost per k over all subsets containing 0, N-1 and every frame in ``fixed``
    (or the least ``cost(E, frames)`` when given: :func:`set_sum` for the additive objective).

    Returns C (float64, length N + 1, indexed by k, NaN where no set of k frames exists), and
    with return_sets=True also a dict k -> list of every optimal set (sorted tuples).
    """
    cost = set_cost if cost is None else cost
    E = np.asarray(E, dtype=np.float64)
    n = E.shape[0]
    if n > 12:
        raise ValueError("brute force is for tiny N")
    required = sorted({0, n - 1, *map(int, fixed)})
    free = [f for f in range(n) if f not in required]
    C = np.full(n + 1, np.nan)
    best_sets = {}
    for r in range(len(free) + 1):
        for extra in itertools.combinations(free, r):
            frames = tuple(sorted(required + list(extra)))
            k = len(frames)
            c = cost(E, frames)
            if np.isnan(C[k]) or c < C[k]:
                C[k] = c
                best_sets[k] = [frames]
            elif c == C[k]:
                best_sets[k].append(frames)
    if return_sets:
        return C, best_sets
    return C


# ----------------------------------------------------------------------------------------------
# saliency diagram
# ----------------------------------------------------------------------------------------------


def saliency_raw(sets, ks, n_frames):
    """h[f] = (1/|K|) * sum over k in K of [f in S(k)] / k; sums to 1."""
    ks = list(ks)
    h = [0.0] * n_frames
    for k in ks:
        frames = sets[k]
        assert len(frames) == k
        for f in frames:
            h[f] += 1.0 / k
    return np.array([x / len(ks) for x in h])


def gain_raw(E, sets, ks, n_frames, rtol=1e-9):
    """Gain-weighted saliency (docs/definitions.md), literally.

    In the k-set s_0 < ... < s_{k-1}, inner frame s_q gains
    g = E[s_{q-1}][s_{q+1}] - max(E[s_{q-1}][s_q], E[s_q][s_{q+1}]), counted as 0 when
    g <= rtol * E[0][N-1]; the ends gain 0. The set's weights are g / sum(g), or 1/k on
    every frame when all gains are 0. h is their mean over ks.
    """
    floor = rtol * float(E[0, n_frames - 1])
    ks = list(ks)
    h = [0.0] * n_frames
    for k in ks:
        s = list(sets[k])
        assert len(s) == k
        gains = [0.0] * k
        for q in range(1, k - 1):
            a, f, b = s[q - 1], s[q], s[q + 1]
            g = float(E[a, b]) - max(float(E[a, f]), float(E[f, b]))
            gains[q] = g if g > floor else 0.0
        total = math.fsum(gains)
        for q in range(k):
            h[s[q]] += gains[q] / total if total > 0 else 1.0 / k
    return np.array([x / len(ks) for x in h])


# ----------------------------------------------------------------------------------------------
# comparing takes
# ----------------------------------------------------------------------------------------------


def match_cost_brute(ta, tb, max_offset):
    """Least cost of a monotone one-to-one matching of times ta to tb, over every matching:
    sum of |ta_i - tb_j| over pairs (each within max_offset) + max_offset / 2 per unmatched
    point. Tiny inputs only."""
    ta, tb = list(ta), list(tb)
    best = math.inf
    for m in range(min(len(ta), len(tb)) + 1):
        for ia in itertools.combinations(range(len(ta)), m):
            for ib in itertools.combinations(range(len(tb)), m):  # in order: monotone
                d = [abs(ta[i] - tb[j]) for i, j in zip(ia, ib, strict=True)]
                if any(x > max_offset for x in d):
                    continue
                cost = math.fsum(d) + 0.5 * max_offset * (len(ta) + len(tb) - 2 * m)
                best = min(best, cost)
    return best


def joint_shares(positions, spheres, weights, sets, frames, width=3):
    """Shares of each position group (``width`` columns) and sphere part in the squared
    interpolation error over (p, q) for every set holding f between neighbours p < f < q,
    averaged over the sets with weight 1/k. Rows of NaN where no set has f inside."""
    X = _as_rows(positions)
    sph = []
    for u in spheres:
        u = np.asarray(u, dtype=np.float64)
        norms = np.sqrt(np.sum(u * u, axis=1))
        sph.append(([[float(x) / float(n) for x in row] for row, n in
                     zip(u, norms, strict=True)], float(np.mean(norms))))
    weights = [1.0] * (1 + len(sph)) if weights is None else [float(w) for w in weights]
    n_groups = len(X[0]) // width
    out = []
    for f in frames:
        acc = [0.0] * (n_groups + len(sph))
        wsum = 0.0
        for k, s in sets.items():
            s = list(s)
            if f not in s[1:-1]:
                continue
            q = s.index(f)
            a, b = s[q - 1], s[q + 1]
            v = [0.0] * len(acc)
            for m in range(a + 1, b):
                t = (m - a) / (b - a)
                for g in range(n_groups):
                    cols = slice(g * width, (g + 1) * width)
                    d = interp_position_error(X[a][cols], X[b][cols], X[m][cols], t)
                    v[g] += (weights[0] * d) ** 2
                for p, (rows, r) in enumerate(sph):
                    d = sphere_error(rows[a], rows[b], rows[m], t, r)
                    v[n_groups + p] += (weights[1 + p] * d) ** 2
            total = math.fsum(v)
            if total > 0:
                acc = [x + y / total / k for x, y in zip(acc, v, strict=True)]
                wsum += 1.0 / k
        out.append([x / wsum if wsum > 0 else math.nan for x in acc])
    return np.array(out)


# ----------------------------------------------------------------------------------------------
# skeleton playback error (docs/definitions.md, Errors: skeleton playback error)
# ----------------------------------------------------------------------------------------------


def _qmul(a, b):
    """Hamilton product of scalar-last quaternions (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz]


def _qrot(q, v):
    """v rotated by the unit quaternion q: the vector part of q (0, v) q*."""
    conj = [-q[0], -q[1], -q[2], q[3]]
    return _qmul(_qmul(q, [v[0], v[1], v[2], 0.0]), conj)[:3]


def quat_slerp(q0, q1, t):
    """Slerp of unit quaternions, q1 taken in q0's hemisphere (lerp when they coincide)."""
    if _dot(q0, q1) < 0.0:
        q1 = [-x for x in q1]
    c = min(1.0, _dot(q0, q1))
    w = math.acos(c)
    if math.sin(w) < 1e-12:
        return _lerp(q0, q1, t)
    a = math.sin((1.0 - t) * w) / math.sin(w)
    b = math.sin(t * w) / math.sin(w)
    return [a * x + b * y for x, y in zip(q0, q1, strict=True)]


def skeleton_fk(local_quats, root, offsets, parents):
    """Global joint positions (J lists of 3) of one frame: the root at ``root``, every other
    joint at its parent's position plus the parent's global rotation applied to its offset."""
    n_j = len(parents)
    gq = [None] * n_j
    gp = [None] * n_j
    for b in range(n_j):
        p = parents[b]
        if p < 0:
            gq[b] = list(local_quats[b])
            gp[b] = list(root)
        else:
            gq[b] = _qmul(gq[p], local_quats[b])
            gp[b] = [x + y for x, y in zip(gp[p], _qrot(gq[p], offsets[b]), strict=True)]
    return gp


def skeleton_error_table(rotations, root, offsets, parents, *, interval="max", joints="norm"):
    """Reference skeleton playback table (T, T): E[i, j] over the in-between frames f of the
    distances of the joints rebuilt from slerped local rotations and a lerped root from the
    real ones, per frame the norm (root of the sum of squares), mean or sum over joints, per
    interval the max or mean over frames."""
    q = np.asarray(rotations, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    root = np.asarray(root, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.float64)
    parents = [int(p) for p in parents]
    n, n_j = q.shape[0], q.shape[1]
    real = [skeleton_fk(q[f].tolist(), root[f].tolist(), offsets.tolist(), parents)
            for f in range(n)]
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            errs = []
            for f in range(i + 1, j):
                t = (f - i) / (j - i)
                lq = [quat_slerp(q[i, b].tolist(), q[j, b].tolist(), t) for b in range(n_j)]
                rp = _lerp(root[i].tolist(), root[j].tolist(), t)
                rebuilt = skeleton_fk(lq, rp, offsets.tolist(), parents)
                d = [_norm(_sub(rebuilt[b], real[f][b])) for b in range(n_j)]
                if joints == "norm":
                    errs.append(math.sqrt(math.fsum(x * x for x in d)))
                elif joints == "mean":
                    errs.append(math.fsum(d) / n_j)
                else:
                    errs.append(math.fsum(d))
            E[i, j] = max(errs) if interval == "max" else math.fsum(errs) / len(errs)
    return E
