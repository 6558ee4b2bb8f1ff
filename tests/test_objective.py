"""The additive objective (objective="sum"): the DP that minimises the sum of interval errors,
against tests/naive.py's DP and its brute force over subsets, with the tie rule checked on
integer tables (where sums are exact, so ties are exact)."""

import numpy as np
import pytest

import keyposes
import naive


def _random_table(rng, n, integers=False):
    E = rng.integers(0, 4, (n, n)).astype(float) if integers else rng.random((n, n))
    E = np.triu(E, 2)
    return E


@pytest.mark.parametrize("n", [3, 5, 8, 11])
def test_sum_matches_brute_force(rng, n):
    for _ in range(5):
        E = _random_table(rng, n)
        sel = keyposes.salient_poses(E, objective="sum")
        C = naive.brute_force_sum(E)
        assert sel.objective == "sum"
        assert np.allclose(sel.errors[2:], C[2:n + 1], rtol=1e-12, atol=0)
        for k in range(2, n + 1):
            frames = sel.keyframes(k)
            assert frames[0] == 0 and frames[-1] == n - 1 and frames.size == k
            assert np.isclose(naive.set_sum(E, frames), C[k], rtol=1e-12, atol=0)


def test_sum_differs_from_max():
    """A table where the two objectives choose different 3-sets (so the flag is not
    ignored): [0, 2, 4] has the smaller largest error (1.5 against 2.4), [0, 1, 4] the
    smaller sum (2.4 against 3.0)."""
    E = np.zeros((5, 5))
    E[0, 4] = 2.0
    E[0, 2], E[2, 4] = 1.5, 1.5
    E[1, 4], E[0, 3] = 2.4, 2.5
    E[1, 3] = 2.5
    assert keyposes.salient_poses(E).keyframes(3).tolist() == [0, 2, 4]
    sel = keyposes.salient_poses(E, objective="sum")
    assert sel.keyframes(3).tolist() == [0, 1, 4]
    assert sel.error(3) == 2.4 and sel.error(2) == 2.0


@pytest.mark.parametrize("prune", [True, False])
def test_tie_rule_on_integer_tables(rng, prune):
    """Integer entries: sums are exact, so ties are exact and the smallest predecessor must
    win, as in the naive DP (which scans predecessors upward and keeps the first best)."""
    for n in (6, 9, 14, 30):
        E = _random_table(rng, n, integers=True)
        sel = keyposes.salient_poses(E, objective="sum", prune=prune)
        C, sets = naive.salient_poses_dp(E, objective="sum")
        np.testing.assert_array_equal(sel.errors[2:], C[2:])
        for k in range(2, n + 1):
            assert sel.keyframes(k).tolist() == sets[k], k


def test_pins_with_the_sum(rng):
    """Pins: the optimum over the sets that contain them (brute force), allocated across the
    segments by the (min, +) convolution."""
    for _ in range(5):
        E = _random_table(rng, 10)
        sel = keyposes.salient_poses(E, objective="sum", fixed=[3, 6])
        C = naive.brute_force_sum(E, fixed=[3, 6])
        ks = sel.ks
        assert ks[0] == 4
        assert np.allclose(sel.errors[ks], C[ks], rtol=1e-12, atol=0)
        for k in ks:
            frames = sel.keyframes(k)
            assert {0, 3, 6, 9} <= set(frames.tolist())
            assert np.isclose(naive.set_sum(E, frames), C[k], rtol=1e-12, atol=0)


def test_pruning_is_exact_for_the_sum(rng):
    """On an interpolation table the inclusion bound holds (pruning is used): the same sets
    as without pruning, bitwise."""
    X = np.cumsum(rng.standard_normal((80, 3)), axis=0)
    E = keyposes.error_table(X)
    a = keyposes.salient_poses(E, objective="sum")
    b = keyposes.salient_poses(E, objective="sum", prune=False)
    np.testing.assert_array_equal(a.errors, b.errors)
    assert a.iterations < b.iterations
    for k in (2, 5, 17, 80):
        assert a.keyframes(k).tolist() == b.keyframes(k).tolist()


def test_bad_objective_and_overflow():
    E = np.triu(np.ones((5, 5)), 2)
    with pytest.raises(ValueError, match="objective must be one of"):
        keyposes.salient_poses(E, objective="mean")
    with pytest.raises(ValueError, match="too large to add up"):
        keyposes.salient_poses(E * 1e308, objective="sum")
