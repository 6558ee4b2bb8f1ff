"""keyposes.locators_from_rotations: rotation locators from Rotations or quaternion arrays."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import keyposes

N = 40


@pytest.fixture(scope="module")
def rots():
    return Rotation.random(N * 3, random_state=3)


def test_matches_the_matrix_path(rots):
    """L(f) = R(f) o, against scipy's rotation matrices, for orthogonal and given offsets."""
    U = keyposes.locators_from_rotations(rots, radius=2.5)
    M = rots.as_matrix()
    assert len(U) == 2
    for u, o in zip(U, 2.5 * np.eye(3)[:2], strict=True):
        assert u.shape == (N * 3, 3) and u.dtype == np.float64 and u.flags.c_contiguous
        np.testing.assert_allclose(u, M @ o, rtol=0, atol=1e-12)
    offs = np.array([[0.0, 0.0, 3.0], [1.0, -1.0, 0.5]])
    V = keyposes.locators_from_rotations(rots, locators=offs)
    for v, o in zip(V, offs, strict=True):
        np.testing.assert_allclose(v, M @ o, rtol=0, atol=1e-12)


def test_several_joints_and_quaternion_layouts(rots):
    """A sequence of Rotations, (N, J, 4) scalar-last and scalar-first arrays agree, joint by
    joint then offset by offset; unnormalised quaternions are normalised."""
    parts = [rots[:N], rots[N:2 * N], rots[2 * N:]]
    from_rot = keyposes.locators_from_rotations(parts, radius=0.5)
    q = np.stack([r.as_quat() for r in parts], axis=1)  # (N, 3, 4)
    from_q = keyposes.locators_from_rotations(7.0 * q, radius=0.5)
    from_wxyz = keyposes.locators_from_rotations(q[..., [3, 0, 1, 2]], radius=0.5,
                                                 scalar_first=True)
    assert len(from_rot) == len(from_q) == len(from_wxyz) == 6
    for a, b, c in zip(from_rot, from_q, from_wxyz, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
        np.testing.assert_allclose(a, c, atol=1e-12)
    for j, r in enumerate(parts):  # joint j's two locators come before joint j + 1's
        np.testing.assert_allclose(from_rot[2 * j + 1], r.as_matrix() @ [0, 0.5, 0],
                                   atol=1e-12)


def test_same_spheres_as_curve_from_animation():
    anim = keyposes.sample("jumps")
    joints = ["Head", "LeftHand"]
    c = keyposes.curve_from_animation(anim, mode="rotation", rotation_joints=joints,
                                      radius=3.0, stop=200)
    idx = [list(anim.names).index(j) for j in joints]
    U = keyposes.locators_from_rotations(anim.rotations[:200, idx], radius=3.0)
    assert len(U) == len(c.spheres) == 4
    for u, s in zip(U, c.spheres, strict=True):  # to rounding: the quaternions are normalised
        np.testing.assert_allclose(u, s, rtol=0, atol=1e-13)
    rnd = keyposes.locators_from_rotations(anim.rotations[:200, idx], locators="random",
                                           seed=5)
    c_rnd = keyposes.curve_from_animation(anim, mode="rotation", rotation_joints=joints,
                                          locators="random", seed=5, radius=1.0, stop=200)
    for u, s in zip(rnd, c_rnd.spheres, strict=True):
        np.testing.assert_allclose(u, s, rtol=0, atol=1e-13)


def test_the_locators_find_where_a_turn_stops():
    """A turn that holds still in the middle: the hold's ends are the optimal 4-set, exact."""
    angle = np.concatenate([np.linspace(0, 60, 30), np.full(20, 60.0), np.linspace(60, 120, 30)])
    U = keyposes.locators_from_rotations(Rotation.from_euler("x", angle[:, None], degrees=True))
    sel = keyposes.salient_poses(keyposes.error_table(None, U))
    assert sel.keyframes(4).tolist() == [0, 29, 50, 79]  # 29..50 hold 60 degrees
    assert sel.error(4) < 1e-9


@pytest.mark.parametrize(("rotations", "kwargs", "error", "match"), [
    ("abc", {}, TypeError, "rotations must hold real numbers"),
    (np.ones((5, 3)), {}, ValueError, r"shape \(N, 4\) or \(N, J, 4\), got shape \(5, 3\)"),
    (np.ones(4), {}, ValueError, r"got shape \(4,\)"),
    (np.ones((1, 4)), {}, ValueError, "at least 2 frames, got 1"),
    (np.zeros((3, 4)), {}, ValueError, "non-zero quaternions, got a zero one at frame 0"),
    (np.full((3, 4), np.nan), {}, ValueError, "rotations must be finite"),
    (Rotation.identity(), {}, ValueError, "one rotation per frame"),
    ([Rotation.identity(3), Rotation.identity(4)], {}, ValueError, r"lengths \[3, 4\]"),
    ([Rotation.identity(3), np.ones((3, 4))], {}, TypeError, "mixes them"),
    (Rotation.identity(3), {"scalar_first": True}, ValueError, "quaternion arrays only"),
    (np.ones((3, 4)), {"scalar_first": 1}, TypeError, "scalar_first must be True or False"),
    (np.ones((3, 4)), {"radius": -1.0}, ValueError, "radius"),
    (np.ones((3, 4)), {"radius": "big"}, TypeError, "radius"),
    (np.ones((3, 4)), {"locators": "spiral"}, ValueError, "locators"),
    (np.ones((3, 4)), {"locators": np.ones((2, 3)), "radius": 2.0}, ValueError, "radius"),
    (np.ones((3, 4)), {"seed": 3}, ValueError, "seed must be None unless locators='random'"),
])
def test_bad_input_is_named(rotations, kwargs, error, match):
    with pytest.raises(error, match=match):
        keyposes.locators_from_rotations(rotations, **kwargs)
