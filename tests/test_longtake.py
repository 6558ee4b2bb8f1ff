"""Long takes: the banded DP with its certificate, the segmented variant, the fast exact
allocation across segments, and analyze(method=...), against the exact method and brute
force on curves short enough for both."""

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import keyposes
import keyposes._defaults
import naive
from keyposes import _prepared
from keyposes._kernels.band import (
    band_block_bounds,
    band_dp,
    band_lower_bound,
    band_reach,
    minmax_convolve_scan,
)
from keyposes._kernels.dp import backtrack, minmax_convolve
from keyposes._prepared import prepare
from keyposes.methods import segmented as seg_method
from keyposes.selection import segment_dp

RTOL = 1e-9  # windows and chunks are detrended on their own frames: rounding differs


def smooth(n, d=12, seed=0):
    """A smooth curve like the benchmarks' (sums of random sinusoids), D = d."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 150.0 * 2 * np.pi
    X = np.zeros((n, d))
    for h in (1, 2, 3):
        X += rng.normal(size=d) / h * np.sin(np.outer(t, rng.uniform(0.5, 1.5, d) * h)
                                             + rng.uniform(0, 2 * np.pi, d))
    return 10.0 * X


def assert_valid(frames, k, n, required=()):
    assert frames.dtype == np.int64 and frames.shape == (k,)
    assert np.all(np.diff(frames) > 0)
    assert frames[0] == 0 and frames[-1] == n - 1
    assert np.isin(required, frames).all(), f"{required} not all in {frames}"


def cost(E, frames):
    return float(E[frames[:-1], frames[1:]].max())


@pytest.fixture(scope="module")
def take():
    X = smooth(900, seed=3)
    E = keyposes.error_table(X)
    return X, E, keyposes.salient_poses(E)


# ----------------------------------------------------------------------------- band table


@pytest.mark.parametrize("kind", ["interp", "line", "spheres", "still"])
def test_band_table_equals_full_table(kind, rng):
    """Band entries = full-table entries, over several chunks, with the vector-lane path
    (interp, L > 32), the per-row path, and ("still": the pose holds for 120 frames, so
    residuals cancel) the direct recomputation inside lanes."""
    n, L = 300, 40
    X = smooth(n, d=6, seed=1)
    if kind == "still":
        X[90:210] = X[90]
    kw = {}
    spheres = None
    if kind == "line":
        kw["error"] = "line"
    if kind == "spheres":
        u = rng.normal(size=(3,))
        t = np.linspace(0, 3, n)[:, None]
        sph = np.cos(t) * u / np.linalg.norm(u) + np.sin(t) * np.array([0.0, 0.0, 1.0])
        spheres = [2.0 * sph / np.linalg.norm(sph, axis=1, keepdims=True)]
        kw["weights"] = [1.0, 3.0]
    E = keyposes.error_table(X, spheres, **kw)
    old = _prepared.CHUNK
    _prepared.CHUNK = 64  # several chunks, each detrended on its own frames
    try:
        Ec = prepare(X, spheres, kw.get("weights"), kw.get("error", "interp")).band_table(L)
    finally:
        _prepared.CHUNK = old
    full = np.zeros_like(Ec)
    for d in range(2, L + 1):
        full[d:, d] = E[np.arange(n - d), np.arange(d, n)]
    np.testing.assert_allclose(Ec, full, rtol=1e-9, atol=1e-9 * E.max())


# ----------------------------------------------------------------------------- banded


def test_banded_certified_equal_exact(take):
    X, E, ex = take
    n = X.shape[0]
    sel = keyposes.banded(X, band=150, k_max=n, uncertified=True)
    assert sel.method == "banded" and np.isfinite(sel.bound)
    cert = np.flatnonzero(sel.certified)
    assert cert.size > 0.9 * n, "the certificate should cover most k on a smooth curve"
    for k in sel.ks:
        c = sel.error(k)
        # A band-limited set is a valid set: never better than the optimum.
        assert c >= ex.error(k) * (1 - RTOL)
        if sel.certified[k]:
            assert c < sel.bound
            np.testing.assert_allclose(c, ex.error(k), rtol=RTOL)
            np.testing.assert_array_equal(sel.keyframes(k), ex.keyframes(k))
            assert sel.status(k) == "certified"
        else:
            assert sel.status(k) == "approximate"


def test_banded_bound_is_a_lower_bound_on_long_intervals(take):
    X, E, _ = take
    L = 120
    bound = band_lower_bound(prepare(X).band_table(L), L)
    n = E.shape[0]
    i, j = np.triu_indices(n, L + 1)
    assert E[i, j].min() >= bound * (1 - RTOL)


def test_banded_certified_equal_exact_n1500():
    X = smooth(1500, seed=5)
    ex = keyposes.salient_poses(keyposes.error_table(X))
    sel = keyposes.banded(X, band=300, k_max=400)
    cert = np.flatnonzero(sel.certified)
    assert cert.size > 300
    for k in cert:
        np.testing.assert_allclose(sel.error(k), ex.error(k), rtol=RTOL)
        np.testing.assert_array_equal(sel.keyframes(k), ex.keyframes(k))


def test_banded_with_pins_equals_exact_with_pins(take):
    X, E, _ = take
    pins = [200, 450, 451, 700]
    ex = keyposes.salient_poses(E, fixed=pins)
    sel = keyposes.banded(X, band=200, k_max=300, fixed=pins)
    cert = np.flatnonzero(sel.certified)
    assert cert.size > 200
    for k in sel.ks[::7]:
        assert_valid(sel.keyframes(k), k, X.shape[0], pins)
    for k in cert:
        np.testing.assert_allclose(sel.error(k), ex.error(k), rtol=RTOL)
        np.testing.assert_array_equal(sel.keyframes(k), ex.keyframes(k))


@pytest.mark.parametrize("kind", ["line", "spheres"])
def test_banded_certifies_nothing_without_the_bound(kind):
    n = 200
    X = smooth(n, d=6)
    if kind == "line":
        sel = keyposes.banded(X, error="line", band=40, k_max=n)
    else:
        t = np.linspace(0, 2, n)[:, None]
        u = np.hstack([np.cos(t), np.sin(t), np.zeros_like(t)])
        sel = keyposes.banded(X, [u], band=40, k_max=n)
    assert np.isnan(sel.bound)
    assert not sel.certified.any()
    assert {sel.status(k) for k in sel.ks} == {"approximate"}


def test_banded_k_range():
    n = 500
    X = smooth(n)
    k_min = -(-(n - 1) // 50) + 1
    full = keyposes.banded(X, band=50, k_max=100, uncertified=True)
    assert full.ks[0] == k_min and full.ks[-1] == 100
    assert np.isfinite(full.errors[k_min:]).all()
    sel = keyposes.banded(X, band=50, k_max=100)  # only what the certificate proves
    assert sel.ks[0] > k_min and sel.certified[sel.ks].all()
    np.testing.assert_array_equal(sel.certified, full.certified)
    for k in sel.ks:
        assert sel.error(k) == full.error(k)
        np.testing.assert_array_equal(sel.keyframes(k), full.keyframes(k))
    for k in range(k_min, sel.ks[0]):
        assert full.status(k) == "approximate"
    with pytest.raises(ValueError, match="k must be between"):
        sel.keyframes(k_min)
    with pytest.raises(ValueError, match="too small"):
        keyposes.banded(X, band=50, k_max=k_min - 1)
    with pytest.raises(ValueError, match="could be certified"):
        keyposes.banded(X, band=50, k_max=k_min + 1)



def test_banded_with_a_pin_refuses_a_result_with_no_k():
    """A pin between a quiet half (certified) and a noisy half (nothing certifiable in the
    k range): no total k has a certified value, which must be an error, not an empty
    result whose every method fails."""
    X = np.zeros((400, 2))
    X[:, 0] = np.arange(400) * 0.01
    X[200:, 1] = np.random.default_rng(0).standard_normal(200)
    X[:200, 1] = 1e-6 * np.sin(np.arange(200) / 10)
    for call in (keyposes.banded, lambda X, **kw: keyposes.analyze(X, method="banded", **kw)):
        with pytest.raises(ValueError, match="could be certified"):
            call(X, band=30, k_max=150, fixed=[200])
    sel = keyposes.banded(X, band=30, k_max=150, fixed=[200], uncertified=True)
    k = int(sel.ks[0])
    assert 200 in sel.keyframes(k) and sel.status(k) == "approximate"


# ----------------------------------------------------------------------------- segmented


def test_segmented_valid_for_every_k(take):
    X, E, ex = take
    n = X.shape[0]
    sel = keyposes.segmented(X, window=200)
    assert sel.method == "segmented"
    cuts = sel.cuts
    assert cuts[0] == 0 and cuts[-1] == n - 1 and cuts.size > 4
    assert np.all(np.diff(cuts)[:-1] >= 200 // 2) and np.all(np.diff(cuts) < 200)
    assert sel.ks[0] == cuts.size and sel.ks[-1] == n
    for k in sel.ks:
        frames = sel.keyframes(k)
        assert_valid(frames, k, n, cuts)
        c = sel.error(k)
        np.testing.assert_allclose(c, cost(E, frames), rtol=RTOL, atol=1e-12)
        assert c >= ex.error(k) * (1 - RTOL), f"k={k}: segmented beats the optimum"
        assert sel.status(k) == "approximate"
    assert not sel.certified.any()


def test_segmented_with_pins(take):
    X, E, _ = take
    pins = [123, 124, 600]
    sel = keyposes.segmented(X, window=250, fixed=pins)
    assert np.isin(pins, sel.cuts).all()
    for k in sel.ks[::11]:
        assert_valid(sel.keyframes(k), k, X.shape[0], sel.cuts)


def test_segmented_progress():
    calls = []
    X = smooth(700)
    keyposes.segmented(X, window=100, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    assert len(calls) >= 5 and done == sorted(done) and calls[-1] == (699, 699)


def test_banded_progress():
    calls = []
    keyposes.banded(smooth(700), band=60, k_max=300, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    assert done == sorted(done) and calls[-1][0] == calls[-1][1] and len(calls) >= 3


def test_long_take_diagram_matches_enumerated_sets(take):
    # Off the inner cuts the diagram is the mean of the enumerated sets (up to the
    # normalisation); at a cut, which every set contains, it is the estimate from the cut's
    # window, never more than the count.
    X, E, _ = take
    sel = keyposes.segmented(X, window=200)
    ks = sel.ks
    sets = {int(k): sel.keyframes(k).tolist() for k in ks}
    h = naive.saliency_raw(sets, ks, X.shape[0])
    diag = keyposes.saliency_diagram(sel, sigma=0)
    inner_cuts = sel.cuts[1:-1]
    assert inner_cuts.size
    off = np.ones(X.shape[0], dtype=bool)
    off[inner_cuts] = False
    scale = diag.raw[off].sum() / h[off].sum()
    np.testing.assert_allclose(diag.raw[off], scale * h[off], rtol=1e-9, atol=1e-15)
    assert np.all(diag.raw[inner_cuts] <= scale * h[inner_cuts] * (1 + 1e-12))
    assert np.all(diag.raw[inner_cuts] < scale * h[0])  # no longer an end frame's weight


def test_cut_inclusion_counts_the_windows_sets(take):
    from keyposes._kernels.dp import cut_inclusion

    X, E, _ = take
    n, cut = 120, 70
    sel = keyposes.salient_poses(E[:n, :n])
    num, den = {}, {}
    for k in sel.ks:
        frames = sel.keyframes(k)
        m = int((frames < cut).sum()) + 1
        den[m] = den.get(m, 0) + 1
        num[m] = num.get(m, 0) + int(cut in frames)
    seg = sel.segments[0]
    q = cut_inclusion(seg.offsets, n - 1, cut, seg.m_max)
    for m in range(q.shape[0]):
        expected = num[m] / den[m] if m in den else 1.0
        assert q[m] == pytest.approx(expected, abs=1e-15), m


# ----------------------------------------------------------------------------- allocation


@given(st.integers(0, 2**32 - 1), st.integers(5, 11), st.integers(1, 3))
def test_allocation_equals_brute_force(seed, n, n_pins):
    """Segments solved apart and allocated by the fast convolution = the best over all
    subsets containing the segment ends (integer table: ties exercised)."""
    rng = np.random.default_rng(seed)
    E = np.triu(rng.integers(0, 6, size=(n, n)).astype(np.float64), 2)
    cuts = np.union1d(rng.choice(np.arange(1, n - 1), size=min(n_pins, n - 2),
                                 replace=False), [0, n - 1])
    segs = [segment_dp(E, int(a), int(b), int(b - a + 1), True)
            for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    sel = keyposes.LongTakeSelections(segs, n, n, cuts[1:-1], method="segmented")
    C, best = naive.brute_force(E, fixed=cuts[1:-1], return_sets=True)
    ks = sel.ks
    np.testing.assert_array_equal(ks, np.flatnonzero(np.isfinite(C)))
    np.testing.assert_array_equal(sel.errors[ks], C[ks])
    for k in ks:
        assert tuple(sel.keyframes(k).tolist()) in best[k]
    ref = keyposes.salient_poses(E, fixed=cuts[1:-1])
    for k in ks:
        np.testing.assert_array_equal(sel.keyframes(k), ref.keyframes(k))


@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(2, 40),
       st.integers(0, 5), st.integers(0, 5))
def test_minmax_convolve_scan_equals_reference(seed, nf, nc, inf_f, inf_c):
    rng = np.random.default_rng(seed)
    F = rng.integers(0, 8, nf).astype(np.float64) + (rng.random() < 0.5) * rng.random(nf)
    C = rng.integers(0, 8, nc).astype(np.float64)
    F[: min(inf_f, nf)] = np.inf
    C[: min(inf_c, nc) + 1] = np.inf  # C[0] (no interval) is always impossible
    n_max = nf + nc + 2
    H0, ch0 = minmax_convolve(F, C, n_max)
    H1, ch1 = minmax_convolve_scan(F, C, n_max)
    np.testing.assert_array_equal(H1, H0)
    np.testing.assert_array_equal(ch1, ch0)


def test_fast_allocation_equals_selections_on_many_pins():
    X = np.round(smooth(400, seed=2))  # integer-valued: many exact ties
    E = keyposes.error_table(X)
    pins = np.arange(17, 399, 23)
    ref = keyposes.salient_poses(E, fixed=pins)
    sel = keyposes.LongTakeSelections(ref.segments, ref.n_frames, ref.k_max, ref.fixed,
                                method="exact")
    np.testing.assert_array_equal(sel.errors, ref.errors)
    for k in ref.ks:
        np.testing.assert_array_equal(sel.keyframes(k), ref.keyframes(k))
    ks = ref.ks
    np.testing.assert_array_equal(sel.frame_weights(ks), ref.frame_weights(ks))


# ----------------------------------------------------------------------------- analyze


def test_analyze_methods(take, monkeypatch):
    X, E, ex = take
    res = keyposes.analyze(X)
    assert res.method == "exact" and res.table is None and res.status(10) == "exact"
    monkeypatch.setattr(keyposes._defaults, "AUTO_EXACT_MAX", 500)
    monkeypatch.setattr(keyposes._defaults, "REFINE_FRAMES", 300)
    res = keyposes.analyze(X, window=300)
    assert res.method == "refined" and res.table is None
    assert res.status(3) == "approximate"
    res = keyposes.analyze(X, method="segmented", window=300)
    assert res.method == "segmented" and res.table is None
    assert res.status(50) == "approximate"
    assert res.keyframes(50).shape == (50,)
    np.testing.assert_allclose(res.diagram.values.sum(), 1.0)
    res = keyposes.analyze(X, method="banded", band=200, k_max=200)
    assert res.method == "banded"
    k = int(np.flatnonzero(res.selections.certified)[0])
    assert res.status(k) == "certified"
    np.testing.assert_array_equal(res.keyframes(k), ex.keyframes(k))
    with pytest.raises(ValueError, match="k must be between"):
        res.status(201)


@pytest.mark.parametrize("how", ["segmented", "banded"])
def test_fallback_to_exact(how):
    X = smooth(120)
    kw = {"window": 120} if how == "segmented" else {"band": 119}
    with pytest.warns(UserWarning, match="exact method"):
        res = keyposes.analyze(X, method=how, **kw)
    assert res.method == "exact"
    ref = keyposes.analyze(X, method="exact")
    np.testing.assert_array_equal(res.selections.errors, ref.selections.errors)
    fn = keyposes.segmented if how == "segmented" else keyposes.banded
    with pytest.warns(UserWarning, match="exact method"):
        sel = fn(X, **kw)
    assert sel.method == "exact" and sel.status(7) == "exact"
    np.testing.assert_array_equal(sel.errors, ref.selections.errors)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fn(X, **({"window": 119} if how == "segmented" else {"band": 118}))


@pytest.mark.parametrize(
    ("kw", "exc", "match"),
    [
        ({"method": "fast"}, ValueError, "method must be one of"),
        ({"method": "segmented", "window": 2}, ValueError, "window must be at least 3"),
        ({"method": "segmented", "window": 50.0}, TypeError, "window must be an integer"),
        ({"method": "segmented", "threshold": 0}, ValueError, r"threshold must be in \(0, 1\]"),
        ({"method": "segmented", "threshold": 1.5}, ValueError, "threshold must be in"),
        ({"method": "segmented", "threshold": float("nan")}, ValueError, "threshold"),
        ({"method": "segmented", "threshold": "high"}, TypeError, "threshold must be a real"),
        ({"method": "banded", "band": 1}, ValueError, "band must be at least 2"),
        ({"method": "banded", "band": True}, TypeError, "band must be an integer"),
        ({"method": "banded", "progress": 3}, TypeError, "progress must be a callable"),
        ({"method": "segmented", "k_max": 3, "window": 20}, ValueError, "k_max=3 is less"),
    ],
)
def test_bad_parameters(kw, exc, match):
    with pytest.raises(exc, match=match):
        keyposes.analyze(smooth(200), **kw)


def test_bad_parameters_direct():
    X = smooth(100)
    with pytest.raises(ValueError, match="window must be at least 3"):
        keyposes.segmented(X, window=1)
    with pytest.raises(ValueError, match="band must be at least 2"):
        keyposes.banded(X, band=0)
    with pytest.raises(ValueError, match="threshold"):
        keyposes.segmented(X, threshold=-0.1)
    with pytest.raises(ValueError, match="k_max must be between"):
        keyposes.banded(X, band=10, k_max=101)


@pytest.mark.parametrize("error", ["interp", "line", "cubic"])
def test_prefix_segment_equalssegment_dp(error):
    """A window's prefix segment (its C curve from the lazy DP's values, or from the
    window's table for a value function without the lazy DP: cubic) is bitwise the DP of
    the prefix on the window's table."""
    X = np.round(smooth(250, seed=9))  # integer data: ties
    X[100:130] = X[100]  # a hold
    parts = prepare(X, error=error)
    E = parts.window_table(0, 250)
    sel, prefix = seg_method._window_dp(parts, 0, 250)
    win = sel.segments[0]
    np.testing.assert_array_equal(win.errors, keyposes.salient_poses(E).errors)
    for cut in (1, 2, 57, 180, 249):
        for k_max in (2, 40, 250):
            ref = segment_dp(E, 0, cut, min(cut + 1, k_max), True)
            seg = seg_method._prefix_segment(win, prefix, cut, k_max, 0)
            np.testing.assert_array_equal(seg.errors, ref.errors)
            np.testing.assert_array_equal(seg.offsets[2:], ref.offsets[2:])


