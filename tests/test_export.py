"""Export of a reduction: BVH (round trip through load_bvh), keys JSON, glTF binary (read back
with pygltflib, its CUBICSPLINE samplers evaluated here by the glTF spec's formula and pushed
through an independent node-tree forward kinematics)."""

import gzip
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import keyposes
from keyposes.io.bvh_write import format_bvh, write_bvh
from keyposes.io.keys_json import keys_dict, write_keys_json

pytestmark = pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")


@pytest.fixture(scope="module")
def jumps():
    return keyposes.sample("jumps")


@pytest.fixture(scope="module")
def reduction(jumps):
    keys = np.linspace(0, 2751, 90).astype(int)
    return keyposes.reduce(jumps, keys, tangents="broken")


# --- BVH -------------------------------------------------------------------------------------


def test_bvh_round_trip_is_exact(jumps, reduction, tmp_path):
    for anim in (jumps, reduction.reconstructed):
        path = write_bvh(anim, tmp_path / "out.bvh")
        back = keyposes.load_bvh(path)
        assert np.array_equal(back.motion, anim.motion)
        np.testing.assert_allclose(back.positions, anim.positions, rtol=0, atol=1e-9)
        assert back.names == anim.names and back.channels == anim.channels
        assert np.array_equal(back.parents, anim.parents)
        assert np.array_equal(back.offsets, anim.offsets)
        assert back.frame_time == anim.frame_time
        assert len(back.end_sites) == len(anim.end_sites)
        for (p, a), (q, b) in zip(back.end_sites, anim.end_sites, strict=True):
            assert p == q and np.array_equal(a, b)


def test_bvh_gz_name_is_written_compressed(jumps, tmp_path):
    # a .bvh.gz name got plain text, which load_bvh then refused as a broken gzip file
    anim = jumps.with_motion(jumps.motion[:40])
    path = write_bvh(anim, tmp_path / "short.bvh.gz")
    data = path.read_bytes()
    assert data[:2] == b"\x1f\x8b"
    assert gzip.decompress(data).decode() == format_bvh(anim)
    assert write_bvh(anim, tmp_path / "again.BVH.GZ").read_bytes() == data  # reproducible
    back = keyposes.load_bvh(path)
    np.testing.assert_array_equal(back.motion, anim.motion)


def test_bvh_of_an_unusual_hierarchy_round_trips(tmp_path):
    text = b"""HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 3 Yrotation Xposition Zrotation
  JOINT B b
  {
    OFFSET 1e-07 -0.0 3
    CHANNELS 2 Xrotation Yposition
    End Site
    {
      OFFSET 0 1 0
    }
  }
  JOINT C
  {
    OFFSET 0 0 1
    CHANNELS 0
  }
}
ROOT D
{
  OFFSET 5 5 5
  CHANNELS 1 Zrotation
}
MOTION
Frames: 2
Frame Time: 0.0416667
1 2 3 4 5 6
-0.1 1e-300 -0 7 8.5 1e20
"""
    anim = keyposes.io.bvh.parse_bvh(text)
    back = keyposes.io.bvh.parse_bvh(format_bvh(anim).encode())
    assert back.names == ("A", "B b", "C", "D")
    assert np.array_equal(back.motion, anim.motion) and back.channels == anim.channels
    assert np.array_equal(back.parents, anim.parents)
    assert np.array_equal(back.offsets, anim.offsets)
    assert back.frame_time == anim.frame_time


def test_writers_never_overwrite_the_source(tmp_path, reduction):
    src = tmp_path / "take.bvh"
    write_bvh(reduction.animation, src)
    anim = keyposes.load_bvh(src)
    before = src.read_bytes()
    red = keyposes.reduce(anim, [0, 100, 2751])
    with pytest.raises(ValueError, match="is the file the animation was read from"):
        write_bvh(red.reconstructed, src)
    with pytest.raises(ValueError, match="is the file the animation was read from"):
        write_keys_json(red, src)
    assert src.read_bytes() == before
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("bad", [None, np.zeros((3, 3)), "take.bvh"])
def test_bvh_writers_refuse_what_is_not_an_animation(reduction, tmp_path, bad):
    for obj, hint in ((reduction, r"got Reduction; pass its \.reconstructed$"),
                      (bad, f"got {type(bad).__name__}$")):
        with pytest.raises(TypeError, match=r"animation must be an Animation \(from "
                                            r"keyposes.load_bvh\), " + hint):
            write_bvh(obj, tmp_path / "out.bvh")
        with pytest.raises(TypeError, match="animation must be an Animation"):
            format_bvh(obj)
    assert not list(tmp_path.iterdir())


