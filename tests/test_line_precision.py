"""Line error with an error relative to each entry (issue 14, item 3).

The Gram form |u|^2 - <u, v>^2 / |v|^2 cancels when the distance is small next to its terms
(a short chord, a far frame); every frame that may hold an entry's maximum is recomputed from
its residual, so entries are right relative to themselves, not only to the data's extent.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import keyposes
import naive


def test_short_chord_far_frame_example():
    # E[0, 2]: frame 1 is 1e-3 from the line through frames 0 and 2 (the x axis); the Gram
    # form gave 0.0010004307 (4e-7 of the extent)
    X = np.array([[0.0, 0.0], [1.0, 1e-3], [2e-4, 0.0], [0.5, 0.3]])
    E = keyposes.error_table(X, error="line")
    ref = naive.error_table(X, error="line")
    assert E[0, 2] == pytest.approx(1e-3, rel=1e-12)
    np.testing.assert_allclose(E, ref, rtol=1e-12, atol=0.0)


# Coordinates below 1e-100 are taken as 0: their squares underflow in the reference (which
# works in file units), not in the kernels (which scale the data first), so there the
# reference is the one that is wrong (found: [1.15e-306, 0, 1.15e-306] gave E[0, 2] = 1.15e-306,
# the true distance, against the reference's 0).
COORDINATE = st.floats(-1.0, 1.0).map(lambda v: v if abs(v) > 1e-100 else 0.0)


@given(X=arrays(np.float64, st.tuples(st.integers(3, 9), st.integers(1, 3)),
                elements=COORDINATE),
       scales=arrays(np.float64, 9, elements=st.sampled_from([1e-4, 1e-2, 1.0])),
       time_weight=st.sampled_from([0.0, 0.0, 1e-3]))
def test_entries_relative_to_themselves(X, scales, time_weight):
    # frames of very different sizes about the origin: short chords next to far frames
    X = X * scales[: X.shape[0], None]
    E = keyposes.error_table(X, error="line", time_weight=time_weight)
    ref = naive.error_table(X, error="line", time_weight=time_weight)
    # relative to each entry, plus the input's own rounding moved through the line's
    # direction (ulps of the coordinates over the chord, times the frame's distance)
    ulp = 4e-16 * (np.abs(X).max() + time_weight * X.shape[0])
    chord = np.linalg.norm(X[None] - X[:, None], axis=2) + 1e-300
    far = np.abs(X).max() * 2 + time_weight * X.shape[0]
    tol = 1e-9 * ref + ulp * (1.0 + far / chord)
    assert np.all(np.abs(E - ref) <= tol), np.max(np.abs(E - ref) - tol)


def test_tiny_coordinates_keep_their_distance():
    # frames 0 and 2 coincide, so E[0, 2] is frame 1's distance to them: 1.15e-306, whose
    # square underflows; the kernels scale the data first and keep it
    X = np.array([[1.15e-306], [0.0], [1.15e-306]])
    E = keyposes.error_table(X, error="line")
    assert E[0, 2] == pytest.approx(1.15e-306, rel=1e-12)
