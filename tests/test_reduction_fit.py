"""fit_keys against a slow reference: the dense least-squares problem solved by numpy.lstsq.

The reference builds the whole design matrix (one row per sample between keys, one column per
free slope) from the textbook Hermite basis and knows nothing of keyposes.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import keyposes
from keyposes.reduction import fit_keys


def hermite(s):
    return 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2


def reference_design(n, keys, broken):
    """Rows: samples strictly between keys; columns: slopes (K, or 2 per segment)."""
    rows, cols, base = [], [], []
    n_cols = 2 * (len(keys) - 1) if broken else len(keys)
    for s_i, (a, b) in enumerate(zip(keys[:-1], keys[1:], strict=True)):
        h = b - a
        for f in range(a + 1, b):
            h00, h10, h01, h11 = hermite((f - a) / h)
            row = np.zeros(n_cols)
            if broken:
                row[2 * s_i], row[2 * s_i + 1] = h * h10, h * h11
            else:
                row[s_i], row[s_i + 1] = h * h10, h * h11
            rows.append(row)
            cols.append(f)
            base.append((a, b, h00, h01))
    return np.array(rows).reshape(-1, n_cols), np.array(cols, dtype=int), base


def reference_residual(y, keys, broken, slopes):
    """Sum of squared misfits of the samples between keys for the given slope vector(s)."""
    M, f, base = reference_design(y.shape[0], keys, broken)
    target = np.array([y[fi] - h00 * y[a] - h01 * y[b]
                       for fi, (a, b, h00, h01) in zip(f, base, strict=True)]).reshape(-1,
                                                                                        y.shape[1])
    return ((M @ slopes - target) ** 2).sum(axis=0), M, target


def slope_vector(curves, broken):
    if broken:
        out = np.empty((2 * (curves.n_keys - 1), curves.n_channels))
        out[0::2] = curves.out_slopes[:-1]
        out[1::2] = curves.in_slopes[1:]
        return out
    return curves.out_slopes


@st.composite
def fit_problems(draw):
    n = draw(st.integers(2, 40))
    c = draw(st.integers(1, 3))
    y = draw(st.lists(st.floats(-100, 100, allow_nan=False), min_size=n * c, max_size=n * c))
    y = np.array(y).reshape(n, c)
    inner = draw(st.sets(st.integers(1, max(1, n - 2)), max_size=n)) if n > 2 else set()
    keys = np.array(sorted({0, n - 1} | inner), dtype=int)
    return y, keys


@pytest.mark.parametrize("tangents", ["continuous", "broken"])
@given(problem=fit_problems())
def test_fit_is_the_least_squares_optimum(problem, tangents):
    y, keys = problem
    broken = tangents == "broken"
    curves = fit_keys(y, keys, tangents=tangents)
    ours, M, target = reference_residual(y, keys, broken, slope_vector(curves, broken))
    if M.shape[0] == 0:
        return
    best = np.linalg.lstsq(M, target, rcond=None)[0]
    theirs = ((M @ best - target) ** 2).sum(axis=0)
    scale = (target**2).sum(axis=0) + 1.0
    assert np.all(ours <= theirs + 1e-9 * scale)
    # Where the problem determines the slopes (full column rank), they are the same slopes.
    if np.linalg.matrix_rank(M) == M.shape[1]:
        np.testing.assert_allclose(slope_vector(curves, broken), best, rtol=1e-7,
                                   atol=1e-7 * (1 + np.abs(best).max()))


@pytest.mark.parametrize("tangents", ["continuous", "broken"])
@given(problem=fit_problems())
def test_curves_pass_through_the_keys_exactly(problem, tangents):
    y, keys = problem
    curves = fit_keys(y, keys, tangents=tangents)
    assert np.array_equal(curves.evaluate(keys), y[keys])
    assert np.array_equal(curves.values, y[keys])
    if tangents == "continuous":
        assert np.array_equal(curves.in_slopes, curves.out_slopes)


def random_piecewise_cubic(rng, n, keys, c, continuous):
    """Samples of a piecewise cubic Hermite curve with knots at keys (C1 when continuous)."""
    k = len(keys)
    vals = rng.normal(0, 10, (k, c))
    m_out = rng.normal(0, 3, (k, c))
    m_in = m_out.copy() if continuous else rng.normal(0, 3, (k, c))
    y = np.empty((n, c))
    for i, (a, b) in enumerate(zip(keys[:-1], keys[1:], strict=True)):
        h = b - a
        for f in range(a, b + 1):
            h00, h10, h01, h11 = hermite((f - a) / h)
            y[f] = h00 * vals[i] + h * h10 * m_out[i] + h01 * vals[i + 1] + h * h11 * m_in[i + 1]
    return y, m_in, m_out


@pytest.mark.parametrize("tangents", ["continuous", "broken"])
def test_piecewise_cubic_data_is_reproduced_exactly(rng, tangents):
    n = 120
    keys = np.array([0, 7, 19, 20, 45, 47, 80, 119])  # gaps of 0, 1 and many samples
    y, m_in, m_out = random_piecewise_cubic(rng, n, keys, 4, tangents == "continuous")
    curves = fit_keys(y, keys, tangents=tangents)
    np.testing.assert_allclose(curves.evaluate(np.arange(n)), y, rtol=0, atol=1e-9)
    # Out-slopes of segments with >= 2 samples (and, continuous, every slope here) come back.
    ok = [0, 1, 3, 5, 6]
    np.testing.assert_allclose(curves.out_slopes[ok], m_out[ok], atol=1e-8)
    # Fractional times evaluate the same cubic.
    t = np.array([0.5, 30.25, 118.9])
    assert curves.evaluate(t).shape == (3, 4)


def test_constant_and_linear_channels(rng):
    n = 50
    f = np.arange(n, dtype=float)
    y = np.column_stack([np.full(n, 3.7), 2.5 * f - 1.0, rng.normal(size=n)])
    for tangents in ("continuous", "broken"):
        curves = fit_keys(y, [0, 10, 11, 30, 49], tangents=tangents)
        rec = curves.evaluate(f)
        assert np.array_equal(rec[:, 0], y[:, 0])  # bit for bit: a still channel stays still
        assert np.array_equal(curves.out_slopes[:, 0], np.zeros(5))
        np.testing.assert_allclose(rec[:, 1], y[:, 1], atol=1e-12)
        np.testing.assert_allclose(curves.out_slopes[:, 1], 2.5, atol=1e-12)


def test_every_frame_a_key_uses_central_differences():
    y = np.arange(6.0)[:, None] ** 2
    curves = fit_keys(y, np.arange(6))
    assert np.array_equal(curves.evaluate(np.arange(6)), y)
    np.testing.assert_allclose(curves.out_slopes[:, 0], [1, 2, 4, 6, 8, 9])


def test_one_sample_chains_are_matched_exactly():
    y = np.array([0.0, 5.0, -1.0, 4.0, 2.0, 7.0, 0.0])[:, None]
    for tangents in ("continuous", "broken"):
        curves = fit_keys(y, [0, 2, 4, 6], tangents=tangents)
        np.testing.assert_allclose(curves.evaluate(np.arange(7)), y, atol=1e-12)


def test_vectorised_over_channels_equals_one_by_one(rng):
    y = rng.normal(size=(200, 7)).cumsum(axis=0)
    keys = np.sort(rng.choice(np.arange(1, 199), 20, replace=False))
    keys = np.concatenate([[0], keys, [199]])
    for tangents in ("continuous", "broken"):
        whole = fit_keys(y, keys, tangents=tangents)
        for c in range(7):
            one = fit_keys(y[:, c], keys, tangents=tangents)
            np.testing.assert_allclose(one.out_slopes[:, 0], whole.out_slopes[:, c],
                                       rtol=1e-12, atol=1e-12)


def test_keys_not_spanning_the_rows_and_first_frame(rng):
    y = rng.normal(size=(30, 2))
    curves = fit_keys(y, [5, 12, 20], first_frame=100)
    assert curves.frames.tolist() == [105.0, 112.0, 120.0]
    assert np.array_equal(curves.evaluate([105, 112, 120]), y[[5, 12, 20]])
    with pytest.raises(ValueError, match=r"frames must lie within the keys, 105\.\.120, got 104"):
        curves.evaluate([104])
    with pytest.raises(ValueError, match="frames must be finite"):
        curves.evaluate([np.nan])


def test_bezier_handles_are_the_same_curve(rng):
    y = rng.normal(size=(40, 3)).cumsum(axis=0)
    curves = fit_keys(y, [0, 9, 25, 39], tangents="broken")
    left, right = curves.bezier_handles()
    s = np.linspace(0, 1, 11)
    for i in range(3):  # de Casteljau's cubic from the handles equals the Hermite evaluation
        p0 = np.stack([np.full(3, curves.frames[i]), curves.values[i]], -1)
        p3 = np.stack([np.full(3, curves.frames[i + 1]), curves.values[i + 1]], -1)
        p1, p2 = right[i], left[i + 1]
        b = ((1 - s) ** 3)[:, None, None] * p0 + (3 * (1 - s) ** 2 * s)[:, None, None] * p1 \
            + (3 * (1 - s) * s**2)[:, None, None] * p2 + (s**3)[:, None, None] * p3
        np.testing.assert_allclose(b[..., 1], curves.evaluate(b[:, 0, 0]), atol=1e-9)


@pytest.mark.parametrize(("keys", "error", "match"), [
    ([0], ValueError, "at least 2 frames"),
    ([0, 5, 3, 9], ValueError, "strictly increasing; out of order at positions 1 and 2: 5, 3"),
    ([0, 4, 4, 9], ValueError, "repeated at positions 1 and 2: 4, 4"),
    ([0, 10], ValueError, r"frames of the take, 0\.\.9; got 10"),
    ([-1, 9], ValueError, r"frames of the take, 0\.\.9; got -1"),
    ([0, 2.5, 9], ValueError, "whole frame numbers, got 2.5"),  # a fraction: DEVELOPING.md
    ([[0, 9]], ValueError, "flat sequence"),
    (["a", "b"], TypeError, "integer frame numbers"),
    ([True, False], TypeError, "integer frame numbers"),
])
def test_bad_keyframes_are_refused(keys, error, match):
    with pytest.raises(error, match=match):
        fit_keys(np.zeros((10, 2)), keys)


def test_bad_values_and_options_are_refused():
    with pytest.raises(ValueError, match="values must be finite"):
        fit_keys([0.0, np.inf, 1.0], [0, 2])
    with pytest.raises(ValueError, match=r"values must be a 1-D or 2-D array"):
        fit_keys(np.zeros((4, 2, 2)), [0, 3])
    with pytest.raises(TypeError, match="values must hold real numbers"):
        fit_keys(np.array([True, False]), [0, 1])
    with pytest.raises(ValueError, match="tangents must be 'continuous', 'broken' or 'linear'"):
        fit_keys(np.zeros(4), [0, 3], tangents="smooth")
    with pytest.raises(TypeError, match="first_frame must be a real number"):
        fit_keys(np.zeros(4), [0, 3], first_frame="1")


def test_public_names():
    assert keyposes.fit_keys is fit_keys
    assert "KeyCurves" in keyposes.__all__


def test_slopes_are_the_derivatives(rng):
    y = rng.normal(size=(60, 2)).cumsum(axis=0)
    for tangents in ("continuous", "broken"):
        curves = fit_keys(y, [0, 13, 30, 59], tangents=tangents)
        t = np.array([0.3, 7.7, 21.2, 45.0, 58.5])
        eps = 1e-5
        fd = (curves.evaluate(t + eps) - curves.evaluate(t - eps)) / (2 * eps)
        arriving, leaving = curves.slopes(t)
        np.testing.assert_allclose(arriving, fd, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(arriving, leaving)
        arriving, leaving = curves.slopes(curves.frames)  # at keys: the key's own slopes
        assert np.array_equal(arriving, curves.in_slopes)
        assert np.array_equal(leaving, curves.out_slopes)


def test_linear_tangents_are_straight_lines(rng):
    y = rng.normal(0, 3, (40, 3))
    keys = [0, 7, 8, 25, 39]
    curves = fit_keys(y, keys, tangents="linear")
    f = np.arange(40)
    ref = np.column_stack([np.interp(f, keys, y[keys, c]) for c in range(3)])
    np.testing.assert_allclose(curves.evaluate(f), ref, atol=1e-12)
    assert curves.tangents == "linear"
    np.testing.assert_array_equal(curves.in_slopes[1:], curves.out_slopes[:-1])