def test_keys_writers_refuse_what_is_not_a_reduction(reduction, tmp_path):
    for obj in (reduction.animation, reduction.curves, None):
        with pytest.raises(TypeError, match=r"reduction must be a Reduction \(from keyposes"
                                            r"\.reduce\), got [A-Za-z]+; keyposes.reduce"):
            write_keys_json(obj, tmp_path / "keys.json")
        with pytest.raises(TypeError, match="reduction must be a Reduction"):
            keys_dict(obj)
    assert not list(tmp_path.iterdir())


# --- keys JSON -------------------------------------------------------------------------------


def test_keys_json_holds_every_channel_and_rebuilds_the_curves(reduction, tmp_path):
    path = write_keys_json(reduction, tmp_path / "keys.json")
    obj = json.loads(path.read_text())
    assert obj == json.loads(json.dumps(keys_dict(reduction)))
    assert obj["format"] == "keyposes-keys" and obj["tangents"] == "broken"
    chans = obj["channels"]
    assert len(chans) == reduction.animation.motion.shape[1]
    assert [c["channel"] for c in chans[:6]] == list(reduction.animation.channels[0])
    curves = reduction.curves
    for col, c in enumerate(chans):
        assert [k["frame"] for k in c["keys"]] == reduction.keyframes.tolist()
        assert [k["value"] for k in c["keys"]] == curves.values[:, col].tolist()
        assert [k["in"] for k in c["keys"]] == curves.in_slopes[:, col].tolist()
        assert [k["out"] for k in c["keys"]] == curves.out_slopes[:, col].tolist()
    assert obj["version"] == 2 and obj["rotations"] == "quaternion"
    assert len(obj["quaternions"]) == len(reduction.quaternions) == reduction.animation.n_joints
    for entry, (j, qc) in zip(obj["quaternions"], reduction.quaternions.items(), strict=True):
        assert entry["joint"] == reduction.animation.names[j] and entry["order"] == "xyzw"
        assert [k["value"] for k in entry["keys"]] == qc.values.tolist()
        assert [k["in"] for k in entry["keys"]] == qc.in_slopes.tolist()
        assert [k["out"] for k in entry["keys"]] == qc.out_slopes.tolist()
    euler = keys_dict(keyposes.reduce(reduction.animation, [0, 100, 2751], rotations="euler"))
    assert euler["rotations"] == "euler" and euler["quaternions"] == []


# --- glTF ------------------------------------------------------------------------------------

pygltflib = pytest.importorskip("pygltflib")
from keyposes.io.gltf import write_gltf  # noqa: E402


def accessor(g, index):
    acc = g.accessors[index]
    view = g.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc.type]
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    data = np.frombuffer(g.binary_blob(), dtype=np.float32, count=acc.count * width,
                         offset=start)
    return data.reshape(acc.count, width).astype(np.float64)


def sample_cubicspline(times, out, t):
    """glTF 2.0 spec, Appendix C: out holds (in-tangent, value, out-tangent) per key."""
    a, v, b = out[0::3], out[1::3], out[2::3]
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    td = (times[k + 1] - times[k])[:, None]
    s = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
    return ((2 * s**3 - 3 * s**2 + 1) * v[k] + td * (s**3 - 2 * s**2 + s) * b[k]
            + (-2 * s**3 + 3 * s**2) * v[k + 1] + td * (s**3 - s**2) * a[k + 1])


def sample_linear(times, out, t, rotation):
    """glTF 2.0 spec, Appendix C: lerp, or slerp for rotations (the shorter way round)."""
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    s = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
    a, b = out[k], out[k + 1]
    if not rotation:
        return (1 - s) * a + s * b
    dot = np.einsum("ij,ij->i", a, b)[:, None]
    b = np.where(dot < 0, -b, b)
    theta = np.arccos(np.clip(np.abs(dot), -1, 1))
    small = theta < 1e-6
    sin = np.where(small, 1.0, np.sin(theta))
    wa = np.where(small, 1 - s, np.sin((1 - s) * theta) / sin)
    wb = np.where(small, s, np.sin(s * theta) / sin)
    return wa * a + wb * b


