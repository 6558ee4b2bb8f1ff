"""error="cubic"'s inclusion bound (docs/definitions.md, Exactness notes): for i <= a < b <= j,
E[a, b] <= kappa_m E[i, j], m = b - a, with kappa_m = max_f (sum_g |R_fg| + |u_f| + |v_f|),
R = I - P the least-squares residual map of span m (P the projection onto the two slope
directions at its in-between frames), u = R (1 - s), v = R s (u alone when b = j, v alone when
a = i). The factors are computed here from their definition (numpy's pinv), independently of
keyposes; the factor 2 of interpolation error fails, and kappa_m is reached."""

import numpy as np
import pytest
from hypothesis import given
from scipy.optimize import linprog

import keyposes
import naive
from strategies import interp_atol, position_curves


def residual_map(m):
    """(s, R): the in-between times s = g / m and the least-squares residual map R (m - 1,
    m - 1) of span m: R y = y minus its projection onto s (1 - s) and s (1 - s) (2 s - 1)."""
    s = np.arange(1, m) / m
    p1 = s * (1.0 - s)
    A = np.column_stack([p1, p1 * (2.0 * s - 1.0)])
    return s, np.eye(m - 1) - A @ np.linalg.pinv(A)


def kappa(m, left=True, right=True):
    """The proven factor of span m; ``left`` / ``right``: the sub-interval's start / end lies
    strictly inside the interval (so the interval's fit misses the data there)."""
    s, R = residual_map(m)
    k = np.abs(R).sum(axis=1)
    if left:
        k = k + np.abs(R @ (1.0 - s))
    if right:
        k = k + np.abs(R @ s)
    return float(k.max())


def fit_residuals(n, a, b):
    """(b - a - 1, n + 1): the data at frames 0..n -> the residuals of the cubic fit of (a, b)
    at its in-between frames (z_f = x_f - (1 - s) x_a - s x_b, then R)."""
    s, R = residual_map(b - a)
    Z = np.zeros((b - a - 1, n + 1))
    for q in range(b - a - 1):
        Z[q, a + 1 + q] = 1.0
        Z[q, a] -= 1.0 - s[q]
        Z[q, b] -= s[q]
    return R @ Z


def worst_case(n, a, b, f):
    """1-D data on frames 0..n with the largest residual of (a, b) at frame a + 1 + f while
    every residual of (0, n) stays within 1: a linear programme."""
    big = fit_residuals(n, 0, n)
    res = linprog(-fit_residuals(n, a, b)[f], A_ub=np.vstack([big, -big]),
                  b_ub=np.ones(2 * (n - 1)), bounds=[(None, None)] * (n + 1), method="highs")
    assert res.status == 0
    return res.x


def test_the_factors_grow_with_the_span_and_stay_below_the_documented_values():
    spans = np.arange(4, 161)
    two = np.array([kappa(m) for m in spans])
    one = np.array([kappa(m, left=False) for m in spans])
    assert np.allclose([two[0], two[4]], [24 / 17, 2.1337792642140467])  # spans 4 and 8
    assert np.all(np.diff(two[12:]) > 0) and np.all(np.diff(one) > 0)
    assert two.max() < 2.6325 and one.max() < 2.5512 and two.max() > 2.6
    assert kappa(60, left=False) == pytest.approx(kappa(60, right=False), rel=1e-12)


@pytest.mark.parametrize(("n", "a", "b", "f"), [(13, 4, 12, 0), (22, 7, 20, 0)])
def test_the_factor_two_fails_and_kappa_is_reached(n, a, b, f):
    x = worst_case(n, a, b, f)
    for E in (naive.cubic_table(x), keyposes.error_table(x, error="cubic")):
        ratio = E[a, b] / E[0, n]
        assert ratio > 2.1
        assert ratio == pytest.approx(kappa(b - a), rel=1e-6)


def _check_inclusion(E, atol):
    n = E.shape[0]
    factors = {}
    for i in range(n):
        for j in range(i + 5, n):
            for a in range(i, j - 3):
                for b in range(a + 4, j + 1):
                    if (a, b) == (i, j):
                        continue
                    key = (b - a, a > i, b < j)
                    if key not in factors:
                        factors[key] = kappa(*key)
                    assert E[a, b] <= factors[key] * E[i, j] * (1 + 1e-7) + atol


def test_the_worst_case_inside_a_longer_vector_take_keeps_the_bound(rng):
    x = worst_case(13, 4, 12, 0)
    X = np.zeros((24, 3))
    X[5:19, 0] = x
    X += 1e-3 * rng.normal(size=X.shape)
    X[:, 1] += 0.05 * np.sin(np.arange(24) / 3.0)
    E = keyposes.error_table(X, error="cubic")
    assert E[9, 17] / E[5, 18] > 2.0  # the factor 2 still fails with noise beside it
    _check_inclusion(E, 1e-12)


@given(position_curves(min_n=6, max_n=16, max_d=3))
def test_every_sub_interval_keeps_the_proven_factor(X):
    _check_inclusion(keyposes.error_table(X, error="cubic"),
                     interp_atol({"positions": X, "spheres": [], "weights": None}))
