"""Curves from animations: translation part, rotation locators, options and errors."""

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

import keyposes
from keyposes._sample import sample
from keyposes.curve import (
    DEFAULT_RADIUS_FRACTION,
    Curve,
    curve_from_animation,
    locator_positions,
)
from keyposes.io.bvh import parse_bvh


def make_anim(rows, head_channels="Xrotation Yrotation Zrotation", frame_time="0.04"):
    """Hips (6 channels) -> Neck (static) -> Head (3 rotation channels) -> End Site."""
    text = f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Neck
  {{
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {{
      OFFSET 0 2 0
      CHANNELS 3 {head_channels}
      End Site
      {{
        OFFSET 0 3 0
      }}
    }}
  }}
}}
MOTION
Frames: {len(rows)}
Frame Time: {frame_time}
"""
    text += "\n".join(" ".join(str(v) for v in r) for r in rows) + "\n"
    return parse_bvh(text.encode())


def nod_rows(n=41, amplitude=40.0, axis=0):
    """Still body, head rotating about one local axis (0 = x: a nod)."""
    rows = []
    for f in range(n):
        head = [0.0, 0.0, 0.0]
        head[axis] = amplitude * np.sin(2 * np.pi * f / (n - 1))
        rows.append([1, 2, 3, 0, 0, 0, 0, 0, 0, *head])
    return rows


@pytest.fixture(scope="module")
def jumps():
    return sample("jumps")


def test_translation_part_is_global_positions_concatenated(jumps):
    c = curve_from_animation(jumps, mode="translation")
    assert c.positions.shape == (2752, 93) and c.spheres == []
    assert c.positions.dtype == np.float64 and c.positions.flags.c_contiguous
    np.testing.assert_array_equal(c.positions, jumps.positions.reshape(2752, 93))
    np.testing.assert_array_equal(c.frames, np.arange(2752))
    np.testing.assert_array_equal(c.weights, [1.0])
    sel = curve_from_animation(jumps, joints=["Head", "Hips"], mode="translation")
    np.testing.assert_array_equal(
        sel.positions, np.hstack([jumps.positions[:, 16], jumps.positions[:, 0]])
    )
    assert sel.labels == ("positions",)


def test_frame_range_keeps_file_frame_numbers(jumps):
    c = curve_from_animation(jumps, joints="Head", mode="both", start=100, stop=200, step=7)
    np.testing.assert_array_equal(c.frames, np.arange(100, 200, 7))
    np.testing.assert_array_equal(c.positions, jumps.positions[100:200:7, 16])
    head = jumps.joint_index("Head")
    expected = locator_positions(jumps, "Head", [1, 0, 0], frames=c.frames)
    r = DEFAULT_RADIUS_FRACTION * jumps.size()
    np.testing.assert_allclose(c.spheres[0], r * expected, atol=1e-12)
    assert head == 16 and c.n_frames == 15


def test_default_locators_two_orthogonal_of_radius_r(jumps):
    c = curve_from_animation(jumps, rotation_joints=["Head", "LeftHand", "RightFoot"], step=5)
    r = DEFAULT_RADIUS_FRACTION * jumps.size()
    assert len(c.spheres) == 6 and c.n_parts == 7
    assert c.labels[1:3] == ("Head locator x", "Head locator y")
    np.testing.assert_array_equal(c.weights, np.ones(7))
    for s in c.spheres:
        np.testing.assert_allclose(np.linalg.norm(s, axis=1), r, rtol=1e-12)
    for a, b in zip(c.spheres[0::2], c.spheres[1::2], strict=True):
        np.testing.assert_allclose(np.einsum("ij,ij->i", a, b), 0.0, atol=1e-12 * r * r)
    # The locator is the joint's global rotation applied to the local offset.
    head = jumps.joint_index("Head")
    q = jumps.rotations[::5, head]
    x, y, z, w = q.T
    first_column = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)])
    np.testing.assert_allclose(c.spheres[0], r * first_column.T, atol=1e-12)


def test_explicit_radius_random_and_array_locators(jumps):
    c = curve_from_animation(jumps, joints=["Head"], mode="rotation", radius=3.0, step=10)
    assert c.positions is None and len(c.spheres) == 2
    for s in c.spheres:
        np.testing.assert_allclose(np.linalg.norm(s, axis=1), 3.0, rtol=1e-12)
    r1 = curve_from_animation(jumps, joints="Head", locators="random", seed=1, radius=2.0)
    r2 = curve_from_animation(jumps, joints="Head", locators="random", seed=1, radius=2.0)
    r3 = curve_from_animation(jumps, joints="Head", locators="random", seed=2, radius=2.0)
    assert len(r1.spheres) == 1 and r1.labels[1] == "Head locator random"
    np.testing.assert_array_equal(r1.spheres[0], r2.spheres[0])
    assert not np.allclose(r1.spheres[0], r3.spheres[0])
    np.testing.assert_allclose(np.linalg.norm(r1.spheres[0], axis=1), 2.0, rtol=1e-12)
    arr = curve_from_animation(jumps, joints="Head", locators=[[0, 0, 5.0]], mode="rotation")
    np.testing.assert_allclose(np.linalg.norm(arr.spheres[0], axis=1), 5.0, rtol=1e-12)
    np.testing.assert_allclose(arr.spheres[0], locator_positions(jumps, "Head", [0, 0, 5.0]))


def test_weights(jumps):
    c = curve_from_animation(
        jumps, joints=["Head", "Hips"], translation_weight=2.0, rotation_weight=0.5, step=50
    )
    np.testing.assert_array_equal(c.weights, [2.0, 0.5, 0.5, 0.5, 0.5])
    c = curve_from_animation(jumps, joints=["Head"], mode="rotation", rotation_weight=3, step=50)
    np.testing.assert_array_equal(c.weights, [3.0, 3.0])


def test_two_orthogonal_locators_see_rotation_about_either_offset_axis():
    for axis, blind in [(0, 0), (1, 1)]:  # rotation about local x: locator x sees nothing
        anim = make_anim(nod_rows(axis=axis))
        c = curve_from_animation(anim, joints=["Head"], mode="rotation", radius=1.0)
        moved = [np.ptp(s, axis=0).max() for s in c.spheres]
        assert moved[blind] < 1e-12
        assert moved[1 - blind] > 0.5
    # A rotation about z moves both.
    anim = make_anim(nod_rows(axis=2))
    c = curve_from_animation(anim, joints=["Head"], mode="rotation", radius=1.0)
    assert min(np.ptp(s, axis=0).max() for s in c.spheres) > 0.5


def test_head_nod_moves_locators_but_not_the_head_position():
    anim = make_anim(nod_rows())
    trans = curve_from_animation(anim, joints=["Head"], mode="translation")
    assert np.ptp(trans.positions, axis=0).max() == 0.0
    rot = curve_from_animation(anim, joints=["Head"], mode="rotation")
    assert max(np.ptp(s, axis=0).max() for s in rot.spheres) > 0.1


def test_head_nod_error_tables():
    errors = pytest.importorskip("keyposes.errors", reason="core engine not available yet")
    anim = make_anim(nod_rows())
    trans = curve_from_animation(anim, joints=["Head"], mode="translation")
    rot = curve_from_animation(anim, joints=["Head"], mode="rotation")
    both = curve_from_animation(anim, joints=["Head"], mode="both")
    e_trans = errors.error_table(trans)
    e_rot = errors.error_table(rot)
    e_both = errors.error_table(both)
    assert e_trans.shape == e_rot.shape == (41, 41)
    np.testing.assert_array_equal(e_trans, 0.0)
    assert e_rot.max() > 0.1 * DEFAULT_RADIUS_FRACTION
    np.testing.assert_allclose(e_both, e_rot, rtol=1e-9, atol=1e-12)
    # Plain arrays give the same table as the Curve.
    np.testing.assert_allclose(
        errors.error_table(None, rot.spheres, weights=rot.weights), e_rot, rtol=1e-12
    )


def test_analyze_accepts_a_curve():
    keyposes = pytest.importorskip("keyposes", reason="core engine not available yet")
    if not hasattr(keyposes, "analyze"):
        pytest.skip("core engine not available yet")
    anim = make_anim(nod_rows())
    # the head turns in place: its locators move (its position alone is a still take)
    c = curve_from_animation(anim, mode="rotation", rotation_joints=["Head"], start=1, step=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = keyposes.analyze(c)
    np.testing.assert_array_equal(res.frames, np.arange(1, 41, 2))
    assert set(res.keyposes(3)) <= set(c.frames)


def test_unknown_joint_suggests_close_names(jumps):
    with pytest.raises(ValueError, match=r"joints must name a joint of the animation, got "
                       r"'head'; did you mean 'Head'"):
        curve_from_animation(jumps, joints=["head"])
    with pytest.raises(ValueError, match=r"rotation_joints must .*'LeftHnd'.*'LeftHand'"):
        curve_from_animation(jumps, rotation_joints=["LeftHnd"])
    with pytest.raises(ValueError, match="must name a joint of the animation, got 'Xyzzy'$"):
        curve_from_animation(jumps, joints=["Xyzzy"])
    with pytest.raises(ValueError, match="did you mean 'Head'"):
        jumps.joint_index("Haed")
    with pytest.raises(ValueError, match="out of range"):
        curve_from_animation(jumps, joints=[31])
    assert curve_from_animation(jumps, joints=[-1], mode="translation").positions.shape == (
        2752,
        3,
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mode": "rotations"}, "mode"),
        ({"start": -1}, "start"),
        ({"start": 2752}, "start"),
        ({"stop": 0}, "stop"),
        ({"stop": 2753}, "stop"),
        ({"step": 0}, "step"),
        ({"step": 1.5}, "step"),
        ({"start": 10, "stop": 11}, "at least 2"),
        ({"translation_weight": -1}, "translation_weight"),
        ({"rotation_weight": float("nan")}, "rotation_weight"),
        ({"radius": 0}, "radius"),
        ({"locators": "three"}, "locators"),
        ({"locators": [[0, 0, 0]]}, "locators"),
        ({"locators": [[1, 0]]}, "locators"),
        ({"locators": [[1, 0, 0]], "radius": 2.0}, "radius"),
        ({"seed": 3}, "seed"),
        ({"joints": []}, "joints"),
        ({"joints": ["Head", "Head"]}, "twice"),
        ({"mode": "translation", "rotation_joints": ["Head"]}, "rotation_joints"),
    ],
)
def test_bad_arguments(jumps, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        curve_from_animation(jumps, **kwargs)


def test_not_an_animation():
    with pytest.raises(TypeError, match="anim"):
        curve_from_animation(np.zeros((3, 3)))


def test_curve_validation():
    s = np.tile([0.0, 0.0, 2.0], (4, 1))
    c = Curve(np.arange(8).reshape(4, 2), [s], frames=np.arange(10, 14))
    assert c.positions.dtype == np.float64 and c.n_frames == 4 and c.n_parts == 2
    assert c.labels == ("positions", "sphere 0") and "4 frames" in repr(c)
    assert Curve(None, [s]).positions is None
    with pytest.raises(ValueError, match="spheres\\[0\\] must have rows of one constant norm"):
        Curve(None, [s * np.arange(1, 5)[:, None]])
    with pytest.raises(ValueError, match="spheres\\[0\\] must have 3 rows"):
        Curve(np.zeros((3, 2)), [s])
    with pytest.raises(ValueError, match="weights must be 2 weights"):
        Curve(np.zeros((4, 2)), [s], weights=[1.0])
    with pytest.raises(ValueError, match="non-negative"):
        Curve(np.zeros((4, 2)), [s], weights=[1.0, -1.0])
    with pytest.raises(ValueError, match="neither"):
        Curve()
    with pytest.raises(ValueError, match="finite"):
        Curve(np.full((4, 2), np.nan))
    with pytest.raises(TypeError, match="positions"):
        Curve(np.zeros((4, 2), dtype=complex))
    with pytest.raises(ValueError, match="frames"):
        Curve(np.zeros((4, 2)), frames=[0.5, 1, 2, 3])
    with pytest.raises(TypeError, match="wrap it in a list"):
        Curve(None, s)


@pytest.mark.parametrize("r", [1e-300, 1e-200, 1e-160, 1e160, 1e200, 1e300])
def test_curve_accepts_any_finite_positive_radius(r):
    # norms are taken after a power-of-two rescale: r^2 neither underflows nor overflows
    c = Curve(None, [np.tile([r, 0.0, 0.0], (5, 1)), np.tile([0.0, 0.6 * r, 0.8 * r], (5, 1))])
    assert len(c.spheres) == 2


def test_curve_and_error_table_share_the_radius_tolerance():
    # one constant (SPHERE_RTOL) for both: 5e-5 is accepted by both, 2e-4 refused by both
    from keyposes import error_table
    from keyposes._validation import SPHERE_RTOL

    assert SPHERE_RTOL == 1e-4
    t = np.linspace(0, 2, 6)
    U = np.column_stack([np.cos(t), np.sin(t), 0 * t])
    ok, bad = U.copy(), U.copy()
    ok[2] *= 1 + 5e-5
    bad[2] *= 1 + 2e-4
    Curve(None, [ok])
    error_table(None, [ok])
    for f in (lambda: Curve(None, [bad]), lambda: error_table(None, [bad])):
        with pytest.raises(ValueError, match=r"spheres\[0\] must have rows of one constant norm"
                           r".*relative variation of 0\.0002"):
            f()


def test_curve_zero_row_names_the_frame():
    s = np.tile([0.0, 0.0, 2.0], (4, 1))
    s[2] = 0.0
    with pytest.raises(ValueError, match=r"spheres\[0\].*zero row \(radius 0\) at frame 2"):
        Curve(None, [s])


def test_curve_spheres_none_is_no_spheres():
    c = Curve(np.zeros((4, 2)), None)
    assert c.spheres == [] and c.n_parts == 1
    with pytest.raises(ValueError, match="neither"):
        Curve(None, None)


@pytest.mark.parametrize("r", [1e-200, 1e200])
def test_extreme_locator_radius(jumps, r):
    # the radius scales the rotation part's errors exactly, however large or small
    kw = dict(mode="rotation", rotation_joints=["Head"], stop=40)
    from keyposes import error_table

    E = error_table(curve_from_animation(jumps, radius=1.0, **kw))
    F = error_table(curve_from_animation(jumps, radius=r, **kw))
    assert E.max() > 0
    np.testing.assert_allclose(F / r, E, rtol=1e-12, atol=1e-15 * E.max())


@pytest.mark.parametrize(
    "seed, exc", [("x", TypeError), (-1, ValueError), (1.5, TypeError), (True, TypeError)]
)
def test_bad_seed_names_seed(jumps, seed, exc):
    with pytest.raises(exc, match="seed"):
        curve_from_animation(jumps, locators="random", seed=seed, stop=10)
    assert len(curve_from_animation(jumps, locators="random", seed=np.int64(3), stop=10).spheres)


def test_curve_frames_are_integers_never_truncated():
    from keyposes._validation import check_frame_numbers

    s = np.tile([0.0, 0.0, 2.0], (3, 1))
    for bad in ([0.5, 1.5, 2.5], [0.0, np.nan, 2.0], [True, False, True], [0, 1],
                np.array([0, 1, 2**63], dtype=np.uint64), ["a", "b", "c"]):
        kind = TypeError if np.asarray(bad).dtype.kind in "bU" else ValueError  # DEVELOPING.md
        with pytest.raises(kind, match="frames must be "):
            Curve(None, [s], frames=bad)
        with pytest.raises(kind, match="frames must be "):
            check_frame_numbers(bad, 3)
    for bad, words in (([2, 1, 0], "frame numbers that increase from row to row .*got 2 then "
                                   "1 at rows 0 and 1"),
                       ([0, 0, 0], "frame numbers that increase .*got 0 then 0"),
                       ([4, 6, 5], "frame numbers that increase .*6 then 5"),
                       ([-2, -1, 0], "the file's frame numbers, 0 or more, got -2")):
        with pytest.raises(ValueError, match="frames must be " + words):
            Curve(None, [s], frames=bad)
        with pytest.raises(ValueError, match="the curve's frames must be " + words):
            keyposes.analyze(SimpleNamespace(positions=None, spheres=[s], weights=None,
                                             frames=np.array(bad)))
    assert Curve(None, [s], frames=np.array([4, 5, 6], dtype=np.uint8)).frames.dtype == np.int64
    np.testing.assert_array_equal(Curve(None, [s], frames=[4.0, 5.0, 6.0]).frames, [4, 5, 6])


def test_locator_positions_frames_are_checked(jumps):
    """frames are the animation's file frame numbers, in any order, repeats allowed; out of
    range, fractional or nested ones are a ValueError naming frames (was IndexError)."""
    full = locator_positions(jumps, "Head", [1, 0, 0])
    some = locator_positions(jumps, "Head", [1, 0, 0], frames=[5, 2, 5, 2751])
    np.testing.assert_array_equal(some, full[[5, 2, 5, 2751]])
    np.testing.assert_array_equal(locator_positions(jumps, "Head", [1, 0, 0], frames=[3.0]),
                                  full[[3]])
    for bad, msg in (([2752], "frames of the animation, 0..2751, got 2752"), ([-1], "got -1"),
                     ([1.5], "whole file frame numbers"), ([[1, 2]], "flat sequence")):
        with pytest.raises(ValueError, match=msg):
            locator_positions(jumps, "Head", [1, 0, 0], frames=bad)