def gltf_joint_positions(g, n_joints, n_frames, frame_time, *, step=1.0):
    """Global joint positions at every frame (or every `step` frames) from the nodes and
    the animation, by the spec's interpolation."""
    t = np.arange(0, n_frames - 1 + 1e-9, step) * frame_time
    n_frames = t.size
    trans = [np.tile(np.array(g.nodes[j].translation or [0, 0, 0], float), (n_frames, 1))
             for j in range(n_joints)]
    rot = [np.tile([0.0, 0, 0, 1], (n_frames, 1)) for _ in range(n_joints)]
    anim = g.animations[0]
    for ch in anim.channels:
        smp = anim.samplers[ch.sampler]
        times, out = accessor(g, smp.input)[:, 0], accessor(g, smp.output)
        if smp.interpolation == "CUBICSPLINE":
            value = sample_cubicspline(times, out, t)
        else:
            assert smp.interpolation == "LINEAR"
            value = sample_linear(times, out, t, ch.target.path == "rotation")
        if ch.target.path == "rotation":
            rot[ch.target.node] = value / np.linalg.norm(value, axis=1, keepdims=True)
        else:
            trans[ch.target.node] = value
    parent = {c: j for j, node in enumerate(g.nodes) for c in (node.children or [])}
    pos = np.zeros((n_frames, n_joints, 3))
    glob = [None] * n_joints
    for j in range(n_joints):  # parents precede children
        local = Rotation.from_quat(rot[j])
        if j in parent:
            p = parent[j]
            pos[:, j] = pos[:, p] + glob[p].apply(trans[j])
            glob[j] = glob[p] * local
        else:
            pos[:, j] = trans[j]
            glob[j] = local
    return pos


def test_gltf_every_frame_reproduces_the_reconstruction(reduction, tmp_path):
    path = write_gltf(reduction, tmp_path / "out.glb", rotation_keys="frames")
    g = pygltflib.GLTF2().load(str(path))
    anim = reduction.animation
    assert len(g.skins[0].joints) == anim.n_joints
    pos = gltf_joint_positions(g, anim.n_joints, reduction.frames.size, anim.frame_time)
    diff = np.abs(pos - reduction.reconstructed.positions).max()
    assert diff < 1e-4 * anim.size()  # float32 storage


def test_gltf_keys_are_the_reductions_keys_and_play_its_motion(reduction, tmp_path):
    # Issue 22: the glb played a different curve from the one reduce measured (quaternion
    # keys fitted apart from the Euler curves: up to 67 units on a real take). Now the
    # quaternion curves reduce fits are the samplers.
    path = write_gltf(reduction, tmp_path / "out.glb")
    g = pygltflib.GLTF2().load(str(path))
    anim = reduction.animation
    first = reduction.frames[0]
    col = 0
    rotations = {}
    for j, chans in enumerate(anim.channels):  # local rotations from the file, by scipy
        axes = "".join(c[0] for c in chans if c.endswith("rotation"))
        cols = [col + i for i, c in enumerate(chans) if c.endswith("rotation")]
        if cols:
            rotations[j] = Rotation.from_euler(axes.upper(), anim.motion[:, cols], degrees=True)
        col += len(chans)
    assert len(g.animations[0].channels) == 1 + len(rotations)
    for ch in g.animations[0].channels:
        smp = g.animations[0].samplers[ch.sampler]
        assert smp.interpolation == "CUBICSPLINE"
        times = accessor(g, smp.input)[:, 0]
        np.testing.assert_allclose(times, (reduction.keyframes - first) * anim.frame_time,
                                   rtol=1e-6)
        if ch.target.path == "rotation":  # key values: the file's own rotations at the keys
            q = accessor(g, smp.output)[1::3]
            ref = rotations[ch.target.node][reduction.keyframes].as_quat()
            assert np.abs(np.abs(np.einsum("ij,ij->i", q, ref)) - 1).max() < 1e-6
    # Between the keys too (at every frame and at quarter frames): the reported motion.
    pos = gltf_joint_positions(g, anim.n_joints, reduction.frames.size, anim.frame_time)
    assert np.abs(pos - reduction.reconstructed.positions).max() < 1e-4 * anim.size()
    fine = gltf_joint_positions(g, anim.n_joints, 200, anim.frame_time, step=0.25)
    f = np.arange(0, 199 + 1e-9, 0.25)
    quats = {}
    for j, qc in reduction.quaternions.items():
        q = qc.evaluate(f)
        quats[j] = q / np.linalg.norm(q, axis=1, keepdims=True)
    from test_reduce import local_fk

    motion = reduction.curves.evaluate(f)
    assert np.abs(fine - local_fk(anim, motion, quats)).max() < 1e-4 * anim.size()


@pytest.mark.parametrize(("rotations", "tangents", "interpolation", "rotation_keys"), [
    ("euler", "broken", "cubic", "keys"), ("quaternion", "broken", "linear", "keys"),
    ("quaternion", "continuous", "cubic", "frames"), ("quaternion", "linear", None, "keys")])
