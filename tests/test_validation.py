"""Bad input raises ValueError/TypeError naming the parameter, never a crash in a kernel.

Value problems (NaN/inf, shape, size, range) are ValueError; wrong kinds of data (bool, complex,
object, string arrays; not a Selections) are TypeError.
"""

import numpy as np
import pytest

import keyposes

N = 8


def _curve(n=N, d=3):
    rng = np.random.default_rng(3)
    X = np.cumsum(rng.normal(size=(n, d)), axis=0)
    U = rng.normal(size=(n, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    return X, U


@pytest.fixture
def sel():
    X, _ = _curve()
    return keyposes.salient_poses(keyposes.error_table(X))


# ----------------------------------------------------------------------------------------------
# error_table
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_positions_not_finite(bad):
    X, U = _curve()
    X[3, 1] = bad
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X)
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X, error="line")
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X, [U])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_spheres_not_finite(bad):
    X, U = _curve()
    U[2, 0] = bad
    with pytest.raises(ValueError, match="spheres"):
        keyposes.error_table(X, [U])
    with pytest.raises(ValueError, match="spheres"):
        keyposes.error_table(None, [U])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_weights_not_finite(bad):
    X, U = _curve()
    with pytest.raises(ValueError, match="weights"):
        keyposes.error_table(X, [U], weights=[1.0, bad])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_time_weight_not_finite(bad):
    X, _ = _curve()
    with pytest.raises(ValueError, match="time_weight"):
        keyposes.error_table(X, error="line", time_weight=bad)


@pytest.mark.parametrize(
    "shape", [(), (2, N, 3), (N, 3, 1)], ids=["0-d", "3-d", "3-d-trailing"]
)
def test_positions_wrong_ndim(shape):
    X = np.ones(shape)
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X)


@pytest.mark.parametrize("shape", [(N, 2), (N, 4), (N,), (N, 3, 1), (3, N)])
def test_spheres_wrong_shape(shape):
    X, _ = _curve()
    U = np.ones(shape)
    with pytest.raises(ValueError, match="spheres"):
        keyposes.error_table(X, [U])


def test_spheres_frame_count_differs_from_positions():
    X, U = _curve()
    with pytest.raises(ValueError, match="spheres|frames"):
        keyposes.error_table(X, [U[:-1]])
    with pytest.raises(ValueError, match="spheres|frames"):
        keyposes.error_table(None, [U, U[:-2]])


@pytest.mark.parametrize("n", [0, 1])
def test_fewer_than_two_frames(n):
    # DEVELOPING.md: the message names the parameter (positions / spheres), not just "curve"
    X, U = _curve()
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X[:n])
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(X[:n], error="line")
    with pytest.raises(ValueError, match="spheres"):
        keyposes.error_table(None, [U[:n]])


def test_empty_arrays():
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(np.empty((N, 0)))
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table(np.empty((0, 0)))
    with pytest.raises(ValueError, match="positions"):
        keyposes.error_table([])
    with pytest.raises(ValueError, match="spheres|positions|part"):
        keyposes.error_table(None, [])


def test_no_parts_at_all():
    with pytest.raises((ValueError, TypeError), match="positions|spheres|part"):
        keyposes.error_table(None)


@pytest.mark.parametrize(
    "make",
    [
        lambda X: X > 0,
        lambda X: X.astype(np.complex128),
        lambda X: X.astype(object),
        lambda X: X.astype(str),
    ],
    ids=["bool", "complex", "object", "str"],
)
def test_positions_bad_dtype(make):
    X, U = _curve()
    with pytest.raises(TypeError, match="positions"):
        keyposes.error_table(make(X))
    with pytest.raises(TypeError, match="positions"):
        keyposes.error_table(make(X), error="line")


@pytest.mark.parametrize(
    "make",
    [lambda U: U > 0, lambda U: U.astype(np.complex128), lambda U: U.astype(object)],
    ids=["bool", "complex", "object"],
)
def test_spheres_bad_dtype(make):
    X, U = _curve()
    with pytest.raises(TypeError, match="spheres"):
        keyposes.error_table(X, [make(U)])


