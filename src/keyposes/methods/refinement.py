"""The refined method's refinement: a k-set moved, keyframe by keyframe, to the best chain
within +-radius frames of it at full resolution (coarse to fine window DPs, kernel
``_kernels/refine.py``). Used by :mod:`keyposes.methods.refined`.
"""

from __future__ import annotations

import math

import numpy as np

from keyposes._kernels.refine import chain_sq, window_chain
from keyposes._prepared import PreparedCurve

__all__ = ["FINE_J", "PASSES", "chain_value", "levels", "refine", "scan_arrays", "transposed"]

# Window DPs per level of the refinement at most (another while a keyframe ends on a
# window's edge). One: a second costs about 1.6x the time (measured at 100,000 frames, k =
# 2..50, one thread: 5.6 s against 3.5 s) for 0.01% of C_k at the median (bench_smallk's
# takes at 30,000 frames: median 1.0056 against 1.0045 of the exact C_k, worst 1.022
# against 1.017).
PASSES = 1
# The last level (every frame) moves each keyframe by at most this many frames: the level
# before it has left each within half its stride (at most 3) of the best on its grid.
FINE_J = 2


def transposed(parts: PreparedCurve, res: int = 1) -> np.ndarray:
    """Every ``res``-th frame of the positions transposed, (D, ceil(N / res)) C-contiguous,
    for the refinement's vectorised scans (interpolation error on positions only); else an
    empty (0, 0) array."""
    if parts.line or parts.P.shape[0] or not parts.X.shape[1] or parts.wp == 0.0:
        return np.empty((0, 0))
    return np.ascontiguousarray(parts.X[::res].T)


def levels(radius: int) -> list[tuple[int, int]]:
    """(stride, J) of each level of :func:`refine` for a radius: every ``ceil(r / 4)``-th
    frame within +-r, then r = that stride, down to every frame."""
    out = []
    r = max(int(radius), 1)
    while True:
        stride = -(-r // 4)
        out.append((stride, -(-r // stride)))
        if stride == 1:
            return out
        r = stride


def scan_arrays(parts: PreparedCurve, radius: int, coarse: bool) -> dict[int, np.ndarray]:
    """{res: transposed(parts, res)} for the levels of :func:`refine` (res 1 always)."""
    need = {1} | ({stride for stride, _ in levels(radius)} if coarse else set())
    return {res: transposed(parts, res) for res in sorted(need)}


def refine(parts: PreparedCurve, frames: np.ndarray, pins: np.ndarray, radius: int,
           passes: int = PASSES, scans: dict | None = None, coarse: bool = True,
           fine_j: int = FINE_J, fine_passes: int | None = None
           ) -> tuple[np.ndarray, float]:
    """(the best chain found with each keyframe within about +-radius of ``frames``, its
    largest squared interval error in kernel units). Ends and pins stay. Coarse to fine
    (:func:`levels`; the last level moves each keyframe by at most ``fine_j`` frames), each
    level re-centred up to ``passes`` (``fine_passes`` on the last) times while a keyframe
    ends on its window's edge. ``coarse``: a level of stride s > 1 measures interval errors
    on every s-th frame only (lower bounds, as the subsample's DP does); the last level, on
    every frame, is exact. A coarse level's chain is kept only if its true error is no
    larger. The value returned is exact (that of the last level's chain, or of
    ``frames``)."""
    frames = np.asarray(frames, dtype=np.int64)
    scans = scan_arrays(parts, radius, coarse) if scans is None else scans
    fixed = np.isin(frames, pins)
    fixed[[0, -1]] = True
    now = chain_value(parts, scans, 1, frames)
    for stride, J in levels(radius):
        if stride == 1:
            J = min(J, fine_j)
        res = stride if coarse else 1
        p = fine_passes if stride == 1 and fine_passes is not None else passes
        out, v = level(parts, scans, res, frames, fixed, stride, J, p,
                        now if res == 1 else None)
        if res == 1:
            frames, now = out, v
            continue
        if out is not frames:
            # exact when no larger than now (else it stops once beyond)
            true = chain_value(parts, scans, 1, out, np.nextafter(now, math.inf))
            if true <= now:
                frames, now = out, true
    return frames, now


def chain_value(parts, scans, res, frames, cap=math.inf):
    """The chain's largest squared interval error (kernel units), on every res-th frame:
    exactly when it is below ``cap``, else some partial maximum >= cap."""
    return chain_sq(parts.X, scans[res], res, parts.wp, parts.P, parts.wr, parts.line,
                    frames, cap)


def level(parts, scans, res, frames, fixed, stride, J, passes, now=None):
    """Window DPs on the grid of ``stride`` frames, +-J steps around the keyframes, interval
    errors on every res-th frame: (the chain, its value on that grid). ``now``: the value
    of ``frames`` there, if known."""
    if now is None:
        now = chain_value(parts, scans, res, frames)
    for _ in range(passes):
        lo, hi = windows(frames, fixed, stride * J)
        cap = now * (1.0 + 2e-9) if math.isfinite(now) else math.inf
        out = np.empty_like(frames)
        v = window_chain(parts.X, scans[res], res, parts.wp, parts.P, parts.wr, parts.line,
                         lo, hi, frames, stride, J, cap, out)
        if not math.isfinite(v) or np.array_equal(out, frames) or not v <= now:
            break
        edge = np.abs(out - frames) == stride * J
        frames, now = out, v
        if not (edge & ~fixed).any():
            break
    return frames, now


def windows(c: np.ndarray, fixed: np.ndarray, r: int):
    """Disjoint windows c -+ r around the keyframes c (split at the midpoints between
    them), one frame for the fixed ones."""
    lo, hi = c - r, c + r
    mid = (c[:-1] + c[1:]) // 2
    hi[:-1] = np.minimum(hi[:-1], mid)
    lo[1:] = np.maximum(lo[1:], mid + 1)
    lo[fixed] = c[fixed]
    hi[fixed] = c[fixed]
    return np.ascontiguousarray(lo), np.ascontiguousarray(hi)
