"""Peaks and their prominences, as ``scipy.signal.find_peaks(x, prominence=0.0)`` gives them.

Importing ``scipy.signal`` costs 1.5-3 s on the project's machine (it loads scipy.stats and
the array-API layers), more than the rest of a cached ``keyposes demo``'s analysis; the
diagram needs only these two steps, written here in numpy on scipy's definitions (tested
against scipy in ``tests/test_peaks.py``):

* a peak is a sample larger than its left neighbour and whose run of equal values ends above
  a smaller right neighbour; a flat top's peak is its middle sample (rounded down); the ends
  are never peaks;
* its prominence is its height above the higher of the two lowest points between it and the
  nearest strictly higher sample on each side (or the end of the signal).
"""

from __future__ import annotations

import numpy as np

__all__ = ["find_peaks"]


def find_peaks(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(peaks, prominences) of a 1-D float array: int64 indices ascending, float64."""
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[0]
    if n < 3:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    # Runs of equal values: a run [s, e] is a peak's flat top when it rises from s - 1 and
    # falls to e + 1 (s >= 1, e <= n - 2).
    change = np.flatnonzero(x[1:] != x[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change - 1, [n - 1]])
    inner = (starts >= 1) & (ends <= n - 2)
    s, e = starts[inner], ends[inner]
    top = (x[s - 1] < x[s]) & (x[e + 1] < x[e])
    peaks = ((s[top] + e[top]) // 2).astype(np.int64)
    if not peaks.size:
        return peaks, np.zeros(0)
    left = _nearest_higher(x, peaks, reverse=False)
    right = _nearest_higher(x, peaks, reverse=True)
    prom = np.empty(peaks.size)
    for q, (p, lo, hi) in enumerate(zip(peaks, left, right, strict=True)):
        prom[q] = x[p] - max(x[lo : p + 1].min(), x[p : hi + 1].min())
    return peaks, prom


def _nearest_higher(x: np.ndarray, peaks: np.ndarray, *, reverse: bool) -> np.ndarray:
    """For each peak, the first index of the stretch between it and the nearest strictly
    higher sample to its left (``reverse``: the last index, to its right), the signal's end
    where there is none: a monotonic stack over the samples, O(N)."""
    n = x.shape[0]
    order = range(n - 1, -1, -1) if reverse else range(n)
    bound = np.empty(n, dtype=np.int64)
    stack: list[int] = []
    values = x.tolist()
    for i in order:
        v = values[i]
        while stack and values[stack[-1]] <= v:
            stack.pop()
        if stack:
            bound[i] = stack[-1] - 1 if reverse else stack[-1] + 1
        else:
            bound[i] = n - 1 if reverse else 0
        stack.append(i)
    return bound[peaks]
