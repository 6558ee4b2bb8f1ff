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
    with pytest.raises(kind, match="the curve's frames: .*(whole|int64)"):
        keyposes.analyze(_curve(frames))


def test_frames_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match=r"expected 30 frame numbers, got shape \(29,\)"):
        keyposes.analyze(_curve(np.arange(29)))