def _masked_table(kind, n):
    """An error table of one of three kinds, for the band DP tests."""
    X = smooth(n, seed=11)
    if kind == "smooth":
        return keyposes.error_table(X)
    if kind == "integer":  # many exact ties
        return keyposes.error_table(np.round(X))
    # no structure at all: the inclusion bound fails almost everywhere
    rng = np.random.default_rng(5)
    return np.triu(rng.integers(0, 6, size=(n, n)).astype(float), 2)


@pytest.mark.parametrize("kind", ["smooth", "integer", "random"])
@pytest.mark.parametrize("a", [0, 21])
def test_banded_dp_equals_core_dp_on_a_masked_table(kind, a):
    """The band DP kernel on a band taken from a table = the core DP on that table with
    every interval longer than the band made prohibitive: same C_k bitwise and same sets
    (tie rule), with and without the certificate's cap, for a piece that starts at frame
    ``a`` of the band (as after a pin), on tables with ties and without any structure."""
    n, L = 260, 37
    Eall = _masked_table(kind, n + a)
    Ec = np.zeros((n + a, L + 1))
    for d in range(2, L + 1):
        Ec[d:, d] = Eall[np.arange(n + a - d), np.arange(d, n + a)]
    E = Eall[a:, a:]
    big = 1e300
    i, j = np.triu_indices(n, L + 1)
    Em = E.copy()
    Em[i, j] = big
    ref = keyposes.salient_poses(Em)
    Emin, Emax, Tail = band_block_bounds(Ec, a, n, L)
    for cap in (np.inf, float(np.median(E[E > 0]))):
        reach = band_reach(Ec, a, n, L, cap)
        off = np.zeros((n + 1, n), dtype=np.uint16)
        C = np.full(n + 1, np.nan)
        prev = np.full(n, np.inf)
        prev[0] = 0.0
        for m0 in range(2, n + 1, 50):
            band_dp(Ec, a, n, L, m0, min(m0 + 50, n + 1), n, cap, reach, Emin, Emax, Tail,
                     prev, C, off)
        ks = ref.ks[ref.errors[ref.ks] < min(big, cap)]
        assert ks.size > 20
        np.testing.assert_array_equal(np.flatnonzero(np.isfinite(C)), ks)
        np.testing.assert_array_equal(C[ks], ref.errors[ks])
        for k in ks:
            np.testing.assert_array_equal(backtrack(off, k, n - 1), ref.keyframes(k))


