"""The exact method without the error table: the lazy DP of ``_kernels/lazy.py``.

``lazy_salient_poses(parts, k_max=..., fixed=...)`` gives bitwise the Selections of
``salient_poses(error_table(parts), k_max=..., fixed=...)``, in O(N^2) memory (the Gram
matrix, 8 N^2 bytes, the DP values of every level, 4 N k_max bytes, and 2-byte back-pointers)
and a small share of the table's N^3 / 6 interval-frame evaluations.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from keyposes._kernels.lazy import N_STATS, _lazy_dp
from keyposes._prepared import PreparedCurve, overflow_message
from keyposes._validation import check_frames, check_k
from keyposes.selection import Segment, Selections


def gram(parts: PreparedCurve):
    """(G, gd, scale2, has_pos): the Gram matrix of the positions as the table kernel has it
    (the same product, so the same rounding), its diagonal and largest diagonal entry."""
    n = parts.n_frames
    has_pos = parts.X.shape[1] > 0 and parts.wp > 0.0
    if not has_pos:
        return np.zeros((1, 1)), np.zeros(n), 0.0, False
    G = parts.X @ parts.X.T
    gd = np.ascontiguousarray(np.diagonal(G))
    return G, gd, float(gd.max()), True


def lazy_salient_poses(parts: PreparedCurve, *, k_max=None, fixed=(), stacklevel: int = 4):
    """``salient_poses(error_table(parts), k_max=k_max, fixed=fixed)`` without the table:
    the same Selections, bitwise, and (``.stats``) the work the lazy DP did."""
    n = parts.n_frames
    k_max = n if k_max is None else check_k(k_max, n, "k_max")
    pins = check_frames(fixed, n, "fixed")
    anchors = np.union1d(pins, [0, n - 1])
    n_seg = anchors.size - 1
    if n_seg > 1 and k_max < anchors.size:
        raise ValueError(f"k_max={k_max} is less than the {anchors.size} keyframes the pins "
                         "and both ends need")
    m_cap = k_max - n_seg + 1
    check_exact_fits(n, k_max, stacklevel=stacklevel)
    G, gd, scale2, has_pos = gram(parts)
    w2 = parts.wp * parts.wp
    stats = np.zeros(N_STATS, dtype=np.int64)
    segments = []
    for a, b in zip(anchors[:-1], anchors[1:], strict=True):
        a, b = int(a), int(b)
        m = b - a + 1
        m_max = min(m, m_cap)
        off = np.zeros((m_max + 1, m), dtype=np.uint16 if m < 65536 else np.uint32)
        seg_stats = np.zeros(N_STATS, dtype=np.int64)
        C = _lazy_dp(G, gd, scale2, parts.X, parts.P, parts.wr, w2, parts.scale, parts.line,
                     has_pos, a, m, m_max, off, seg_stats)
        if not np.isfinite(C[2:]).all():
            raise ValueError(overflow_message())
        stats += seg_stats
        segments.append(Segment(a, b, C, off, int(seg_stats[1])))
    sel = Selections(segments, n, k_max, pins)
    sel.stats = dict(zip(("triples", "visits", "redos", "entries", "touched"), map(int, stats),
                         strict=True))
    return sel


# Measured on this project's shared 2-core machine, one thread, synthetic D = 93 curves: the
# lazy DP's seconds grow like N^2.3 (see benchmarks/bench_lazy.py).
SECONDS_AT_10000 = 45.0
TIME_EXPONENT = 2.3
# method="exact" warns (saying what it needs) when its estimate exceeds this many seconds.
WARN_SECONDS = 60.0


def exact_cost(n: int, k_max: int | None = None) -> tuple[float, float]:
    """(bytes, seconds): what the exact method needs for n frames and k_max levels."""
    k = n if k_max is None else k_max
    values = 8.0 * (k * n - k * (k - 1) / 2.0)  # level m holds frames m - 1 .. n - 1
    back = (2.0 if n < 65536 else 4.0) * (k + 1) * n
    nbytes = 8.0 * n * n + values + back + 64.0 * n
    seconds = SECONDS_AT_10000 * (n / 10000.0) ** TIME_EXPONENT * (0.5 + 0.5 * k / n)
    return nbytes, seconds


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.1f} GiB"


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"


def check_exact_fits(n: int, k_max: int | None = None, *, stacklevel: int = 3) -> None:
    """Before the exact method starts: a ValueError saying what it needs if this machine
    lacks the memory, a warning if it will take long."""
    nbytes, seconds = exact_cost(n, k_max)
    avail = available_memory()
    if avail is not None and nbytes > 0.9 * avail:
        raise ValueError(
            f"method='exact' on {n} frames needs about {_gib(nbytes)} of memory (the Gram "
            f"matrix, 8 N^2 bytes, and the DP values of every level) and about "
            f"{_duration(seconds)}; {_gib(avail)} is available. Use method='auto', "
            "'banded' or 'segmented' (linear in N), or fewer frames (a step), or a smaller "
            "k_max")
    if seconds > WARN_SECONDS:
        warnings.warn(f"method='exact' on {n} frames: expect about {_duration(seconds)} and "
                      f"{_gib(nbytes)} of memory", stacklevel=stacklevel)
