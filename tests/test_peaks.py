"""keyposes._peaks.find_peaks equals scipy.signal.find_peaks(x, prominence=0.0)."""

import numpy as np
import pytest
from scipy.signal import find_peaks as scipy_find_peaks

from keyposes._peaks import find_peaks


def _scipy(x):
    peaks, props = scipy_find_peaks(x, prominence=0.0)
    return peaks, props["prominences"]


@pytest.mark.parametrize("seed", range(40))
def test_equals_scipy_with_plateaus_and_ties(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    x = rng.integers(0, 4, size=n).astype(float)  # few levels: plateaus, equal peaks
    peaks, prom = find_peaks(x)
    ref_peaks, ref_prom = _scipy(x)
    assert peaks.dtype == np.int64 and peaks.tolist() == ref_peaks.tolist()
    np.testing.assert_array_equal(prom, ref_prom)


@pytest.mark.parametrize("seed", range(10))
def test_equals_scipy_on_smooth_signals(seed):
    rng = np.random.default_rng(100 + seed)
    x = np.convolve(rng.random(3000), np.ones(25) / 25, mode="same")
    peaks, prom = find_peaks(x)
    ref_peaks, ref_prom = _scipy(x)
    assert peaks.tolist() == ref_peaks.tolist()
    np.testing.assert_array_equal(prom, ref_prom)


@pytest.mark.parametrize(("x", "peaks", "prom"), [
    ([], [], []), ([1.0], [], []), ([0.0, 1.0], [], []),
    ([0, 2, 2, 2, 0], [2], [2]),          # a flat top: its middle
    ([0, 2, 2, 0], [1], [2]),             # an even one: rounded down
    ([0, 1, 1], [], []),                  # a plateau running to the end is no peak
    ([3, 1, 2, 1, 4, 0], [2, 4], [1, 3]),   # 4 - the higher of the two sides' lows, 1
])
def test_small_cases(x, peaks, prom):
    p, q = find_peaks(np.array(x, dtype=float))
    assert p.tolist() == peaks and q.tolist() == prom
