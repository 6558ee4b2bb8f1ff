"""The skeleton playback error (slerp of local rotations, lerp of the root, forward kinematics)
against tests/naive.py, from arrays and from an Animation, and its bad input."""

from __future__ import annotations

import numpy as np
import pytest

import keyposes
import naive

PARENTS = np.array([-1, 0, 1, 2, 1, 4])


def _motion(rng, n=12, n_j=6, step=0.2):
    """Smooth random local quaternions (with sign flips), a wandering root, offsets."""
    q = np.cumsum(step * rng.standard_normal((n, n_j, 4)), axis=0) + [0, 0, 0, 1.0]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q[3] *= -1  # the same rotations in the other sign
    q[7, 2] *= -1
    root = np.cumsum(rng.standard_normal((n, 3)), axis=0)
    off = rng.standard_normal((n_j, 3))
    return q, root, off


@pytest.mark.parametrize("interval", ["max", "mean"])
@pytest.mark.parametrize("joints", ["norm", "mean", "sum"])
def test_table_matches_naive(rng, interval, joints):
    q, root, off = _motion(rng)
    E = keyposes.skeleton_error_table(q, root, off, PARENTS, interval=interval, joints=joints)
    ref = naive.skeleton_error_table(q, root, off, PARENTS, interval=interval, joints=joints)
    assert np.allclose(E, ref, rtol=1e-12, atol=1e-12 * ref.max())
    assert ref.max() > 1.0  # the data moves: not a table of zeros


def test_quaternion_sign_and_scale_do_not_matter(rng):
    q, root, off = _motion(rng)
    E = keyposes.skeleton_error_table(q, root, off, PARENTS)
    flipped = q * rng.choice([-1.0, 1.0], size=q.shape[:2])[..., None] * 3.0
    assert np.allclose(keyposes.skeleton_error_table(flipped, root, off, PARENTS), E,
                       atol=1e-12)


def test_tiny_and_zero_rotations_are_lerped(rng):
    """Equal keys (angle 0) and keys 1e-12 apart: no division by sin(0), errors ~0."""
    q, root, off = _motion(rng)
    q[:] = q[0]
    q[5:, 1] = q[0, 1] + 1e-12
    root[:] = np.linspace(0, 1, q.shape[0])[:, None]
    E = keyposes.skeleton_error_table(q, root, off, PARENTS)
    assert np.isfinite(E).all() and E.max() < 1e-9


def test_scalar_first(rng):
    q, root, off = _motion(rng)
    E = keyposes.skeleton_error_table(q, root, off, PARENTS)
    wxyz = q[..., [3, 0, 1, 2]]
    assert np.allclose(keyposes.skeleton_error_table(wxyz, root, off, PARENTS,
                                                     scalar_first=True), E, atol=1e-12)


def test_animation_matches_its_arrays():
    """From an Animation: its local rotations (from the global ones), root, offsets; the
    rebuilt real positions are the file's."""
    anim = keyposes.sample("jumps").with_motion(keyposes.sample("jumps").motion[:40:2])
    E = keyposes.skeleton_error_table(anim)
    from keyposes.skeleton import skeleton_parts

    lq, root, skel = skeleton_parts(anim)
    ref = naive.skeleton_error_table(lq, root, skel.offsets, skel.parents)
    assert np.allclose(E, ref, rtol=1e-10, atol=1e-10 * ref.max())
    fk = np.array([naive.skeleton_fk(lq[f].tolist(), root[f].tolist(), skel.offsets.tolist(),
                                     skel.parents.tolist()) for f in range(lq.shape[0])])
    assert np.allclose(fk, anim.positions, atol=1e-9)


def test_playback_errors_agree_with_the_table(rng):
    q, root, off = _motion(rng)
    keys = [0, 4, 5, 11]
    d = keyposes.skeleton_playback_errors(q, keys, root, off, PARENTS)
    assert d.shape == (12, 6) and (d[keys] == 0).all()
    E = keyposes.skeleton_error_table(q, root, off, PARENTS)
    for a, b in ((0, 4), (5, 11)):
        assert np.isclose(np.sqrt((d[a + 1 : b] ** 2).sum(axis=1)).max(), E[a, b], rtol=1e-12)


def test_salient_poses_on_it(rng):
    q, root, off = _motion(rng)
    sel = keyposes.salient_poses(keyposes.skeleton_error_table(q, root, off, PARENTS))
    ref_C, _ = naive.salient_poses_dp(naive.skeleton_error_table(q, root, off, PARENTS))
    assert np.allclose(sel.errors[2:], ref_C[2:], rtol=1e-12)


def test_zero_quaternion_names_frame_and_joint(rng):
    q, root, off = _motion(rng)
    q[4, 2] = 0
    with pytest.raises(ValueError, match="frame 4, joint 2 has length 0"):
        keyposes.skeleton_error_table(q, root, off, PARENTS)


@pytest.mark.parametrize(("parents", "match"), [
    ([0, 0, 1, 2, 1, 4], r"parents\[0\] = 0"),
    ([-1, 0, 1, -1, 1, 4], "joint 3 is a second root"),
    ([-1, 0, 1, 3, 1, 4], "joint 3's parent is 3, its own parent"),
    ([-1, 0, 5, 2, 1, 4], "joint 2's parent is 5, a later joint"),
    ([-1, 0, 1, 2, 1, 9], "joint 5's parent is 9, not a joint"),
    ([-1, 0, 1], "one parent index per joint"),
])
def test_parents_that_are_no_tree(rng, parents, match):
    q, root, off = _motion(rng)
    with pytest.raises(ValueError, match=match):
        keyposes.skeleton_error_table(q, root, off, parents)


def test_other_bad_input(rng):
    q, root, off = _motion(rng)
    with pytest.raises(ValueError, match="interval must be one of"):
        keyposes.skeleton_error_table(q, root, off, PARENTS, interval="median")
    with pytest.raises(ValueError, match=r"shape \(N, J, 4\)"):
        keyposes.skeleton_error_table(q[..., :3], root, off, PARENTS)
    with pytest.raises(ValueError, match=r"root_positions must have shape \(N, 3\)"):
        keyposes.skeleton_error_table(q, root[:5], off, PARENTS)
    with pytest.raises(ValueError, match="offsets must be finite; joint 2"):
        keyposes.skeleton_error_table(q, root, np.where(np.arange(6)[:, None] == 2, np.nan,
                                                        off), PARENTS)
    bad = q.copy()
    bad[3, 1, 0] = np.nan
    with pytest.raises(ValueError, match="frame 3, joint 1"):
        keyposes.skeleton_error_table(bad, root, off, PARENTS)
    with pytest.raises(TypeError, match="offsets and parents must be given"):
        keyposes.skeleton_error_table(q, root)
    with pytest.raises(ValueError, match="must start at frame 0"):
        keyposes.skeleton_playback_errors(q, [1, 11], root, off, PARENTS)
