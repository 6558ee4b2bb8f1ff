"""What the banded method's "certified" promises (issue 14, item 4), tested as documented.

A certified k has the exact optimum C_k, to the tables' rounding (the band's table and the
full table are computed from differently detrended frames), and its set is an optimal set of
the exact problem to that rounding: its largest error in the full table is the exact C_k.
It is not always the very set the exact method's tie rule picks: where several sets tie
(held poses, repeated motion), the two tables' last bits break the tie differently.
"""

import numpy as np
import pytest

import keyposes


def _set_cost(E, frames):
    return max(E[a, b] for a, b in zip(frames[:-1], frames[1:], strict=True))


def _extent(X):
    f = np.arange(X.shape[0], dtype=float)
    A = np.column_stack([np.ones_like(f), f - f.mean()])
    R = X - A @ np.linalg.lstsq(A, X, rcond=None)[0]
    return float(np.sqrt((R * R).sum(axis=1).max()))


@pytest.mark.parametrize("seed", range(4))
def test_certified_k_are_exact_optima(seed):
    rng = np.random.default_rng(seed)
    n = 300
    X = np.cumsum(rng.normal(size=(n, 4)), axis=0)
    if seed % 2:  # held poses: many tied sets
        hold = rng.integers(20, n - 60)
        X[hold : hold + 40] = X[hold]
        X = np.round(X)
    E = keyposes.error_table(X)
    ex = keyposes.salient_poses(E)
    sel = keyposes.banded(X, band=80, k_max=200, uncertified=True)
    tol = 1e-9 * _extent(X) + 1e-12 * float(np.abs(E).max())
    ks = np.flatnonzero(sel.certified)
    assert ks.size
    for k in ks:
        k = int(k)
        assert sel.status(k) == "certified"
        assert abs(sel.error(k) - ex.error(k)) <= tol
        frames = sel.keyframes(k)
        assert frames.shape == (k,) and frames[0] == 0 and frames[-1] == n - 1
        assert np.all(np.diff(frames) > 0)
        assert _set_cost(E, frames) <= ex.error(k) + 2 * tol