def test_weights_bad_dtype():
    X, U = _curve()
    with pytest.raises(TypeError, match="weights"):
        keyposes.error_table(X, [U], weights=np.array([1.0, 1.0j]))
    with pytest.raises(TypeError, match="weights"):
        keyposes.error_table(X, [U], weights=np.array([True, False]))


def test_sphere_radius_zero():
    X, _ = _curve()
    with pytest.raises(ValueError, match="spheres|radius"):
        keyposes.error_table(X, [np.zeros((N, 3))])
    with pytest.raises(ValueError, match="spheres|radius"):
        keyposes.error_table(None, [np.zeros((N, 3))])


def test_sphere_one_row_zero():
    X, U = _curve()
    U[4] = 0.0
    with pytest.raises(ValueError, match="spheres|radius"):
        keyposes.error_table(X, [U])


@pytest.mark.parametrize("rel", [2e-4, 1e-3, 0.5])
def test_sphere_radius_varies_too_much(rel):
    X, U = _curve()
    U = 2.0 * U
    U[5] *= 1.0 + rel
    with pytest.raises(ValueError, match="spheres|radius"):
        keyposes.error_table(X, [U])
    U2 = 2.0 * _curve()[1]
    U2[1] *= 1.0 - rel
    with pytest.raises(ValueError, match="spheres|radius"):
        keyposes.error_table(None, [U2])


def test_sphere_radius_within_tolerance_is_accepted():
    X, U = _curve()
    U = 3.0 * U
    U[5] *= 1.0 + 2e-5
    E = keyposes.error_table(X, [U])
    assert np.all(np.isfinite(E))


def test_negative_weights():
    X, U = _curve()
    with pytest.raises(ValueError, match="weights"):
        keyposes.error_table(X, [U], weights=[1.0, -0.5])
    with pytest.raises(ValueError, match="weights"):
        keyposes.error_table(X, weights=[-1.0])


@pytest.mark.parametrize("weights", [[1.0], [1.0, 1.0, 1.0], []])
def test_wrong_number_of_weights(weights):
    X, U = _curve()
    with pytest.raises(ValueError, match="weights"):
        keyposes.error_table(X, [U], weights=weights)


def test_unknown_error_kind():
    X, _ = _curve()
    with pytest.raises(ValueError, match="error"):
        keyposes.error_table(X, error="lerp")


def test_line_error_takes_positions_only():
    X, U = _curve()
    with pytest.raises(ValueError, match="line|spheres"):
        keyposes.error_table(X, [U], error="line")
    with pytest.raises(ValueError, match="line|positions"):
        keyposes.error_table(None, [U], error="line")


def test_integer_input_is_accepted():
    X = np.arange(30).reshape(10, 3) ** 2
    E = keyposes.error_table(X)
    assert E.dtype == np.float64
    np.testing.assert_array_equal(E, keyposes.error_table(X.astype(float)))
    np.testing.assert_array_equal(
        keyposes.error_table(X.tolist()), keyposes.error_table(X.astype(float))
    )


# ----------------------------------------------------------------------------------------------
# salient_poses
# ----------------------------------------------------------------------------------------------

E_WORD = r"(?i)\bE\b|table"


def _E(n=N):
    X, _ = _curve(n)
    return keyposes.error_table(X)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_table_not_finite(bad):
    E = _E()
    E[1, 5] = bad
    with pytest.raises(ValueError, match=E_WORD):
        keyposes.salient_poses(E)


@pytest.mark.parametrize("shape", [(N, N + 1), (N,), (N, N, 1), ()])
def test_table_wrong_shape(shape):
    with pytest.raises(ValueError, match=E_WORD):
        keyposes.salient_poses(np.zeros(shape))


@pytest.mark.parametrize("n", [0, 1])
def test_table_too_small(n):
    with pytest.raises(ValueError, match=E_WORD):
        keyposes.salient_poses(np.zeros((n, n)))


@pytest.mark.parametrize(
    "make",
    [lambda E: E > 0, lambda E: E.astype(np.complex128), lambda E: E.astype(object)],
    ids=["bool", "complex", "object"],
)
def test_table_bad_dtype(make):
    with pytest.raises(TypeError, match=E_WORD):
        keyposes.salient_poses(make(_E()))


@pytest.mark.parametrize("k_max", [-1, 0, 1, N + 1, 10 * N])
def test_k_max_out_of_range(k_max):
    with pytest.raises(ValueError, match="k_max"):
        keyposes.salient_poses(_E(), k_max=k_max)