def test_band_block_bounds_against_numpy():
    """Emin / Emax / Tail: block minima and maxima of each column's band entries and the
    running minimum over the farther blocks, +-inf where a block has no predecessor in the
    band."""
    n, L, a, S = 90, 23, 7, 4
    rng = np.random.default_rng(2)
    Ec = rng.random((n + a, L + 1))
    Emin, Emax, Tail = band_block_bounds(Ec, a, n, L)
    for j in range(1, n):
        for r in range(Emin.shape[1]):
            b = (j >> S) - r
            i = np.arange(max(b << S, j - L, 0), min((b + 1) << S, j))
            e = Ec[a + j, j - i]
            assert Emin[j, r] == (e.min() if i.size else np.inf)
            assert Emax[j, r] == (e.max() if i.size else -np.inf)
            assert Tail[j, r] == Emin[j, r:].min()


def test_smallest_k_errors_say_why():
    """k below a long-take result's smallest k: the message gives that method's reason."""
    t = np.linspace(0, 40 * np.pi, 3000)
    X = np.column_stack([t, np.sin(t), np.cos(0.5 * t)])
    cases = [(keyposes.banded(X, band=100), "could not be certified with band=100"),
             (keyposes.banded(X, band=100, uncertified=True), "longer than band=100"),
             (keyposes.segmented(X, window=400), "inner cuts")]
    for sel, why in cases:
        with pytest.raises(ValueError, match=f"k must be between {sel.ks[0]} .*{why}"):
            sel.keyframes(2)


