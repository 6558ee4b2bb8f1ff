"""Quiet runs for the lazy DP (``_kernels/quiet.py``): near-holds, whose entries the table
recomputes directly from the frames, found and given a Gram matrix of their own.

A quiet run is frames s..e of the detrended positions X (N, D) whose residuals Y_k from the
line through X_s and X_e all have |Y_k|^2 <= TINY * scale2 / QUIET_SHARE (the table's
threshold, see ``_kernels/table.py``). For s <= i < f < j <= e, the interpolation residual
X_f - lerp(X_i, X_j, t) is Y_f - lerp(Y_i, Y_j, t) (a line in time cancels), at most 2 max |Y|
long, so its square is at most 4 / QUIET_SHARE of the threshold; the table's Gram form is off
by at most GRAM_ERROR (D + 10) eps scale2 (checked below an eighth of the threshold), so the
table's Gram maximum of every such interval is below it and the table computes the interval
directly: the lazy DP may bound those direct values by the run's own Gram matrix instead.
The runs' Gram matrices take at most as much memory as the take's (QUIET_MEMORY) and half of
what is free (QUIET_FREE); a run beyond that keeps the direct values (as slow as before).

The bounds' constants (``_kernels/quiet.py``'s DV, DG, GAM) follow from the usual rounding
model (each operation off by at most u = eps / 2 relative, a dot product of D terms by
D u |x| |y|), with MX the largest |X_k| and R the largest |Y_k| of the run (as computed,
times 1 + 1e-6), both per run:

* the direct form's residual vector r (``table.interp_sq_frame``: a = fl(1 - t)) is within
  9 u MX of its exact value; that exact value is within 28 u MX + 4 u R of the exact residual
  of the stored Y with 1 - t (the line's rounding, 7 u MX a frame, its slope times the
  rounding of t, the rounding of Y itself and of a): DV = 64 eps (MX + R), about twice that;
* a Gram value g (the same expression, ``table.interp_term``, on G_q = fl(Y Y^T)) has 16
  terms of size at most R^2, each off by D u R^2, and ~10 roundings of partial sums of at most
  16 R^2: DG = 64 (D + 10) eps R^2, about eight times that;
* the sum of D squares: GAM = 2 (D + 2) eps.
"""

from __future__ import annotations

import numpy as np

from keyposes._kernels.gram import gram
from keyposes._kernels.quiet import DG, DV, EBAR, GAM, QSTART
from keyposes._kernels.table import TINY
from keyposes._memory import available_memory

EPS = float(np.finfo(np.float64).eps)
# A run's residuals are at most this share of the table's threshold (squared).
QUIET_SHARE = 5.0
# The table's Gram form error, in units of (D + 10) eps scale2: ~8 by the count in the module
# docstring, 32 here; no run is quiet unless it is below an eighth of the threshold.
GRAM_ERROR = 32.0
# Runs shorter than this are left to the direct values (O(L D) an entry, cheap).
QUIET_MIN = 32
# The runs' Gram matrices together take at most this share of the take's (N^2 entries), and
# this share of the memory free.
QUIET_MEMORY = 1.0
QUIET_FREE = 0.5


def no_runs(n: int):
    """The kernel arrays of a take without quiet runs (see :func:`quiet_runs`): no ``qid``."""
    return (np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((1, 8)),
            np.zeros(1), np.zeros(1))


def quiet_runs(X: np.ndarray, scale2: float, hold: np.ndarray | None = None, w2: float = 1.0,
               scale: float = 1.0):
    """(qid, qrow, qc, GQ, gq): the quiet runs of the detrended positions X (N, D) and their
    Gram matrices in ``_kernels/quiet.py``'s layouts; ``hold`` (N,) the last frame of each
    frame's run of equal frames (a run inside one is left out: its entries are 0 already);
    ``w2``, ``scale``: the squared position weight and the table's scale (for EBAR)."""
    n, D = X.shape
    tiny = TINY * scale2
    if n < QUIET_MIN or D == 0 or not tiny > 0.0 or \
            GRAM_ERROR * (D + 10) * EPS * scale2 > tiny / 8:
        return no_runs(n)
    limit = tiny / QUIET_SHARE
    # candidates: stretches whose second differences are all small (a line has none)
    d2 = np.einsum("ij,ij->i", *(2 * [X[2:] - 2.0 * X[1:-1] + X[:-2]]))
    small = np.concatenate([[False], d2 <= limit, [False]])
    edges = np.flatnonzero(np.diff(small.astype(np.int8)))
    todo = []  # frames p .. q + 1 for the small ones p + 1 .. q, apart from the last run's
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        todo.append((max(int(a), todo[-1][1] + 1 if todo else 0), int(b) + 1))
    runs = []
    while todo:  # each split at its largest residual until every run is quiet
        s, e = todo.pop()
        if e - s + 1 < QUIET_MIN or (hold is not None and hold[s] >= e):
            continue
        Y = _residuals(X, s, e)
        r2 = np.einsum("ij,ij->i", Y, Y)
        k = int(np.argmax(r2))
        if r2[k] <= limit:
            runs.append((s, e))
        else:
            todo += [(s, s + k - 1), (s + k + 1, e)]
    runs.sort(key=lambda r: r[0] - r[1])  # the longest first, within the memory share
    free = available_memory()
    room = QUIET_MEMORY * n * n if free is None else min(QUIET_MEMORY * n * n,
                                                          QUIET_FREE * free / 8.0)
    kept, size = [], 0
    for s, e in runs:
        if size + (e - s + 1) ** 2 <= room:
            kept.append((s, e))
            size += (e - s + 1) ** 2
    if not kept:
        return no_runs(n)
    kept.sort()
    qid = np.full(n, -1, dtype=np.int64)
    qrow = np.zeros(n, dtype=np.int64)
    qc = np.zeros((len(kept), 8))
    GQ = np.empty(size)
    gq = np.zeros(n)
    base = 0
    for q, (s, e) in enumerate(kept):
        L = e - s + 1
        Y = _residuals(X, s, e)
        G = gram(Y)
        GQ[base:base + L * L] = G.ravel()
        gq[s:e + 1] = np.diagonal(G)
        qid[s:e + 1] = q
        qrow[s:e + 1] = base + np.arange(L) * L - s
        mx = float(np.sqrt(np.einsum("ij,ij->i", X[s:e + 1], X[s:e + 1]).max())) * (1 + 1e-6)
        r = float(np.sqrt(np.einsum("ij,ij->i", Y, Y).max())) * (1 + 1e-6)
        qc[q, [DV, DG, GAM]] = 64 * EPS * (mx + r), 64 * (D + 10) * EPS * r * r, \
            2 * (D + 2) * EPS
        # every entry inside: its residuals at most 2 r long (1 + 1e-6: the kernel's roundings)
        qc[q, EBAR] = np.sqrt(w2 * (1 + qc[q, GAM])) * (2 * r + qc[q, DV]) * scale * (1 + 1e-6)
        qc[q, QSTART] = s
        base += L * L
    return qid, qrow, qc, GQ, gq


def _residuals(X: np.ndarray, s: int, e: int) -> np.ndarray:
    """Frames s..e of X minus the line through X_s and X_e."""
    w = (np.arange(e - s + 1, dtype=np.float64) / (e - s))[:, None]
    return X[s:e + 1] - (X[s] + w * (X[e] - X[s]))