def test_k_max_not_an_integer():
    with pytest.raises((TypeError, ValueError), match="k_max"):
        keyposes.salient_poses(_E(), k_max=3.5)


@pytest.mark.parametrize("k", [-1, 0, 1, N + 1, 100])
def test_k_out_of_range(sel, k):
    with pytest.raises(ValueError, match="k"):
        sel.keyframes(k)
    with pytest.raises(ValueError, match="k"):
        sel.error(k)


def test_k_beyond_k_max():
    sel = keyposes.salient_poses(_E(), k_max=4)
    with pytest.raises(ValueError, match="k"):
        sel.keyframes(5)
    with pytest.raises(ValueError, match="k"):
        sel.error(5)
    assert np.all(np.isnan(sel.errors[:2]))
    assert sel.errors.shape == (5,)


def test_k_not_an_integer(sel):
    with pytest.raises((TypeError, ValueError), match="k"):
        sel.keyframes(2.5)


def test_k_numpy_integer_is_accepted(sel):
    assert sel.keyframes(np.int64(3)).tolist() == sel.keyframes(3).tolist()
    assert sel.error(np.int32(3)) == sel.error(3)


@pytest.mark.parametrize("fixed", [[N], [-1], [2, 100], [N + 3]])
def test_fixed_out_of_range(fixed):
    with pytest.raises(ValueError, match="fixed"):
        keyposes.salient_poses(_E(), fixed=fixed)


@pytest.mark.parametrize("fixed", [[3, 3], [2, 5, 2], [0, 0]])
def test_fixed_repeated(fixed):
    with pytest.raises(ValueError, match="fixed"):
        keyposes.salient_poses(_E(), fixed=fixed)


def test_fixed_not_integers():
    with pytest.raises((TypeError, ValueError), match="fixed"):
        keyposes.salient_poses(_E(), fixed=[2.5])
    with pytest.raises((TypeError, ValueError), match="fixed"):
        keyposes.salient_poses(_E(), fixed=[np.nan])


def test_k_below_number_of_pins():
    sel = keyposes.salient_poses(_E(), fixed=[2, 4, 6])
    with pytest.raises(ValueError, match="k"):
        sel.keyframes(4)  # 0, 2, 4, 6, N-1 are five frames
    assert sel.keyframes(5).tolist() == [0, 2, 4, 6, N - 1]


def test_integer_table_is_accepted():
    E = np.triu(np.arange(N * N).reshape(N, N), 2)
    sel = keyposes.salient_poses(E)
    assert sel.error(2) == float(E[0, N - 1])


# ----------------------------------------------------------------------------------------------
# saliency_diagram / analyze
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("sigma", [-1.0, -1e-9, np.nan, np.inf])
def test_sigma_bad(sel, sigma):
    with pytest.raises(ValueError, match="sigma"):
        keyposes.saliency_diagram(sel, sigma=sigma)


@pytest.mark.parametrize("k_range", [[1, 2, 3], [2, N + 1], [0], []])
def test_k_range_bad(sel, k_range):
    with pytest.raises(ValueError, match="k_range"):
        keyposes.saliency_diagram(sel, k_range=k_range)


def test_k_range_beyond_k_max():
    sel = keyposes.salient_poses(_E(), k_max=4)
    with pytest.raises(ValueError, match="k_range"):
        keyposes.saliency_diagram(sel, k_range=range(2, 6))


def test_diagram_needs_selections():
    with pytest.raises(TypeError, match="selections|Selections"):
        keyposes.saliency_diagram(_E())


def test_analyze_validates():
    X, _ = _curve()
    with pytest.raises(ValueError, match="sigma"):
        keyposes.analyze(X, sigma=-1.0)
    with pytest.raises(ValueError, match="k_max"):
        keyposes.analyze(X, k_max=1)
    with pytest.raises(ValueError, match="fixed"):
        keyposes.analyze(X, fixed=[N])
    X[0, 0] = np.nan
    with pytest.raises(ValueError, match="positions"):
        keyposes.analyze(X)


