"""Checks of the oracle itself (tests/naive.py) on hand-computed values and against brute force.

These do not touch keyposes: if the oracle were wrong, every comparison built on it would be.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import naive


def test_straight_line_constant_speed_has_zero_interp_error():
    f = np.arange(7.0)[:, None]
    X = np.hstack([2 * f + 1, -f, 0.5 * f])
    E = naive.error_table(X)
    assert E.shape == (7, 7)
    np.testing.assert_allclose(E, 0.0, atol=1e-12)


def test_single_spike():
    X = np.array([[0.0], [0.0], [0.0], [3.0], [0.0], [0.0]])
    E = naive.error_table(X)
    assert E[0, 5] == 3.0
    assert E[0, 3] == pytest.approx(2.0)  # t = 2/3 at f = 2: 0 - 2 = -2
    assert E[4, 5] == 0.0 and E[3, 4] == 0.0
    assert np.all(np.tril(E) == 0.0)


def test_line_error_hand_values():
    X = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    assert naive.error_table(X, error="line")[0, 2] == pytest.approx(1.0)
    # non-uniform speed along a line: zero line error, non-zero interpolation error
    Y = np.array([[0.0, 0.0], [0.1, 0.1], [1.0, 1.0]])
    assert naive.error_table(Y, error="line")[0, 2] == pytest.approx(0.0, abs=1e-15)
    assert naive.error_table(Y)[0, 2] == pytest.approx(0.4 * math.sqrt(2))
    # X_i == X_j: distance to the point
    Z = np.array([[0.0], [1.0], [0.0]])
    assert naive.error_table(Z, error="line")[0, 2] == 1.0
    # 1-D with the frame number appended: (0, 0), (1, 1), (0, 2)
    assert naive.error_table(Z, error="line", time_weight=1.0)[0, 2] == pytest.approx(1.0)
    # time weight scales the extra coordinate: (0, 0), (0, 2), (0, 4) are collinear
    W = np.zeros((3, 1))
    assert naive.error_table(W, error="line", time_weight=2.0)[0, 2] == 0.0


def test_sphere_constant_speed_great_circle_is_zero():
    r = 2.5
    th = np.linspace(0.0, 2.0, 6)
    U = r * np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=1)
    np.testing.assert_allclose(naive.error_table(None, [U]), 0.0, atol=1e-12)


def test_sphere_geodesic_hand_value():
    r = 3.0
    th = np.array([0.0, 0.9, 1.0])  # slerp at t = 1/2 is angle 0.5, frame is at 0.9
    U = r * np.stack([np.cos(th), np.sin(th), np.zeros(3)], axis=1)
    assert naive.error_table(None, [U])[0, 2] == pytest.approx(r * 0.4, rel=1e-12)
    # off the great circle: frame 1 straight up from the midpoint
    V = r * np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    assert naive.error_table(None, [V])[0, 2] == pytest.approx(r * math.pi / 2, rel=1e-12)


def test_sphere_antipodal_endpoints_get_pi_r():
    r = 0.7
    U = r * np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert naive.error_table(None, [U])[0, 2] == pytest.approx(math.pi * r)


def test_parts_combine_as_root_of_weighted_squares():
    X = np.array([[0.0], [1.0], [0.0]])  # position error 1
    r = 2.0
    th = np.array([0.0, 0.9, 1.0])
    U = r * np.stack([np.cos(th), np.sin(th), np.zeros(3)], axis=1)  # sphere error 0.8
    E = naive.error_table(X, [U], weights=[3.0, 0.5])
    assert E[0, 2] == pytest.approx(math.hypot(3.0 * 1.0, 0.5 * 0.8))


def test_dp_all_zero_table_follows_tie_rule():
    n = 7
    C, sets = naive.salient_poses_dp(np.zeros((n, n)))
    for k in range(2, n + 1):
        assert C[k] == 0.0
        assert sets[k] == [*range(k - 1), n - 1]


def test_dp_small_hand_example():
    E = np.zeros((4, 4))
    E[0, 2], E[0, 3], E[1, 3] = 1.0, 5.0, 2.0
    C, sets = naive.salient_poses_dp(E)
    assert C[2] == 5.0 and sets[2] == [0, 3]
    assert C[3] == 1.0 and sets[3] == [0, 2, 3]  # {0,1,3} costs 2
    assert C[4] == 0.0 and sets[4] == [0, 1, 2, 3]


@st.composite
def small_tables(draw):
    n = draw(st.integers(2, 8))
    ints = draw(st.booleans())
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            if ints:
                E[i, j] = draw(st.integers(0, 3))
            else:
                E[i, j] = draw(st.floats(0, 10, allow_nan=False))
    return E


@given(small_tables())
def test_dp_matches_brute_force(E):
    n = E.shape[0]
    C, sets = naive.salient_poses_dp(E)
    B, best = naive.brute_force(E, return_sets=True)
    for k in range(2, n + 1):
        assert C[k] == B[k]
        assert tuple(sets[k]) in best[k]
        assert naive.set_cost(E, sets[k]) == C[k]


@given(small_tables(), st.data())
def test_pinned_brute_force_is_constrained_optimum(E, data):
    n = E.shape[0]
    pins = data.draw(st.sets(st.integers(0, n - 1), max_size=3))
    B = naive.brute_force(E, fixed=pins)
    _, best = naive.brute_force(E, return_sets=True)
    need = len({0, n - 1, *pins})
    for k in range(2, n + 1):
        with_pins = [s for s in best.get(k, [])]
        if k < need:
            assert np.isnan(B[k])
            continue
        # constrained optimum is at least the unconstrained one
        assert B[k] >= naive.brute_force(E)[k]
        if any(set(pins) <= set(s) for s in with_pins):
            assert B[k] == naive.brute_force(E)[k]


def test_saliency_raw_sums_to_one():
    E = np.random.default_rng(1).random((9, 9))
    _, sets = naive.salient_poses_dp(np.triu(E, 2))
    h = naive.saliency_raw(sets, range(2, 10), 9)
    assert h.sum() == pytest.approx(1.0)
    assert h[0] == h[-1] == pytest.approx(np.mean([1 / k for k in range(2, 10)]))


@given(small_tables(), st.data())
def test_pinned_dp_matches_pinned_brute_force(E, data):
    n = E.shape[0]
    pins = data.draw(st.sets(st.integers(0, n - 1), max_size=3))
    C, sets = naive.salient_poses_dp(E, fixed=pins)
    B, best = naive.brute_force(E, fixed=pins, return_sets=True)
    need = len({0, n - 1, *pins})
    for k in range(2, n + 1):
        if k < need:
            assert C[k] == math.inf and k not in sets
        else:
            assert C[k] == B[k]
            assert tuple(sets[k]) in best[k]
            assert set(pins) <= set(sets[k])
