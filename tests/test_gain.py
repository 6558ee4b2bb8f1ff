"""Gain-weighted saliency diagrams and keyframe_gains against naive.gain_raw."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import keyposes
import naive
from strategies import curves, tables


def _curve(c):
    return keyposes.Curve(c["positions"], c["spheres"], weights=c["weights"])


@given(tables(max_n=30), st.sampled_from([0.0, 2.0]))
def test_gain_diagram_from_table_matches_naive(E, sigma):
    n = E.shape[0]
    sel = keyposes.salient_poses(E)
    diag = keyposes.saliency_diagram(sel, sigma=sigma, weighting="gain", table=E)
    _, sets = naive.salient_poses_dp(E)
    ref = naive.gain_raw(E, sets, range(2, n + 1), n)
    np.testing.assert_allclose(diag.raw, ref, rtol=1e-12, atol=1e-15)
    assert diag.raw.sum() == pytest.approx(1.0, abs=1e-12)
    assert diag.values.sum() == pytest.approx(1.0, abs=1e-12)
    assert diag.weighting == "gain"


@given(curves(max_n=30, max_spheres=1), st.data())
def test_gain_diagram_from_curve_matches_naive_table(c, data):
    # the entries computed directly from the curve equal the naive table's
    curve = _curve(c)
    n = curve.n_frames
    E = keyposes.error_table(curve)
    sel = keyposes.salient_poses(E)
    ks = data.draw(st.lists(st.integers(2, n), min_size=1, unique=True).map(sorted))
    diag = keyposes.saliency_diagram(sel, sigma=0.0, k_range=ks, weighting="gain",
                                     curve=curve)
    ref_E = naive.error_table(c["positions"], c["spheres"], weights=c["weights"])
    # a curve whose whole motion is at rounding level has rounding-noise gains, which two
    # computations need not agree on (docs/paper.md §1): not this test's subject
    raw = max([np.abs(x).max() for x in [c["positions"], *(c["spheres"] or [])]
               if x is not None])
    assume(ref_E[0, n - 1] > 1e-6 * raw)
    sets = {k: sel.keyframes(k).tolist() for k in ks}
    ref = naive.gain_raw(ref_E, sets, ks, n)
    np.testing.assert_allclose(diag.raw, ref, rtol=1e-6, atol=1e-9)


def test_keyframe_gains_by_hand():
    # a tent at frame 2 over a flat line: dropping it raises the largest error from 1.5
    # (frame 1 against the chord (0, 0)-(2, 3)) to the tent's height 3
    X = np.array([[0, 0], [1, 0], [2, 3], [3, 0], [4, 0]], dtype=float)
    sel = keyposes.salient_poses(keyposes.error_table(X))
    g = keyposes.keyframe_gains(sel, 3, curve=X)
    assert sel.keyframes(3).tolist() == [0, 2, 4]
    np.testing.assert_allclose(g, [0.0, 1.5, 0.0], atol=1e-12)
    # k = 4: each inner gain is the merged interval's error over its two intervals' larger
    s = sel.keyframes(4).tolist()
    g4 = keyposes.keyframe_gains(sel, 4, table=keyposes.error_table(X))
    E = naive.error_table(X)
    for q in range(1, 3):
        a, f, b = s[q - 1], s[q], s[q + 1]
        assert g4[q] == pytest.approx(max(0.0, E[a, b] - max(E[a, f], E[f, b])), abs=1e-12)
    assert g4[0] == g4[-1] == 0.0


def test_straight_line_has_no_gain_and_falls_back_to_uniform():
    X = np.column_stack([np.arange(12.0), 2 * np.arange(12.0)])
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    uni = keyposes.saliency_diagram(sel, sigma=0.0)
    gain = keyposes.saliency_diagram(sel, sigma=0.0, weighting="gain", curve=X)
    np.testing.assert_allclose(gain.raw, uni.raw, rtol=1e-12)


def test_gain_on_fixed_and_long_take_selections(rng):
    X = np.cumsum(rng.normal(size=(60, 3)), axis=0)
    E = naive.error_table(X)
    for sel in (keyposes.salient_poses(keyposes.error_table(X), fixed=[20, 41]),
                keyposes.segmented(X, window=25),
                keyposes.banded(X, band=20, uncertified=True)):
        ks = [int(k) for k in sel.ks]
        diag = keyposes.saliency_diagram(sel, sigma=0.0, weighting="gain", curve=X)
        ref = naive.gain_raw(E, {k: sel.keyframes(k).tolist() for k in ks}, ks, 60)
        np.testing.assert_allclose(diag.raw, ref, rtol=1e-7, atol=1e-12)


def test_gain_weights_every_k_set_one(rng):
    X = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    for k in (2, 3, 7, 30):
        diag = keyposes.saliency_diagram(sel, sigma=0.0, k_range=[k], weighting="gain",
                                         table=E)
        assert diag.raw.sum() == pytest.approx(1.0, abs=1e-12)
        assert set(np.flatnonzero(diag.raw)) <= set(sel.keyframes(k).tolist())


def test_analyze_gain_weighting(rng):
    X = np.cumsum(rng.normal(size=(40, 3)), axis=0)
    res = keyposes.analyze(X, weighting="gain")
    ref = keyposes.saliency_diagram(res.selections, weighting="gain",
                                    table=keyposes.error_table(X))
    np.testing.assert_allclose(res.diagram.values, ref.values, rtol=1e-9, atol=1e-15)
    seg = keyposes.analyze(X, method="segmented", window=20, weighting="gain")
    assert seg.diagram.weighting == "gain" and seg.diagram.raw.sum() == pytest.approx(1.0)


def test_gain_bad_input(rng):
    X = np.cumsum(rng.normal(size=(10, 2)), axis=0)
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    with pytest.raises(ValueError, match="weighting must be"):
        keyposes.saliency_diagram(sel, weighting="gains")
    np.testing.assert_array_equal(  # the selections remember their table (sel.origin)
        keyposes.saliency_diagram(sel, weighting="gain").values,
        keyposes.saliency_diagram(sel, weighting="gain", table=E).values)
    with pytest.raises(ValueError, match="either table or curve"):
        keyposes.saliency_diagram(sel, weighting="gain", table=E, curve=X)
    with pytest.raises(ValueError, match="table must be the \\(10, 10\\)"):
        keyposes.saliency_diagram(sel, weighting="gain", table=E[:5, :5])
    with pytest.raises(ValueError, match="curve must have the selections' 10 frames"):
        keyposes.saliency_diagram(sel, weighting="gain", curve=X[:6])
    with pytest.raises(ValueError, match="weighting='gain' only"):
        keyposes.saliency_diagram(sel, table=E)
    bad = E.copy()
    bad[0, 9] = np.nan
    with pytest.raises(ValueError, match="table must be finite"):
        keyposes.saliency_diagram(sel, weighting="gain", table=bad)
    with pytest.raises(ValueError, match="k must be"):
        keyposes.keyframe_gains(sel, 11, table=E)


def test_gain_sharpens_the_sine_extremes():
    t = np.linspace(0, 4 * np.pi, 200)
    X = np.column_stack([t, np.sin(t)])
    sel = keyposes.salient_poses(keyposes.error_table(X))
    uni = keyposes.saliency_diagram(sel)
    gain = keyposes.saliency_diagram(sel, weighting="gain", curve=X)
    kp = sorted(gain.keyposes(4).tolist())
    assert all(abs(a - b) <= 2 for a, b in zip(kp, [25, 75, 124, 174], strict=True))
    # the ends (never dropped) lose their dominance
    assert gain.raw[0] < uni.raw[0]


def test_a_selection_remembers_where_its_errors_came_from():
    """saliency_diagram(sel, weighting="gain") on the README's own pattern (issue 24 defect
    8): it refused selections from salient_poses(error_table(X)) and from analyze(X) unless
    table= or curve= was passed again."""
    import keyposes
    from keyposes._prepared import prepare
    from keyposes.methods import REGISTRY

    t = np.linspace(0, 4 * np.pi, 120)
    X = np.column_stack([t, np.sin(t), np.cos(2 * t)])
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    assert sel.origin is not None
    by_itself = keyposes.saliency_diagram(sel, weighting="gain")
    told = keyposes.saliency_diagram(sel, weighting="gain", table=E)
    np.testing.assert_array_equal(by_itself.values, told.values)
    assert not np.array_equal(by_itself.values, keyposes.saliency_diagram(sel).values)

    res = keyposes.analyze(X)
    later = keyposes.saliency_diagram(res.selections, weighting="gain")
    np.testing.assert_array_equal(
        later.values, keyposes.saliency_diagram(res.selections, weighting="gain",
                                                curve=X).values)
    np.testing.assert_allclose(later.values, keyposes.analyze(X, weighting="gain")
                               .diagram.values, rtol=0, atol=1e-15)
    np.testing.assert_allclose(later.values, by_itself.values, rtol=0, atol=1e-12)

    direct, _ = REGISTRY["exact"].run(prepare(X), k_max=None, fixed=())
    with pytest.raises(ValueError, match="do not say where their errors came from"):
        keyposes.saliency_diagram(direct, weighting="gain")
