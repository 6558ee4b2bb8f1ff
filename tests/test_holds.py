"""Held poses (runs of equal frames) and near-holds: the table-free exact DP stays bitwise
``salient_poses(error_table(X))`` and its work stays that of a moving take (issue 26)."""

import numpy as np
import pytest

import keyposes
from keyposes._lazy import hold_starts, lazy_salient_poses
from keyposes._prepared import hold_ends, prepare
from test_lazy import _assert_same, _on_two_threads


def _walk(rng, n, d=6):
    return np.cumsum(rng.normal(size=(n, d)), axis=0)


def _held(rng, layout, d=6):
    """Pieces of a walk ("m", n) and holds ("h", n) of its last frame (or of a first frame),
    in order."""
    parts = []
    last = rng.normal(size=d)
    for kind, n in layout:
        if kind == "m":
            piece = last + _walk(rng, n, d)
        else:
            piece = np.repeat(last[None], n, axis=0)
        parts.append(piece)
        last = piece[-1]
    return np.concatenate(parts)


LAYOUTS = {
    "start": [("h", 40), ("m", 30)],
    "middle": [("m", 25), ("h", 30), ("m", 25)],
    "end": [("m", 30), ("h", 40)],
    "several": [("h", 6), ("m", 10), ("h", 12), ("m", 3), ("h", 2), ("m", 8), ("h", 15)],
    "still": [("h", 50)],
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("error", ["interp", "line"])
def test_holds_bitwise(rng, layout, error):
    X = _held(rng, LAYOUTS[layout])
    _assert_same({"positions": X}, error=error)
    _assert_same({"positions": X}, fixed=[X.shape[0] // 2], k_max=X.shape[0] - 3, error=error)
    with _on_two_threads():
        _assert_same({"positions": X}, error=error)


@pytest.mark.parametrize("layout", ["middle", "several", "still"])
def test_holds_with_spheres_bitwise(rng, layout):
    X = _held(rng, LAYOUTS[layout], d=3)
    U = X / np.linalg.norm(X, axis=1)[:, None]  # held wherever X is
    _assert_same({"positions": X, "spheres": [U], "weights": [1.0, 2.0]})
    _assert_same({"positions": None, "spheres": [U]})


@pytest.mark.parametrize("noise", [1e-6, 1e-3])
def test_near_holds_bitwise(rng, noise):
    # a hold with noise far below the data's size: the Gram form has cancelled there and the
    # table recomputes its entries directly; the lazy DP bounds them by the direct values
    X = _held(rng, [("h", 60), ("m", 40), ("h", 30)]) * 100.0
    X[:60] += noise * rng.normal(size=(60, X.shape[1]))
    X[100:] += noise * rng.normal(size=(30, X.shape[1]))
    _assert_same({"positions": X})
    with _on_two_threads():
        _assert_same({"positions": X})


def test_an_interval_inside_a_hold_is_exactly_zero(rng):
    # the table gives it 0, its exact value (it was recomputed directly from the detrended
    # frames, O(N D) each, and came out as rounding noise)
    X = _held(rng, [("m", 20), ("h", 30), ("m", 20)]) * 1e3
    E = keyposes.error_table(X)
    inside = E[19:49, 19:49]
    assert np.all(inside[np.triu_indices(30, 1)] == 0.0)
    assert E[18, 49] > 0.0  # one moving frame past its edge is not


def test_hold_ends_and_starts():
    X = np.array([[0.0], [1.0], [1.0], [1.0], [2.0], [2.0]])
    ends = hold_ends([X])
    assert ends.tolist() == [0, 3, 3, 3, 5, 5]
    assert hold_starts(ends).tolist() == [0, 1, 1, 1, 4, 4]
    U = np.array([[1.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0]])
    assert hold_ends([X, U]).tolist() == [0, 1, 3, 3, 5, 5]  # equal in every part
    assert hold_ends([np.arange(5.0)[:, None]]) is None
    assert prepare(X).holds(1, 4).tolist() == [2, 2, 2]  # a window's own frames


def test_a_still_take_costs_no_interval_frame_evaluation():
    # every entry of a still take is 0 without evaluating a frame, and each level takes its
    # held frames as one candidate: main's code evaluated ~N^3 / 6 interval-frame triples
    n = 400
    sel = lazy_salient_poses(prepare(np.full((n, 6), 3.0)))
    assert sel.stats["triples"] == 0
    assert sel.stats["visits"] < 4 * n * n
    for k in (2, 3, 50, n):
        np.testing.assert_array_equal(sel.keyframes(k), [*range(k - 1), n - 1])


@pytest.mark.parametrize("layout", [[("h", 300), ("m", 200)], [("m", 200), ("h", 300)]])
def test_a_hold_costs_no_more_than_moving_frames(layout):
    # 500 frames with a 300-frame hold at the start or the end against 500 moving frames
    # (within 1.25x of their work, about as much):
    # main's code did 4.7x their interval-frame triples (5.3e6, most of them directly, O(D)
    # each) and, with the hold at the end, 10x their candidate visits (every held frame a
    # candidate of its own at every level)
    held = lazy_salient_poses(prepare(_held(np.random.default_rng(0), layout))).stats
    moving = lazy_salient_poses(prepare(_walk(np.random.default_rng(1), 500))).stats
    assert held["triples"] <= 1.25 * moving["triples"]
    assert held["visits"] <= 1.25 * moving["visits"]
    assert held["entries"] <= 1.25 * moving["entries"]