@pytest.mark.parametrize("method", ["banded", "segmented"])
def test_long_take_table_overflow_is_a_clear_error(method):
    """Weights times extent beyond float64: the same clear error as error_table, not inf
    values or an error that blames E."""
    X = smooth(600, seed=2) * 1e300
    own = {"band": 10} if method == "banded" else {"window": 100}
    with pytest.raises(ValueError, match="overflows float64"):
        keyposes.analyze(X, method=method, weights=[1e10], **own)


def test_a_bound_at_rounding_level_certifies_nothing():
    """A hold longer than the band makes the true bound 0; the band table's rounding gives
    ~1e-17. That must not certify noise-level results (they differed from the exact ones)."""
    x = [-1.0] * 24 + [0, 1, 0, 1, 2, 2, 2, 2, 1, 2, 2, 2, 1, 1, 0, -1, -2, -3, -2, -1, -1, -2,
                       -2]
    X = np.array(x)[:, None]
    with pytest.raises(ValueError, match="rounding level"):
        keyposes.banded(X, band=17)
    sel = keyposes.banded(X, band=17, uncertified=True)
    assert not sel.certified.any()
    assert {sel.status(int(k)) for k in sel.ks} == {"approximate"}
    # a band past the hold proves results again
    assert keyposes.banded(X, band=30).certified.any()


