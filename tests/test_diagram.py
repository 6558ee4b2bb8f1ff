"""keyposes.saliency_diagram and keyposes.analyze against the naive saliency of
docs/definitions.md."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.signal import peak_prominences

import keyposes
import naive
from strategies import curves, tables


def _table(curve, **kw):
    return keyposes.error_table(
        curve["positions"], curve["spheres"], weights=curve["weights"], **kw
    )


def _check_diagram(E, diag, ks):
    n = E.shape[0]
    _, sets = naive.salient_poses_dp(E)
    h = naive.saliency_raw(sets, ks, n)
    raw, values = np.asarray(diag.raw), np.asarray(diag.values)
    assert raw.shape == values.shape == (n,)
    assert raw.dtype == values.dtype == np.float64
    assert np.all(raw >= 0.0) and np.all(values >= 0.0)
    assert raw.sum() == pytest.approx(1.0, rel=0, abs=1e-12)
    assert values.sum() == pytest.approx(1.0, rel=0, abs=1e-12)
    np.testing.assert_allclose(raw, h, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(np.asarray(diag.ks), np.asarray(list(ks)))
    np.testing.assert_array_equal(diag.saliency, values)


@given(
    st.one_of(tables(max_n=40), curves(max_n=40, max_spheres=1).map(_table)),
    st.sampled_from([0.0, 0.5, 2.0, 7.0]),
)
def test_diagram_matches_naive_saliency(E, sigma):
    sel = keyposes.salient_poses(E)
    diag = keyposes.saliency_diagram(sel, sigma=sigma)
    _check_diagram(E, diag, range(2, E.shape[0] + 1))
    assert diag.sigma == sigma
    if sigma == 0:
        np.testing.assert_array_equal(diag.values, diag.raw)


@given(st.one_of(tables(max_n=30), curves(max_n=30, max_spheres=1).map(_table)), st.data())
def test_diagram_k_range(E, data):
    n = E.shape[0]
    ks = data.draw(st.lists(st.integers(2, n), min_size=1, unique=True).map(sorted))
    sel = keyposes.salient_poses(E)
    diag = keyposes.saliency_diagram(sel, sigma=1.0, k_range=ks)
    _check_diagram(E, diag, ks)
    lo = data.draw(st.integers(2, n))
    hi = data.draw(st.integers(lo, n))
    diag = keyposes.saliency_diagram(sel, sigma=0.0, k_range=range(lo, hi + 1))
    _check_diagram(E, diag, range(lo, hi + 1))


def test_diagram_default_k_range_is_all_computed_with_k_max(rng):
    X = np.cumsum(rng.normal(size=(25, 3)), axis=0)
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E, k_max=9)
    diag = keyposes.saliency_diagram(sel, sigma=0.0)
    _check_diagram(E, diag, range(2, 10))


def test_diagram_on_fixed_selection_uses_its_sets(rng):
    X = np.cumsum(rng.normal(size=(25, 3)), axis=0)
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E, fixed=[8, 16])
    diag = keyposes.saliency_diagram(sel, sigma=2.0)
    ks = [int(k) for k in sel.ks]
    h = naive.saliency_raw({k: sel.keyframes(k).tolist() for k in ks}, ks, 25)
    np.testing.assert_allclose(diag.raw, h, rtol=1e-12, atol=1e-15)
    assert diag.values.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(diag.values >= 0)


def test_blur_is_a_gaussian_of_sigma_frames_in_the_interior(rng):
    # away from the borders the blurred diagram is raw convolved with exp(-x^2 / (2 sigma^2));
    # loose tolerance: the kernel's sampling/truncation is the implementation's choice
    n, sigma = 240, 3.0
    t = np.linspace(0, 8 * np.pi, n)[:, None]
    X = np.hstack([np.sin(t), np.cos(0.7 * t), 0.1 * t]) + 0.001 * rng.normal(size=(n, 3))
    sel = keyposes.salient_poses(keyposes.error_table(X), k_max=60)
    diag = keyposes.saliency_diagram(sel, sigma=sigma)
    x = np.arange(-25, 26)
    g = np.exp(-(x**2) / (2 * sigma**2))
    g /= g.sum()
    ref = np.convolve(diag.raw, g, mode="same")
    inner = slice(30, n - 30)
    np.testing.assert_allclose(diag.values[inner], ref[inner], rtol=0,
                               atol=0.02 * float(ref[inner].max()))


# ----------------------------------------------------------------------------------------------
# key poses
# ----------------------------------------------------------------------------------------------


@given(curves(max_n=40, max_spheres=1), st.sampled_from([0.0, 1.0, 2.0]), st.integers(1, 6))
def test_keyposes_are_spikes_most_salient_first(curve, sigma, n_kp):
    E = _table(curve)
    n = E.shape[0]
    diag = keyposes.saliency_diagram(keyposes.salient_poses(E), sigma=sigma)
    v = np.asarray(diag.values)
    for include_ends in (False, True):
        kp = np.asarray(diag.keyposes(include_ends=include_ends))
        assert np.issubdtype(kp.dtype, np.integer)
        assert len(set(kp.tolist())) == len(kp)
        assert np.all((kp >= 0) & (kp < n))
        if not include_ends:
            assert not np.isin(kp, [0, n - 1]).any()
        assert np.all(np.diff(v[kp]) <= 0), "most salient first"
        for f in kp:  # a spike is a local maximum
            if f > 0:
                assert v[f] >= v[f - 1]
            if f < n - 1:
                assert v[f] >= v[f + 1]
        top = np.asarray(diag.keyposes(n_kp, include_ends=include_ends))
        assert top.tolist() == kp[:n_kp].tolist()


def test_keyposes_find_the_extremes_of_a_sine():
    t = np.linspace(0, 4 * np.pi, 200)
    diag = keyposes.analyze(np.column_stack([t, np.sin(t)])).diagram
    kp = sorted(diag.keyposes(4).tolist())
    expected = [25, 75, 124, 174]  # the extremes of sin(t): t = pi/2 + m pi
    assert all(abs(a - b) <= 2 for a, b in zip(kp, expected, strict=True))


# ----------------------------------------------------------------------------------------------
# analyze
# ----------------------------------------------------------------------------------------------


def test_analyze_composes_the_stages(rng):
    X = np.cumsum(rng.normal(size=(30, 6)), axis=0)
    U = rng.normal(size=(30, 3))
    U /= np.linalg.norm(U, axis=1)[:, None]
    res = keyposes.analyze(X, [U], weights=[1.0, 2.0], k_max=20, sigma=1.5)
    E = keyposes.error_table(X, [U], weights=[1.0, 2.0])
    assert res.table is None  # the exact method is table-free (and bitwise the table's)
    sel = keyposes.salient_poses(E, k_max=20)
    np.testing.assert_array_equal(res.selections.errors, sel.errors)
    diag = keyposes.saliency_diagram(sel, sigma=1.5)
    np.testing.assert_array_equal(res.diagram.values, diag.values)
    np.testing.assert_array_equal(res.frames, np.arange(30))
    np.testing.assert_array_equal(res.keyposes(3), diag.keyposes(3))
    np.testing.assert_array_equal(res.keyframes(5), sel.keyframes(5))


def test_analyze_line_error_and_fixed(rng):
    X = np.cumsum(rng.normal(size=(20, 2)), axis=0)
    res = keyposes.analyze(X, error="line", time_weight=0.5, fixed=[10])
    E = keyposes.error_table(X, error="line", time_weight=0.5)
    sel = keyposes.salient_poses(E, fixed=[10])
    np.testing.assert_array_equal(res.selections.errors, sel.errors)
    for k in sel.ks:
        assert 10 in res.keyframes(int(k)).tolist()


@given(curves(max_n=40, max_spheres=1), st.sampled_from([0.0, 1.0, 3.0]))
def test_keyposes_by_prominence(curve, sigma):
    E = _table(curve)
    diag = keyposes.saliency_diagram(keyposes.salient_poses(E), sigma=sigma)
    v = np.asarray(diag.values)
    kp = np.asarray(diag.keyposes(by="prominence"))
    by_height = np.asarray(diag.keyposes())
    assert sorted(kp.tolist()) == sorted(by_height.tolist()), "same spikes, other order"
    if len(kp):
        prom = peak_prominences(v, kp)[0]
        assert np.all(np.diff(prom) <= 1e-15 * max(1.0, float(prom.max())))


def test_keyposes_n_larger_than_spikes_and_zero():
    t = np.linspace(0, 4 * np.pi, 100)
    diag = keyposes.analyze(np.column_stack([t, np.sin(t)])).diagram
    every = diag.keyposes()
    assert diag.keyposes(1000).tolist() == every.tolist()
    assert len(diag.keyposes(0)) == 0


def test_analyze_curve_like_object_maps_to_file_frames(rng):
    X = np.cumsum(rng.normal(size=(20, 3)), axis=0)
    frames = 100 + 2 * np.arange(20)
    curve = SimpleNamespace(positions=X, spheres=[], weights=np.array([1.0]), frames=frames)
    res = keyposes.analyze(curve, sigma=1.0)
    sel = keyposes.salient_poses(keyposes.error_table(X))
    np.testing.assert_array_equal(res.selections.errors, sel.errors)
    np.testing.assert_array_equal(res.frames, frames)
    for k in (2, 4, 7):
        np.testing.assert_array_equal(res.keyframes(k), frames[res.selections.keyframes(k)])
    np.testing.assert_array_equal(res.keyposes(3), frames[res.diagram.keyposes(3)])


@pytest.mark.parametrize("sigma", [40.0, 1e6, 1e300])
def test_blur_wider_than_the_take_is_quick_and_mass_preserving(sigma):
    # kernel radius beyond the take (no padding of size sigma); a huge sigma leaves the mean
    t = np.linspace(0, 6, 60)
    sel = keyposes.salient_poses(keyposes.error_table(np.column_stack([t, np.sin(t)])))
    diag = keyposes.saliency_diagram(sel, sigma=sigma)
    assert diag.values.sum() == pytest.approx(1.0, abs=1e-12)
    assert (diag.values >= 0).all()
    narrower = keyposes.saliency_diagram(sel, sigma=10.0).values
    assert np.ptp(diag.values) < np.ptp(narrower)  # wider blur, flatter diagram
    if sigma > 1e5:
        np.testing.assert_allclose(diag.values, 1 / 60, rtol=1e-12)


@pytest.mark.parametrize(("n", "sigma"), [(5, 1.0), (17, 2.0), (100, 24.0)])
def test_blur_is_the_mass_keeping_adjoint_of_reflected_filtering(rng, n, sigma):
    # Each frame's Gaussian folds back at the half-sample borders: the blurred value is
    # A^T h for A the "reflect"-mode filter, so every frame's mass stays inside.
    from scipy.ndimage import gaussian_filter1d

    from keyposes.diagram import _blur

    h = rng.random(n)
    h /= h.sum()
    A = np.stack([gaussian_filter1d(np.eye(n)[k], sigma, mode="reflect") for k in range(n)])
    np.testing.assert_allclose(_blur(h, sigma), A @ h, atol=1e-15)


def _sine_selections(n=50):
    t = np.linspace(0, 4 * np.pi, n)
    X = np.column_stack([t, np.sin(t), 0.3 * np.cos(3 * t)])
    return keyposes.salient_poses(keyposes.error_table(X))


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("sigma", [5e-324, 1e-300, 1.5e-162, 1e-160, 1.5e-155, 1e-20, 0.1,
                                   0.1249])
def test_blur_narrower_than_a_frame_is_no_blur(sigma):
    # the truncated kernel has radius 0 below 1/8 of a frame: exactly the unblurred diagram
    # (sigma = 0), not NaN from 1 / sigma^2 nor a ZeroDivisionError
    sel = _sine_selections()
    diag = keyposes.saliency_diagram(sel, sigma=sigma)
    np.testing.assert_array_equal(diag.values, keyposes.saliency_diagram(sel, sigma=0).values)
    np.testing.assert_array_equal(diag.values, diag.raw)
    assert diag.values.sum() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("sigma", [1e6, 1e200, 4.5e307, 1.7976931348623157e308])
def test_blur_of_huge_sigma_is_flat(sigma):
    # the flat (DCT) limit: only the mean is left; no int(inf) and no 0 * inf
    sel = _sine_selections()
    diag = keyposes.saliency_diagram(sel, sigma=sigma)
    np.testing.assert_allclose(diag.values, 1.0 / sel.n_frames, rtol=1e-12)
    assert diag.values.sum() == pytest.approx(1.0, abs=1e-12)
    assert diag.sigma == sigma


def test_blur_is_continuous_at_the_no_blur_threshold():
    from keyposes.diagram import SIGMA_NONE

    sel = _sine_selections()
    below = keyposes.saliency_diagram(sel, sigma=np.nextafter(SIGMA_NONE, 0)).values
    at = keyposes.saliency_diagram(sel, sigma=SIGMA_NONE).values
    np.testing.assert_allclose(below, at, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("k_range", [5, np.int64(5), 2.5, "23", None.__class__])
def test_k_range_not_iterable_names_k_range(k_range):
    sel = _sine_selections()
    with pytest.raises(TypeError, match=r"k_range must be an iterable of ints \(e\.g\. range"):
        keyposes.saliency_diagram(sel, k_range=k_range)
    d = keyposes.saliency_diagram(sel, k_range=[5])
    assert d.ks.tolist() == [5]


@pytest.mark.parametrize("sigma", ["2", None, [2.0], True])
def test_sigma_not_a_number_names_sigma(sigma):
    with pytest.raises(TypeError, match="sigma must be a real number"):
        keyposes.saliency_diagram(_sine_selections(), sigma=sigma)