def test_keyposes_arguments(sel):
    diag = keyposes.saliency_diagram(sel)
    with pytest.raises(ValueError, match=r"\bn\b"):
        diag.keyposes(-1)
    with pytest.raises((TypeError, ValueError), match=r"\bn\b"):
        diag.keyposes(2.5)
    with pytest.raises(ValueError, match="by"):
        diag.keyposes(by="width")


@pytest.mark.parametrize("r", [1e-300, 1e-200, 1e-160])
def test_tiny_sphere_radius_is_accepted(r):
    # was refused as "radius 0" (1e-200) or "varies by 0.00025" (1e-160): squares underflowed
    _, U = _curve()
    E = keyposes.error_table(None, [U])
    F = keyposes.error_table(None, [r * U])
    np.testing.assert_allclose(F / r, E, rtol=1e-12, atol=1e-15 * E.max())


def test_sphere_radius_messages_name_the_reason():
    _, U = _curve()
    U[4] = 0.0
    with pytest.raises(ValueError, match=r"spheres\[0\].*zero row \(radius 0\) at frame 4"):
        keyposes.error_table(None, [U])
    _, U = _curve()
    U[5] *= 1.5
    with pytest.raises(ValueError, match=r"spheres\[0\].*from 1 to 1\.5.*variation of 0\.4"):
        keyposes.error_table(None, [1e-200 * U * 1e200])
    with pytest.raises(ValueError, match=r"spheres\[0\].*from 1e-200 to 1\.5e-200"):
        keyposes.error_table(None, [1e-200 * U])


@pytest.mark.parametrize(("value", "kind"), [("abc", "str"), (None, "NoneType"),
                                             ([1.0], "list"), (True, "bool")])
def test_time_weight_wrong_kind(value, kind):
    X, _ = _curve()
    with pytest.raises(TypeError, match=f"time_weight must be a real number, got {kind}"):
        keyposes.error_table(X, error="line", time_weight=value)


def test_time_weight_numpy_scalar_is_accepted():
    X, _ = _curve()
    E = keyposes.error_table(X, error="line", time_weight=np.float32(0.5))
    np.testing.assert_array_equal(E, keyposes.error_table(X, error="line", time_weight=0.5))
    np.testing.assert_array_equal(
        E, keyposes.error_table(X, error="line", time_weight=np.array(0.5)))


@pytest.mark.parametrize("tw", [1e300, 1e-300])
def test_time_weight_extremes(tw):
    # the time coordinate dominates (1e300) or vanishes (1e-300); no overflow on the way
    X, _ = _curve()
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow is harmless
        E = keyposes.error_table(X, error="line", time_weight=tw)
    assert np.isfinite(E).all()
    if tw < 1:
        np.testing.assert_allclose(E, keyposes.error_table(X, error="line"), rtol=1e-12)


@pytest.mark.parametrize(
    ("fixed", "shown"),
    [([1e20], r"1e\+20"), (np.array([2**63], dtype=np.uint64), "9223372036854775808"),
     (np.array([2**64 - 1], dtype=np.uint64), "18446744073709551615"), ([-3.0], "-3.0")],
)
def test_fixed_out_of_range_shows_the_real_value(fixed, shown):
    # a cast to int64 first would wrap 1e20 or 2**63 to -9223372036854775808
    with pytest.raises(ValueError, match=rf"fixed must lie in 0\.\.{N - 1} .*got {shown}$"):
        keyposes.salient_poses(_E(), fixed=fixed)


def test_fixed_as_a_set_is_sorted():
    # pins have no order: a set is accepted, the same as its sorted list
    E = _E()
    sel = keyposes.salient_poses(E, fixed={5, 2})
    assert sel.fixed.tolist() == [2, 5]
    np.testing.assert_array_equal(sel.errors, keyposes.salient_poses(E, fixed=[2, 5]).errors)
    assert keyposes.salient_poses(E, fixed=frozenset()).fixed.size == 0


@pytest.mark.parametrize(("fixed", "match"), [
    ({"a": 1}, "got dict"), ([1, None], "got dtype object"), ({1, "a"}, "fixed"),
    (3, r"for one frame write \[3\]"), ([True, False], "got a bool"), ([np.inf], "inf"),
])
def test_fixed_wrong_kind_names_fixed(fixed, match):
    with pytest.raises((TypeError, ValueError), match=match):
        keyposes.salient_poses(_E(), fixed=fixed)