def test_uncertified_must_be_a_bool():
    X = smooth(100, seed=1)
    with pytest.raises(TypeError, match="uncertified must be True or False"):
        keyposes.banded(X, band=10, uncertified="no")
    with pytest.raises(TypeError, match="uncertified"):
        keyposes.analyze(X, method="banded", band=10, uncertified=1)


def test_segmented_checks_sigma_and_k_max_before_any_window():
    X = smooth(50, d=2, seed=3)
    for kw in (dict(window=60), dict(window=10, fixed=list(range(0, 50, 5))), dict(window=10)):
        with pytest.raises(ValueError, match="sigma must be"):
            keyposes.segmented(X, sigma=-5, **kw)
        with pytest.raises(TypeError, match="sigma"):
            keyposes.segmented(X, sigma="x", **kw)
    with pytest.raises(ValueError, match="k_max=3 is less than the 5 keyframes the pins and "
                                         "both ends need"):
        keyposes.segmented(X, window=30, k_max=3, fixed=[10, 20, 30])


@pytest.mark.parametrize(("method", "kw"), [("banded", {"band": 100}),
                                            ("segmented", {"window": 100})])
def test_analyze_fallback_gives_the_long_take_result_type(method, kw):
    """A band or window covering the take runs the exact method (with a warning) and gives
    the same kind of result as banded() / segmented() do, plus the table."""
    X = smooth(50, d=2, seed=4)
    with pytest.warns(UserWarning, match="exact method instead"):
        res = keyposes.analyze(X, method=method, **kw)
    with pytest.warns(UserWarning, match="exact method instead"):
        direct = getattr(keyposes, method)(X, **kw)
    assert type(res.selections) is type(direct) is keyposes.LongTakeSelections
    assert res.method == res.selections.method == direct.method == "exact"
    assert res.status(5) == "exact"
    np.testing.assert_array_equal(res.selections.errors, direct.errors)
