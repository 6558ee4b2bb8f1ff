"""analyze(): the frame numbers a curve-like object brings along."""

from types import SimpleNamespace

import numpy as np
import pytest

import keyposes


def _curve(frames):
    t = np.linspace(0, 4 * np.pi, 30)
    X = np.column_stack([t, np.sin(t), 0.3 * np.cos(3 * t)])
    return SimpleNamespace(positions=X, spheres=[], weights=None, frames=frames)


@pytest.mark.parametrize("frames", [np.arange(10, 40), np.arange(10, 40, dtype=np.uint16),
                                    np.arange(10, 40).astype(float)])
def test_whole_frame_numbers_of_any_dtype_are_kept(frames):
    res = keyposes.analyze(_curve(frames))
    assert res.frames.dtype == np.int64
    np.testing.assert_array_equal(res.frames, np.arange(10, 40))
    assert set(res.keyframes(4)) <= set(range(10, 40))


@pytest.mark.parametrize("frames, kind", [
    (np.arange(30) + 0.5, ValueError), (np.full(30, np.nan), ValueError),
    (np.full(30, 2**64 - 1, dtype=np.uint64), ValueError),
    (np.array(["a"] * 30), TypeError),  # not numbers: the wrong kind (DEVELOPING.md)
])
def test_frame_numbers_that_are_not_whole_are_refused(frames, kind):
    with pytest.raises(kind, match="the curve's frames must be .*(whole|int64)"):
        keyposes.analyze(_curve(frames))


def test_frames_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match=r"must be 30 frame numbers, got shape \(29,\)"):
        keyposes.analyze(_curve(np.arange(29)))


@pytest.mark.parametrize("kw", [
    {"positions": np.zeros((30, 3))},                                     # a still take
    {"positions": np.full((30, 3), 20.984773474856407)},  # detrending leaves ~1e-31 noise
    {"positions": 1e4 + np.arange(30.0)[:, None] * [0.1, -0.3, 0.7]},     # a steady drift
    {"positions": np.arange(30.0)[:, None] * [1.0, -2.0, 0.5]},
    {"positions": None, "spheres": [np.tile([0.0, 3.0, 0.0], (30, 1))]},  # a still locator
    {"positions": _curve(None).positions, "weights": [0.0]},              # nothing weighed
    {"positions": np.zeros((30, 3)), "fixed": [12]},
    {"positions": np.zeros((30, 3)), "method": "banded", "band": 8, "uncertified": True},
])
def test_a_take_whose_every_error_is_zero_is_said_to_have_no_salient_frame(kw):
    with pytest.warns(UserWarning, match=r"every C_k is 0 \(up to rounding\): the curve never "
                                         "leaves the line between its end poses") as caught:
        res = keyposes.analyze(**kw)
    assert len(caught) == 1 and res.still
    assert np.max(res.selections.errors[res.selections.ks]) < 1e-8  # ulps of 1e4 at most


def test_a_moving_take_gets_no_still_warning():
    import warnings

    X = _curve(None).positions
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not keyposes.analyze(X).still
        assert not keyposes.analyze(X, weights=[1e-300]).still  # tiny but not 0: measured
        keyposes.analyze(np.vstack([np.zeros((29, 3)), np.ones((1, 3))]))
        keyposes.analyze(1e4 + 1e-6 * X)  # a motion of 1e-10 of its offset is a motion
        t = np.linspace(0, 2, 30)[:, None] ** 2  # a turn that speeds up (slerp misses it)
        keyposes.analyze(None, spheres=[np.hstack([np.cos(t), np.sin(t), 0 * t])],
                         weights=[2.0])


def test_the_repr_of_an_analysis_is_one_short_line():
    res = keyposes.analyze(_curve(np.arange(10, 40)))
    text = repr(res)
    assert "\n" not in text and len(text) < 200  # not the dataclass's 30 frame numbers
    assert text.startswith("Analysis(method='exact', n_frames=30, frames=10..39, selections="
                           "Selections(n_frames=30, k_max=30), diagram=SaliencyDiagram(")
