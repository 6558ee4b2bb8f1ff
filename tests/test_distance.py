"""diagram_distance against scipy.stats.wasserstein_distance; match_keyposes against brute
force over every monotone matching (naive.match_cost_brute)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.stats import wasserstein_distance

import keyposes
import naive

weights = st.integers(2, 40).flatmap(
    lambda n: arrays(np.float64, n, elements=st.floats(0, 10, allow_subnormal=False))
).filter(lambda w: w.sum() > 1e-3)


@given(weights, weights)
def test_distance_matches_scipy_on_every_axis(a, b):
    na, nb = a.size, b.size
    xa, xb = np.arange(na) / (na - 1), np.arange(nb) / (nb - 1)
    ref = wasserstein_distance(xa, xb, a, b)
    assert keyposes.diagram_distance(a, b, axis="normalized") == pytest.approx(
        ref, rel=1e-9, abs=1e-12)
    ref = wasserstein_distance(0.04 * np.arange(na), 0.01 * np.arange(nb), a, b)
    got = keyposes.diagram_distance(a, b, axis="seconds", frame_time=(0.04, 0.01))
    assert got == pytest.approx(ref, rel=1e-9, abs=1e-12)
    if na == nb:
        ref = wasserstein_distance(np.arange(na), np.arange(na), a, b)
        assert keyposes.diagram_distance(a, b) == pytest.approx(ref, rel=1e-9, abs=1e-12)


@given(weights, weights)
def test_distance_is_a_metric(a, b):
    assert keyposes.diagram_distance(a, a, axis="normalized") == pytest.approx(0, abs=1e-12)
    assert keyposes.diagram_distance(a, b, axis="normalized") == pytest.approx(
        keyposes.diagram_distance(b, a, axis="normalized"), rel=1e-12, abs=1e-15)
    assert keyposes.diagram_distance(a, 3 * a, axis="normalized") == pytest.approx(
        0, abs=1e-12)


def test_distance_of_diagrams_and_analyses(rng):
    t = np.linspace(0, 4 * np.pi, 120)
    X = np.column_stack([t, np.sin(t)])
    ra = keyposes.analyze(X)
    rb = keyposes.analyze(X + 0.01 * rng.normal(size=X.shape))
    d = keyposes.diagram_distance(ra.diagram, rb.diagram)
    assert d == pytest.approx(wasserstein_distance(np.arange(120), np.arange(120),
                                                   ra.diagram.values, rb.diagram.values))
    assert keyposes.diagram_distance(ra, rb) == pytest.approx(d)
    # the unblurred diagram
    assert keyposes.diagram_distance(ra.diagram.raw, ra.diagram.raw) == 0.0


def test_distance_bad_input():
    with pytest.raises(ValueError, match="3 and 4 frames.*axis='normalized'"):
        keyposes.diagram_distance([1, 0, 0], [1, 0, 0, 0])
    with pytest.raises(ValueError, match="b is empty"):
        keyposes.diagram_distance([1, 0], [])
    with pytest.raises(ValueError, match="a has no weight"):
        keyposes.diagram_distance([0, 0], [1, 0])
    with pytest.raises(ValueError, match="b must be non-negative"):
        keyposes.diagram_distance([1, 0], [1, -1])
    with pytest.raises(ValueError, match="a must be finite"):
        keyposes.diagram_distance([np.nan, 1], [1, 0])
    with pytest.raises(ValueError, match="axis must be one of"):
        keyposes.diagram_distance([1, 0], [1, 0], axis="time")
    with pytest.raises(ValueError, match="needs frame_time"):
        keyposes.diagram_distance([1, 0], [1, 0], axis="seconds")
    with pytest.raises(ValueError, match="frame_time must be a finite number of seconds"):
        keyposes.diagram_distance([1, 0], [1, 0], axis="seconds", frame_time=0)
    with pytest.raises(TypeError, match="a must hold real numbers"):
        keyposes.diagram_distance(["x", "y"], [1, 0])
    with pytest.raises(ValueError, match="a must be a 1-D array"):
        keyposes.diagram_distance(np.ones((2, 2)), [1, 0])


times = st.lists(st.floats(0, 100, allow_nan=False), max_size=5).map(sorted)


@given(times, times, st.floats(0.5, 60))
def test_matching_is_optimal_and_monotone(ta, tb, max_offset):
    from keyposes.distance import monotone_matching

    ta, tb = np.array(ta), np.array(tb)
    pairs, cost = monotone_matching(ta, tb, max_offset)
    assert cost == pytest.approx(naive.match_cost_brute(ta, tb, max_offset), rel=1e-9,
                                 abs=1e-9)
    ia = [p[0] for p in pairs]
    ib = [p[1] for p in pairs]
    assert ia == sorted(set(ia)) and ib == sorted(set(ib))
    assert all(abs(ta[i] - tb[j]) <= max_offset for i, j in pairs)
    own = sum(abs(ta[i] - tb[j]) for i, j in pairs) + 0.5 * max_offset * (
        ta.size + tb.size - 2 * len(pairs))
    assert own == pytest.approx(cost, rel=1e-9, abs=1e-9)


def test_match_keyposes_of_shifted_takes():
    t = np.linspace(0, 4 * np.pi, 200)
    a = keyposes.analyze(np.column_stack([t, np.sin(t)]))
    b = keyposes.analyze(np.column_stack([t[:150], np.sin(t[:150] + 0.2)]))
    m = keyposes.match_keyposes(a, b, n=4, axis="frames", max_offset=10)
    assert m.pairs.shape == (3, 2)
    assert np.all(np.abs(m.offsets + 3.5) <= 1.5)  # b's extremes come ~3 frames earlier
    assert m.unmatched_a.tolist() == [174] and m.unmatched_b.size == 0
    ms = keyposes.match_keyposes(a, b, n=4, axis="seconds", frame_time=0.1, max_offset=1.0)
    np.testing.assert_array_equal(ms.pairs, m.pairs)
    np.testing.assert_allclose(ms.offsets, 0.1 * m.offsets)
    with pytest.raises(TypeError, match="a must be a SaliencyDiagram or an Analysis"):
        keyposes.match_keyposes(np.ones(5), b)
    with pytest.raises(ValueError, match="max_offset must be"):
        keyposes.match_keyposes(a, b, max_offset=-1)


def test_nearest_takes(rng):
    t = np.linspace(0, 4 * np.pi, 100)
    res = {f"take{i}.bvh": keyposes.analyze(np.column_stack([t[: 80 + 5 * i],
                                                              np.sin(t[: 80 + 5 * i] + s)]))
           for i, s in enumerate((0.0, 0.05, 1.5, 3.0))}
    near = keyposes.nearest_takes(res, "take0.bvh", n=3)
    assert [k for k, _ in near][0] == "take1.bvh"
    d = [v for _, v in near]
    assert d == sorted(d)
    assert d[0] == pytest.approx(keyposes.diagram_distance(res["take0.bvh"], res["take1.bvh"],
                                                           axis="normalized"))
    assert keyposes.nearest_takes(res, "0.bvh", n=1) == near[:1]  # a unique ending
    with pytest.raises(ValueError, match="take 'x.bvh' is not a take"):
        keyposes.nearest_takes(res, "x.bvh")
    with pytest.raises(ValueError, match="matches several takes"):
        keyposes.nearest_takes(res, ".bvh")
    with pytest.raises(ValueError, match="axis must be 'normalized' or 'seconds'"):
        keyposes.nearest_takes(res, "take0.bvh", axis="frames")
    # Analysis objects have no frame time: seconds were silently taken as frames.
    with pytest.raises(ValueError, match=r"axis='seconds' needs each result's frame_time "
                                         r"\(load_batch's results have it\), but 'take0.bvh' "
                                         r"\(Analysis\) has none"):
        keyposes.nearest_takes(res, "take0.bvh", axis="seconds")
    with pytest.raises(TypeError, match="take must be a key of results .*got Analysis"):
        keyposes.nearest_takes(res, res["take0.bvh"])