def test_gltf_plays_the_reconstruction_at_every_frame(jumps, tmp_path, rotations, tangents,
                                                      interpolation, rotation_keys):
    keys = np.linspace(0, 600, 20).astype(int)
    red = keyposes.reduce(jumps.with_motion(jumps.motion[:601]), keys, rotations=rotations,
                          tangents=tangents)
    path = write_gltf(red, tmp_path / "out.glb", interpolation=interpolation,
                      rotation_keys=rotation_keys)
    g = pygltflib.GLTF2().load(str(path))
    samplers = [g.animations[0].samplers[c.sampler] for c in g.animations[0].channels]
    linear = interpolation == "linear" or tangents == "linear"
    assert {s.interpolation for s in samplers} == {"LINEAR" if linear else "CUBICSPLINE"}
    if tangents == "linear":  # lerp and slerp: keyed at the keys only
        assert {accessor(g, s.input).shape[0] for s in samplers} == {20}
    pos = gltf_joint_positions(g, jumps.n_joints, red.frames.size, jumps.frame_time)
    assert np.abs(pos - red.reconstructed.positions).max() < 1e-4 * jumps.size()
    if tangents == "linear":
        with pytest.raises(ValueError, match="interpolation must be 'linear' for a reduction "
                                             "with linear tangents"):
            write_gltf(red, tmp_path / "c.glb", interpolation="cubic")


def test_gltf_plays_hinges_and_two_channel_joints(tmp_path, rng):
    from test_reduce import odd_chain, smooth_motion

    anim = odd_chain(smooth_motion(80, rng))
    red = keyposes.reduce(anim, [0, 20, 45, 79])
    g = pygltflib.GLTF2().load(str(write_gltf(red, tmp_path / "odd.glb")))
    counts = {ch.target.node: accessor(g, g.animations[0].samplers[ch.sampler].input).shape[0]
              for ch in g.animations[0].channels if ch.target.path == "rotation"}
    assert counts == {0: 4, 1: 4, 2: 80}  # the two-channel head: every frame
    # Samplers with the same key times share one accessor (it was one copy per sampler:
    # 36% of a small take's file), all in one buffer view.
    inputs = {ch.target.node: g.animations[0].samplers[ch.sampler].input
              for ch in g.animations[0].channels if ch.target.path == "rotation"}
    assert inputs[0] == inputs[1] != inputs[2] and len(g.bufferViews) == 1
    pos = gltf_joint_positions(g, anim.n_joints, 80, anim.frame_time)
    assert np.abs(pos - red.reconstructed.positions).max() < 1e-4 * anim.size()


def test_gltf_refuses_bad_options(reduction, tmp_path):
    with pytest.raises(ValueError, match="rotation_keys must be 'keys' or 'frames'"):
        write_gltf(reduction, tmp_path / "x.glb", rotation_keys="all")
    with pytest.raises(ValueError, match="scale must be a finite number > 0"):
        write_gltf(reduction, tmp_path / "x.glb", scale=0)
    with pytest.raises(ValueError, match=r"interpolation must be one of \('cubic', "
                                         r"'linear'\), got 'step'"):
        write_gltf(reduction, tmp_path / "x.glb", interpolation="step")
    assert not (tmp_path / "x.glb").exists()


def test_gltf_refuses_an_animation_and_a_gltf_name(reduction, tmp_path):
    with pytest.raises(TypeError, match=r"reduction must be a Reduction \(from keyposes"
                                        r"\.reduce\), got Animation"):
        write_gltf(reduction.animation, tmp_path / "x.glb")
    for name in ("x.gltf", "x.GLTF"):  # the JSON form's name on binary contents
        with pytest.raises(ValueError, match=r"writes binary glTF, whose file name ends in "
                                             r"\.glb"):
            write_gltf(reduction, tmp_path / name)
    assert not list(tmp_path.iterdir())


def test_importing_keyposes_does_not_import_pygltflib():
    import subprocess
    import sys

    code = "import sys, keyposes, keyposes.io; print('pygltflib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_gltf_refuses_values_beyond_float32(tmp_path):
    # Issue 24: a take with 1e300 in a channel wrote a .glb full of Infinity, exit 0.
    anim = keyposes.sample("jumps")
    motion = anim.motion[:40].copy()
    motion[20, 0] = 1e300  # the root's Xposition
    red = keyposes.reduce(anim.with_motion(motion), [0, 20, 39])
    with pytest.raises(ValueError, match=r"joint 'Hips''s translation keys and tangents "
                                         r"\(per second\) must fit glTF's float32 \(magnitude "
                                         r"at most 3\.403e\+38\), got .*e\+30"):
        write_gltf(red, tmp_path / "big.glb")
    assert not list(tmp_path.iterdir())
