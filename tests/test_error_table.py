"""keyposes.error_table against the plain-loop oracle (tests/naive.py) and metamorphic checks."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import keyposes
import naive
from strategies import (
    WEIGHTS,
    assert_table_close,
    assert_table_layout,
    curves,
    interp_atol,
    line_atol,
    position_curves,
    rotation_from_quaternion,
    sphere_parts,
)


def _table(curve, **kw):
    return keyposes.error_table(
        curve["positions"], curve["spheres"], weights=curve["weights"], **kw
    )


def _naive(curve, **kw):
    return naive.error_table(
        curve["positions"], curve["spheres"], weights=curve["weights"], **kw
    )


# ----------------------------------------------------------------------------------------------
# fast table == naive table
# ----------------------------------------------------------------------------------------------


@given(curves(max_spheres=0))
def test_interp_positions_match_naive(curve):
    E = _table(curve)
    assert_table_layout(E, curve["positions"].shape[0])
    assert_table_close(E, _naive(curve), interp_atol(curve))


@given(curves(max_spheres=2))
def test_interp_with_sphere_parts_matches_naive(curve):
    E = _table(curve)
    n = (curve["positions"] if curve["positions"] is not None else curve["spheres"][0]).shape[0]
    assert_table_layout(E, n)
    assert_table_close(E, _naive(curve), interp_atol(curve))


@given(curves(max_spheres=2, positions=False))
def test_interp_sphere_parts_only_matches_naive(curve):
    E = _table(curve)
    assert_table_layout(E, curve["spheres"][0].shape[0])
    assert_table_close(E, _naive(curve), interp_atol(curve))


@given(position_curves(), st.sampled_from([0.0, 0.0, 1.0, 0.01, 10.0]))
def test_line_error_matches_naive(X, time_weight):
    E = keyposes.error_table(X, error="line", time_weight=time_weight)
    assert_table_layout(E, X.shape[0])
    ref = naive.error_table(X, error="line", time_weight=time_weight)
    assert_table_close(E, ref, line_atol(X, time_weight))


@given(position_curves(), WEIGHTS)
def test_line_error_weight_scales_it(X, w):
    E = keyposes.error_table(X, weights=[w], error="line")
    ref = naive.error_table(X, weights=[w], error="line")
    assert_table_close(E, ref, w * line_atol(X))


def test_line_error_exact_duplicate_endpoints_use_distance_to_point():
    # X_0 == X_4 (bitwise) far from the origin, with a strong linear trend in between: the line
    # through equal points is undefined, the contract says distance to the point. A linear trend
    # in f must not be removed for line error (it is not invariant under it).
    base = np.array([1e4, -2e4, 3e4])
    X = np.array([base, base + [1, 2, 2], base + [4, 4, 2], base + [0, 3, 4], base])
    E = keyposes.error_table(X, error="line")
    assert E[0, 4] == pytest.approx(6.0, rel=1e-12)  # |(4, 4, 2)| = 6
    assert_table_close(E, naive.error_table(X, error="line"), line_atol(X))
    # an exactly straight, non-uniform path has zero line error but non-zero interp error
    f = np.array([0.0, 0.1, 0.5, 0.55, 1.0])[:, None]
    Y = base + f * np.array([3.0, -1.0, 2.0]) * 100
    assert keyposes.error_table(Y, error="line")[0, 4] == pytest.approx(0.0, abs=1e-8)
    assert keyposes.error_table(Y)[0, 4] > 1.0


def test_all_frames_identical_gives_zero_table():
    X = np.tile([[1e4, -3.0, 7.5]], (9, 1))
    np.testing.assert_array_equal(keyposes.error_table(X), 0.0)
    np.testing.assert_array_equal(keyposes.error_table(X, error="line"), 0.0)


def test_two_frames_table_is_zero():
    X = np.array([[0.0, 1.0], [5.0, -2.0]])
    E = keyposes.error_table(X)
    assert_table_layout(E, 2)
    np.testing.assert_array_equal(E, 0.0)


def test_near_duplicate_frames_small_errors_are_accurate(rng):
    # a smooth curve with a 1e4 offset and a stretch of near-duplicate frames: the errors of
    # intervals inside the stretch are ~1e-7 and must not be swamped by Gram rounding.
    n, d = 30, 12
    X = np.cumsum(rng.normal(size=(n, d)), axis=0)
    X[10:20] = X[10] + 1e-7 * rng.normal(size=(10, d))
    X += 1e4
    curve = {"positions": X, "spheres": None, "weights": None}
    E = keyposes.error_table(X)
    ref = naive.error_table(X)
    assert_table_close(E, ref, interp_atol(curve))
    inner = ref[10:20, 10:20]
    assert inner.max() < 1e-5
    # the data themselves are only known to ~ulp(1e4) = 1.8e-12 per coordinate, which bounds
    # the oracle's own accuracy; a Gram value without direct recomputation is off by ~1e-7
    np.testing.assert_allclose(E[10:20, 10:20], inner, rtol=0, atol=5e-11)


def test_sphere_antipodal_endpoints_give_pi_r():
    r = 2.0
    U = r * np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
        ]
    )
    E = keyposes.error_table(None, [U])
    ref = naive.error_table(None, [U])
    assert E[0, 3] == pytest.approx(math.pi * r, rel=1e-12)
    assert E[1, 4] == pytest.approx(math.pi * r, rel=1e-12)
    assert_table_close(E, ref, 1e-12 * r)
    # combined with a position part, the sphere part contributes pi * r on every in-between frame
    X = np.zeros((5, 1))
    X[2, 0] = 1.0
    E2 = keyposes.error_table(X, [U], weights=[2.0, 0.5])
    assert E2[0, 3] == pytest.approx(math.hypot(2.0 * 1.0, 0.5 * math.pi * r), rel=1e-12)
    assert_table_close(E2, naive.error_table(X, [U], weights=[2.0, 0.5]), 1e-12 * r)


def test_sphere_full_sphere_random_directions_match_naive(rng):
    # directions all over the sphere (not only a cap): no exact antipodes with probability 1
    n = 25
    U = rng.normal(size=(n, 3))
    U *= 3.0 / np.linalg.norm(U, axis=1)[:, None]
    V = np.cumsum(rng.normal(scale=0.3, size=(n, 3)), axis=0) + [0.0, 0.0, 1.0]
    V *= 0.5 / np.linalg.norm(V, axis=1)[:, None]
    E = keyposes.error_table(None, [U, V], weights=[1.0, 2.0])
    ref = naive.error_table(None, [U, V], weights=[1.0, 2.0])
    assert_table_close(E, ref, 1e-8)


def test_sphere_great_circle_constant_speed_is_zero():
    th = np.linspace(0.0, 2.5, 11)
    U = 4.0 * np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    U = U @ rotation_from_quaternion([0.3, -0.2, 0.9, 0.1]).T
    np.testing.assert_allclose(keyposes.error_table(None, [U]), 0.0, atol=1e-11)


def test_integer_input_is_accepted_and_equals_float(rng):
    Xi = rng.integers(-5, 6, size=(15, 4))
    E = keyposes.error_table(Xi)
    assert E.dtype == np.float64
    np.testing.assert_allclose(E, keyposes.error_table(Xi.astype(np.float64)), rtol=0, atol=0)
    El = keyposes.error_table(Xi.astype(np.int32), error="line")
    assert El.dtype == np.float64
    Ui = np.array([[3, 0, 0], [0, 3, 0], [0, 0, 3], [0, 0, -3], [-3, 0, 0]])
    Es = keyposes.error_table(None, [Ui])
    np.testing.assert_allclose(Es, naive.error_table(None, [Ui]), atol=1e-12)


def test_default_weights_are_one(rng):
    X = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    U = rng.normal(size=(12, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    np.testing.assert_array_equal(
        keyposes.error_table(X, [U]), keyposes.error_table(X, [U], weights=[1.0, 1.0])
    )


def test_zero_weight_removes_a_part(rng):
    X = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    U = rng.normal(size=(12, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    E = keyposes.error_table(X, [U], weights=[1.0, 0.0])
    np.testing.assert_allclose(E, keyposes.error_table(X), rtol=1e-12, atol=1e-12)


def test_curve_like_object_is_accepted(rng):
    X = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    U = rng.normal(size=(12, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    curve = SimpleNamespace(positions=X, spheres=[U], weights=np.array([2.0, 0.5]))
    np.testing.assert_array_equal(
        keyposes.error_table(curve), keyposes.error_table(X, [U], weights=[2.0, 0.5])
    )
    only_spheres = SimpleNamespace(positions=None, spheres=[U, U[::-1]], weights=[1.0, 3.0])
    np.testing.assert_array_equal(
        keyposes.error_table(only_spheres),
        keyposes.error_table(None, [U, U[::-1]], weights=[1.0, 3.0]),
    )


def test_input_arrays_are_not_modified(rng):
    X = np.cumsum(rng.normal(size=(12, 3)), axis=0) + 1e4
    U = rng.normal(size=(12, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    X0, U0 = X.copy(), U.copy()
    keyposes.error_table(X, [U])
    keyposes.error_table(X, error="line", time_weight=1.0)
    np.testing.assert_array_equal(X, X0)
    np.testing.assert_array_equal(U, U0)


def test_non_contiguous_and_float32_input(rng):
    X = np.cumsum(rng.normal(size=(20, 6)), axis=0)
    E = keyposes.error_table(X)
    np.testing.assert_allclose(keyposes.error_table(np.asfortranarray(X)), E, rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(keyposes.error_table(X[:, ::2]),
                               keyposes.error_table(X[:, ::2].copy()), rtol=1e-12, atol=1e-12)
    X32 = X.astype(np.float32)
    ref = naive.error_table(X32.astype(np.float64))
    curve = {"positions": X32.astype(np.float64), "spheres": None, "weights": None}
    assert_table_close(keyposes.error_table(X32), ref, interp_atol(curve))


@pytest.mark.parametrize(
    "s", [1e-305, 1e-300, 1e-150, 1e-100, 1e-60, 1e60, 1e100, 1e150, 1e300, 1e305]
)
@pytest.mark.parametrize("error", ["interp", "line"])
def test_scale_extremes(rng, s, error):
    # E(s X) = s E(X) for any representable data scale: no squared intermediates that
    # underflow (|X| ~ 1e-100) or overflow (|X| ~ 1e100) in the kernels, and no sums in the
    # detrending that overflow (|X| ~ 1e305)
    X = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    E = keyposes.error_table(X, error=error)
    F = keyposes.error_table(s * X, error=error)
    assert np.all(np.isfinite(F))
    np.testing.assert_allclose(F / s, E, rtol=1e-9, atol=1e-12 * np.abs(E).max())


# ----------------------------------------------------------------------------------------------
# metamorphic properties
# ----------------------------------------------------------------------------------------------


@st.composite
def orthogonal(draw, d):
    A = draw(arrays(np.float64, (d, d), elements=st.floats(-1.0, 1.0)))
    A = A + 3.0 * np.eye(d)  # keep it well-conditioned
    Q, R = np.linalg.qr(A)
    return Q * np.sign(np.diag(R))


@given(position_curves(max_n=30, near_duplicates=False), st.data())
def test_rigid_motion_keeps_interp_table(X, data):
    d = X.shape[1]
    Q = data.draw(orthogonal(d))
    t = data.draw(arrays(np.float64, d, elements=st.floats(-1e3, 1e3)))
    Y = X @ Q.T + t
    E, F = keyposes.error_table(X), keyposes.error_table(Y)
    atol = max(
        interp_atol({"positions": X, "spheres": None, "weights": None}),
        interp_atol({"positions": Y, "spheres": None, "weights": None}),
    )
    assert_table_close(F, E, 4 * atol)


@given(position_curves(max_n=30, near_duplicates=False), st.data())
def test_rigid_motion_keeps_line_table(X, data):
    d = X.shape[1]
    Q = data.draw(orthogonal(d))
    t = data.draw(arrays(np.float64, d, elements=st.floats(-1e3, 1e3)))
    Y = X @ Q.T + t
    E, F = keyposes.error_table(X, error="line"), keyposes.error_table(Y, error="line")
    assert_table_close(F, E, 4 * np.maximum(line_atol(X), line_atol(Y)))


@given(st.integers(2, 25).flatmap(lambda n: st.tuples(sphere_parts(n), sphere_parts(n))),
       arrays(np.float64, 4, elements=st.floats(-1.0, 1.0)))
def test_rotation_keeps_sphere_table(parts, q):
    U, V = parts
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    R = rotation_from_quaternion(q)
    E = keyposes.error_table(None, [U, V])
    F = keyposes.error_table(None, [U @ R.T, V @ R.T])
    curve = {"positions": None, "spheres": [U, V], "weights": None}
    assert_table_close(F, E, 4 * interp_atol(curve))


@given(curves(max_n=30, max_spheres=1), st.sampled_from([1e-3, 0.5, 3.0, 1e3]))
def test_scaling_scales_interp_table(curve, s):
    scaled = {
        "positions": None if curve["positions"] is None else s * curve["positions"],
        "spheres": None if curve["spheres"] is None else [s * u for u in curve["spheres"]],
        "weights": curve["weights"],
    }
    E, F = _table(curve), _table(scaled)
    assert_table_close(F, s * E, s * 4 * interp_atol(curve))


@given(position_curves(max_n=30), st.sampled_from([1e-3, 0.5, 3.0, 1e3]))
def test_scaling_scales_line_table(X, s):
    E = keyposes.error_table(X, error="line")
    F = keyposes.error_table(s * X, error="line")
    assert_table_close(F, s * E, s * 4 * line_atol(X))


@given(curves(max_n=30, max_spheres=1))
def test_time_reversal_transposes_table(curve):
    rev = {
        "positions": None if curve["positions"] is None else curve["positions"][::-1],
        "spheres": None if curve["spheres"] is None else [u[::-1] for u in curve["spheres"]],
        "weights": curve["weights"],
    }
    E, F = _table(curve), _table(rev)
    # F[i, j] = E[N-1-j, N-1-i]
    assert_table_close(F, E[::-1, ::-1].T, 4 * interp_atol(curve))


@pytest.mark.parametrize("gap", [1e-2, 1e-3, 1e-4, 1e-8, 1e-10, 0.0])
def test_sphere_nearly_antipodal_endpoints(gap):
    # endpoints pi - gap apart: a well-defined (if sensitive) slerp for gap >= 1e-4, numerically
    # antipodal (error pi * r on every in-between frame) for gap <= 1e-8
    r = 1.5
    a = math.pi - gap
    U = r * np.array(
        [
            [1.0, 0.0, 0.0],
            [math.cos(a / 3), math.sin(a / 3), 0.0],
            [0.0, 0.0, 1.0],
            [math.cos(a), math.sin(a), 0.0],
        ]
    )
    E = keyposes.error_table(None, [U])
    ref = naive.error_table(None, [U])
    assert_table_close(E, ref, 1e-9 * r)
    if gap <= 1e-8:
        assert E[0, 3] == pytest.approx(math.pi * r, rel=1e-12)
    else:
        assert E[0, 3] == pytest.approx(r * math.pi / 2, rel=1e-6)  # frame 2 is off the arc


@pytest.mark.parametrize("error", ["interp", "line"])
def test_walker_sized_curve_matches_naive(rng, error):
    # D = 93 (31 joints x 3) in centimetres, far from the origin, with a still stretch
    n, d = 40, 93
    t = np.linspace(0, 2 * np.pi, n)[:, None]
    X = 30.0 * np.sin(t * rng.uniform(0.5, 2.0, d) + rng.uniform(0, 6, d)) + 1e4
    X += 150.0 * t  # walking forward
    X[15:25] = X[15] + 1e-6 * rng.normal(size=(10, d))
    E = keyposes.error_table(X, error=error)
    ref = naive.error_table(X, error=error)
    curve = {"positions": X, "spheres": None, "weights": None}
    assert_table_close(E, ref, interp_atol(curve) if error == "interp" else line_atol(X))


@pytest.mark.parametrize("n", [97, 150])
def test_multi_block_table_matches_direct(rng, n):
    # Longer than the kernel's row blocks (with a partial last block), so the vector-lane path
    # runs; a near-still stretch makes intervals whose residuals cancel in the Gram form.
    d = 7
    t = np.linspace(0, 3 * np.pi, n)[:, None]
    X = 20.0 * np.sin(t * rng.uniform(0.5, 2.0, d) + rng.uniform(0, 6, d)) + 1e4 + 40.0 * t
    X[40:60] = X[40] + 1e-7 * rng.normal(size=(20, d))
    E = keyposes.error_table(X)
    ref = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            s = ((np.arange(i + 1, j) - i) / (j - i))[:, None]
            r = X[i + 1 : j] - ((1 - s) * X[i] + s * X[j])
            ref[i, j] = np.sqrt((r * r).sum(axis=1).max())
    curve = {"positions": X, "spheres": None, "weights": None}
    assert_table_close(E, ref, interp_atol(curve))


# ----------------------------------------------------------------------------------------------
# extreme weights and radii: the table is right whenever its true values are finite floats
# ----------------------------------------------------------------------------------------------


def _wiggle(n=20):
    t = np.linspace(0, 4 * np.pi, n)
    return np.column_stack([t, np.sin(t), 0.3 * np.cos(3 * t)])


def _sphere_path(n=20):
    # an uneven path on the unit sphere (not a uniform arc, so intervals have errors)
    t = np.linspace(0, 2.0, n)
    V = np.column_stack([np.cos(t), np.sin(t) * np.cos(0.7 * t**2), np.sin(t) * np.sin(t**2)])
    return V / np.linalg.norm(V, axis=1)[:, None]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("w", [1e-300, 1e-170, 1e-100, 1e100, 1e160, 1e300])
def test_position_weight_extremes(w):
    # w^2 under- or overflows; the table does not (it is w times the unit-weight table)
    X = _wiggle()
    E = keyposes.error_table(X)
    F = keyposes.error_table(X, weights=[w])
    np.testing.assert_allclose(F / w, E, rtol=1e-12, atol=1e-15 * E.max())


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("r", [1e-300, 1e-200, 1e-160, 1e155, 1e160, 1e200, 1e300])
def test_sphere_radius_extremes(r):
    # norms of rows of 1e200 or 1e-200 must not square into inf or 0
    U = _sphere_path()
    E = keyposes.error_table(None, [U])
    assert E.max() > 0.1
    F = keyposes.error_table(None, [r * U])
    np.testing.assert_allclose(F / r, E, rtol=1e-12, atol=1e-15 * E.max())
    G = keyposes.error_table(_wiggle(), [r * U], weights=[0.0, 1.0])
    np.testing.assert_allclose(G / r, E, rtol=1e-12, atol=1e-15 * E.max())


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("r", [1e-200, 1e160, 1e300])
def test_sphere_radius_extremes_banded(r):
    # PreparedCurve.band_table shares the parts (and their scale) with error_table
    U = _sphere_path(30)
    E = keyposes.error_table(None, [r * U])
    sel = keyposes.banded(None, [r * U], band=8, uncertified=True)
    ref = keyposes.banded(None, [U], band=8, uncertified=True)
    ks = sel.ks
    assert ks.size and np.array_equal(ks, ref.ks)
    np.testing.assert_allclose(sel.errors[ks] / r, ref.errors[ks], rtol=1e-12)
    for k in ks[:3]:
        f = sel.keyframes(k)
        assert max(E[a, b] for a, b in zip(f[:-1], f[1:], strict=True)) == sel.error(k)


@pytest.mark.filterwarnings("error")
def test_weights_and_scales_combined():
    # the parts' scales differ by 2^1000; each contributes where it dominates
    X, U = _wiggle(), _sphere_path()
    E = keyposes.error_table(X)
    F = keyposes.error_table(X * 1e-200, [U], weights=[1e200, 1e-300])
    np.testing.assert_allclose(F, E, rtol=1e-12, atol=1e-15 * E.max())
    S = keyposes.error_table(None, [U])
    G = keyposes.error_table(X * 1e200, [U * 1e-100], weights=[1e-300, 1e200])
    H = np.sqrt((E * 1e-100) ** 2 + (S * 1e100) ** 2)
    np.testing.assert_allclose(G, H, rtol=1e-12, atol=1e-15 * H.max())


@pytest.mark.filterwarnings("error")
def test_huge_weighted_extent_with_finite_errors():
    # weight * extent is ~1e310 (not a float), but the curve is nearly straight: its errors
    # (~1e300) are finite and must come out right (to the table's accuracy, ~1e-9 of the
    # data's extent, here 1e-19 of it)
    t = np.linspace(0, 4 * np.pi, 30)
    Y = np.column_stack([t * 1e300, 1e290 * np.sin(t)])
    ref = naive.error_table(np.column_stack([t * 1e10, np.sin(t)]), None)
    assert 0.5 < ref.max() < 10.0
    F = keyposes.error_table(Y, weights=[1e10])
    np.testing.assert_allclose(F / 1e300, ref, rtol=0, atol=1e-7 * ref.max())


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("scale", "w"), [(1e305, [1e160]), (1e300, [1e10]), (1.0, [1e308])])
def test_table_overflow_is_a_clear_error(scale, w):
    with pytest.raises(ValueError, match="overflows float64.*weights"):
        keyposes.error_table(_wiggle() * scale, weights=w)
    with pytest.raises(ValueError, match="overflows float64"):
        keyposes.error_table(None, [_sphere_path() * 1e300], weights=[1e10])


def test_positions_without_columns_next_to_spheres_say_use_none():
    U = np.tile([1.0, 0.0, 0.0], (10, 1))
    with pytest.raises(ValueError, match="pass positions=None"):
        keyposes.error_table(np.zeros((10, 0)), spheres=[U])
    assert keyposes.error_table(None, spheres=[U]).shape == (10, 10)
