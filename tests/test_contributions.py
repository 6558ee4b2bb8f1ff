"""joint_shares against naive.joint_shares; joint_offsets on shifted joints and the sample."""

import numpy as np
import pytest

import keyposes
import naive


def test_joint_shares_match_naive(rng):
    n = 40
    X = np.cumsum(rng.normal(size=(n, 9)), axis=0)
    sph = [np.tile([0.0, 0.0, 2.0], (n, 1))]
    ang = np.cumsum(rng.normal(scale=0.2, size=n))
    sph.append(np.column_stack([np.cos(ang), np.sin(ang), 0 * ang]) * 1.5)
    curve = keyposes.Curve(X, sph, weights=[1.0, 0.7, 2.0])
    res = keyposes.analyze(curve)
    frames = res.diagram.keyposes(5)
    got = keyposes.joint_shares(res.selections, curve, frames, names=["a", "b", "c"])
    sets = {int(k): res.selections.keyframes(int(k)).tolist() for k in res.selections.ks}
    ref = naive.joint_shares(X, sph, [1.0, 0.7, 2.0], sets, frames.tolist())
    np.testing.assert_allclose(got.shares, ref, rtol=1e-7, atol=1e-12)
    assert got.names == ("a", "b", "c", "sphere 0", "sphere 1")
    np.testing.assert_allclose(got.shares.sum(axis=1), 1.0)
    assert got.frames.tolist() == frames.tolist()
    assert np.all(got.n_sets > 0)


def test_the_moving_joint_drives_the_pose():
    t = np.linspace(0, 2 * np.pi, 60)
    still = np.zeros_like(t)
    X = np.column_stack([t, np.sin(t), still, still, still, still, 0.2 * t, still, still])
    res = keyposes.analyze(X)
    s = keyposes.joint_shares(res.selections, X, res.keyposes(2), names=["hand", "hip", "x"])
    assert [s.top(i, 1)[0][0] for i in range(2)] == ["hand", "hand"]
    assert s.shares[:, 1:].max() < 1e-20  # the others follow lines: no residual


def test_joint_shares_bad_input(rng):
    X = np.cumsum(rng.normal(size=(12, 6)), axis=0)
    res = keyposes.analyze(X)
    with pytest.raises(ValueError, match="names must name the position part's 6 columns"):
        keyposes.joint_shares(res.selections, X, [3], names=["a", "b", "c", "d"])
    with pytest.raises(ValueError, match="frames must lie in 0..11"):
        keyposes.joint_shares(res.selections, X, [12])
    with pytest.raises(ValueError, match="curve must have the selections' 12 frames"):
        keyposes.joint_shares(res.selections, X[:8], [3])
    with pytest.raises(TypeError, match="names must be a sequence of str"):
        keyposes.joint_shares(res.selections, X, [3], names="a")
    s = keyposes.joint_shares(res.selections, X, [0])  # an end: never an inner keyframe
    assert np.isnan(s.shares).all() and s.n_sets.tolist() == [0]


def test_joint_offsets_on_the_sample():
    anim = keyposes.sample("jumps")
    body = keyposes.analyze(keyposes.curve_from_animation(anim, mode="translation", step=8,
                                                          stop=1200))
    off = keyposes.joint_offsets(anim, body, joints=["Hips", "Head"], n=4, max_offset=24)
    assert off.names == ("Hips", "Head")
    assert off.offsets.shape == (2, 4) and off.diagrams.shape == (2, body.frames.size)
    finite = off.offsets[np.isfinite(off.offsets)]
    assert finite.size and np.all(np.abs(finite) <= 24) and np.all(finite % 8 == 0)
    np.testing.assert_allclose(off.diagrams.sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="joints must name a joint of the animation, got 'Hed'"):
        keyposes.joint_offsets(anim, body, joints=["Hed"])


def test_the_wrong_objects_get_a_type_error_that_names_the_parameter():
    t = np.linspace(0, 2 * np.pi, 30)
    X = np.column_stack([t, np.sin(t), 0 * t])
    res = keyposes.analyze(X)
    for bad, tail in ((res, "got Analysis; pass its .selections"),
                      (res.diagram, "got SaliencyDiagram"), (None, "got NoneType")):
        with pytest.raises(TypeError, match=r"selections must be Selections \(from "
                                            r"salient_poses.*\), " + tail):
            keyposes.joint_shares(bad, X, [7])
        with pytest.raises(TypeError, match=r"selections must be Selections .*" + tail):
            keyposes.keyframe_gains(bad, 3, curve=X)
    anim = keyposes.sample("jumps")
    body = keyposes.analyze(keyposes.curve_from_animation(anim, step=50, mode="translation"))
    with pytest.raises(TypeError, match=r"anim must be an Animation \(from keyposes.load_bvh"
                                        r"\), got Analysis"):
        keyposes.joint_offsets(body, body)
    with pytest.raises(TypeError, match=r"body must be an Analysis .*, got Selections"):
        keyposes.joint_offsets(anim, body.selections)
