"""BVH reader and forward kinematics: hand-computed tiny files, the bundled clip against an
independent scipy computation, malformed files with line numbers, and a fuzz test."""

import gzip
import io
import itertools
import re
import time
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from keyposes._sample import sample, sample_path
from keyposes.io.bvh import Animation, BVHError, BVHWarning, load_bvh, parse_bvh

# --------------------------------------------------------------------------------------------
# Exact 90-degree rotations, by hand: right-handed, counter-clockwise looking down the axis.


def _rx90(v):
    x, y, z = v
    return (x, -z, y)


def _ry90(v):
    x, y, z = v
    return (z, y, -x)


def _rz90(v):
    x, y, z = v
    return (-y, x, z)


_QUARTER = {"X": _rx90, "Y": _ry90, "Z": _rz90}


def rot(axis, degrees, v):
    """Rotate v about axis by a multiple of 90 degrees, by repeated quarter turns."""
    assert degrees % 90 == 0
    for _ in range((degrees // 90) % 4):
        v = _QUARTER[axis](v)
    return tuple(float(c) for c in v)


def compose(steps):
    """The map v -> R1 R2 ... Rk v for steps [(axis, degrees), ...] (R1 applied last)."""

    def apply(v):
        for axis, deg in reversed(steps):
            v = rot(axis, deg, v)
        return v

    return apply


def quat_matrix(q):
    """Rotation matrix of a scalar-last unit quaternion (textbook formula)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def map_matrix(f):
    """Matrix whose columns are f(e_x), f(e_y), f(e_z)."""
    return np.array([f(e) for e in [(1, 0, 0), (0, 1, 0), (0, 0, 1)]], dtype=float).T


# --------------------------------------------------------------------------------------------
# Tiny files


def bvh(hierarchy: str, rows, frames=None, frame_time="0.04") -> bytes:
    """A BVH file from a hierarchy text and motion rows (lists of numbers or strings)."""
    rows = [" ".join(str(v) for v in r) if not isinstance(r, str) else r for r in rows]
    n = len(rows) if frames is None else frames
    text = f"HIERARCHY\n{hierarchy.strip()}\nMOTION\nFrames: {n}\nFrame Time: {frame_time}\n"
    return (text + "\n".join(rows) + "\n").encode()


def one_bone(order: str, child_offset=(1, 2, 3)):
    ch = " ".join(f"{a}rotation" for a in order)
    x, y, z = child_offset
    return f"""
ROOT Root
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {ch}
  JOINT Child
  {{
    OFFSET {x} {y} {z}
    CHANNELS 0
    End Site
    {{
      OFFSET 0 1 0
    }}
  }}
}}
"""


def check_rotation(q, expected_map, tol=1e-9):
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=tol)
    np.testing.assert_allclose(quat_matrix(q), map_matrix(expected_map), atol=tol)


@pytest.mark.parametrize("axis", "XYZ")
@pytest.mark.parametrize("degrees", [90, -90, 180, 270])
def test_one_bone_quarter_turns_about_each_axis(axis, degrees):
    order = axis + "".join(a for a in "XYZ" if a != axis)
    angles = [degrees, 0, 0]
    anim = parse_bvh(bvh(one_bone(order), [[10, 20, 30, *angles], [0, 0, 0, 0, 0, 0]]))
    expected = rot(axis, degrees, (1, 2, 3))
    np.testing.assert_allclose(anim.positions[0, 0], [10, 20, 30], atol=1e-9)
    np.testing.assert_allclose(anim.positions[0, 1], np.add((10, 20, 30), expected), atol=1e-9)
    check_rotation(anim.rotations[0, 0], compose([(axis, degrees)]))
    check_rotation(anim.rotations[0, 1], compose([(axis, degrees)]))  # child has no channels
    # Frame 1 is the rest pose.
    np.testing.assert_allclose(anim.positions[1, 1], [1, 2, 3], atol=1e-9)
    np.testing.assert_allclose(anim.rotations[1], [[0, 0, 0, 1]] * 2, atol=1e-12)
    # A quarter turn's quaternion: sin(45) on the axis, cos(45) as the scalar (up to sign).
    if degrees == 90:
        q = np.zeros(4)
        q["XYZ".index(axis)] = np.sqrt(0.5)
        q[3] = np.sqrt(0.5)
        got = anim.rotations[0, 0] * np.sign(anim.rotations[0, 0, 3])
        np.testing.assert_allclose(got, q, atol=1e-12)


@pytest.mark.parametrize("order", ["".join(p) for p in itertools.permutations("XYZ")])
def test_every_euler_order_is_the_intrinsic_product_in_channel_order(order):
    angles = [90, -90, 180]
    rows = [[0, 0, 0, *angles], [0, 0, 0, 90, 90, 0], [0, 0, 0, 0, 90, 90]]
    anim = parse_bvh(bvh(one_bone(order), rows))
    for f, row in enumerate(rows):
        steps = list(zip(order, row[3:], strict=True))
        expected = compose(steps)
        np.testing.assert_allclose(anim.positions[f, 1], expected((1, 2, 3)), atol=1e-9)
        check_rotation(anim.rotations[f, 0], expected)
    # The order matters: for "90 90 0" the two results differ between orders X,Y and Y,X.
    assert compose([("X", 90), ("Y", 90)])((1, 2, 3)) != compose([("Y", 90), ("X", 90)])((1, 2, 3))


def test_mixed_orders_six_channel_child_and_partial_position_channels():
    hierarchy = """
ROOT Root
{
  OFFSET 5 5 5
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Mid
  {
    OFFSET 100 100 100
    CHANNELS 6 Xrotation Yrotation Zrotation Xposition Yposition Zposition
    JOINT Tip
    {
      OFFSET 0 7 0
      CHANNELS 4 Yposition Yrotation Zrotation Xrotation
      End Site
      {
        OFFSET 0 0 1
      }
    }
  }
}
"""
    row = [10, 20, 30, 90, 0, 0, 0, 90, 0, 1, 2, 3, 4, 0, 90, 0]
    anim = parse_bvh(bvh(hierarchy, [row]))
    r_root = compose([("Z", 90)])
    r_mid = compose([("Z", 90), ("Y", 90)])
    r_tip = compose([("Z", 90), ("Y", 90), ("Z", 90)])
    p_root = (10, 20, 30)  # position channels replace OFFSET
    p_mid = np.add(p_root, r_root((1, 2, 3)))  # the child's own position channels
    p_tip = p_mid + r_mid((0, 4, 0))  # Yposition replaces only y of OFFSET (0, 7, 0)
    np.testing.assert_allclose(anim.positions[0], [p_root, p_mid, p_tip], atol=1e-9)
    for j, r in enumerate([r_root, r_mid, r_tip]):
        check_rotation(anim.rotations[0, j], r)
    assert anim.channels[1] == (
        "Xrotation",
        "Yrotation",
        "Zrotation",
        "Xposition",
        "Yposition",
        "Zposition",
    )
    np.testing.assert_array_equal(anim.offsets, [[5, 5, 5], [100, 100, 100], [0, 7, 0]])


def test_chain_of_three_joints():
    hierarchy = """
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
  JOINT B
  {
    OFFSET 1 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT C
    {
      OFFSET 0 2 0
      CHANNELS 3 Yrotation Xrotation Zrotation
      JOINT D
      {
        OFFSET 0 0 3
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 1 1 1
        }
      }
    }
  }
}
"""
    rows = [
        [1, 2, 3, 90, 0, 0, 0, 90, 0, 0, 0, 90, 0, 0, 0],
        [0, 0, 0, 0, 0, 90, 90, 0, 0, 0, 180, 0, -90, 0, 0],
    ]
    anim = parse_bvh(bvh(hierarchy, rows))
    assert anim.names == ("A", "B", "C", "D")
    np.testing.assert_array_equal(anim.parents, [-1, 0, 1, 2])
    # frame 0: A = Rx90, B = Ry90, C = Rz90, D = identity
    ra = compose([("X", 90)])
    rab = compose([("X", 90), ("Y", 90)])
    rabc = compose([("X", 90), ("Y", 90), ("Z", 90)])
    pa = np.array([1, 2, 3.0])
    pb = pa + ra((1, 0, 0))
    pc = pb + rab((0, 2, 0))
    pd = pc + rabc((0, 0, 3))
    np.testing.assert_allclose(anim.positions[0], [pa, pb, pc, pd], atol=1e-9)
    for j, r in enumerate([ra, rab, rabc, rabc]):
        check_rotation(anim.rotations[0, j], r)
    # frame 1: A = Rz90, B = Rz90, C = Rx180 (channel 2), D = Rz(-90)
    ra = compose([("Z", 90)])
    rab = compose([("Z", 90), ("Z", 90)])
    rabc = compose([("Z", 90), ("Z", 90), ("X", 180)])
    rabcd = compose([("Z", 90), ("Z", 90), ("X", 180), ("Z", -90)])
    pa = np.zeros(3)
    pb = pa + ra((1, 0, 0))
    pc = pb + rab((0, 2, 0))
    pd = pc + rabc((0, 0, 3))
    np.testing.assert_allclose(anim.positions[1], [pa, pb, pc, pd], atol=1e-9)
    for j, r in enumerate([ra, rab, rabc, rabcd]):
        check_rotation(anim.rotations[1, j], r)
    assert len(anim.end_sites) == 1 and anim.end_sites[0][0] == 3


def test_general_angles_match_scipy_intrinsic_euler():
    angles = np.random.default_rng(20191119).uniform(-180, 180, size=(50, 3))
    for order in ["ZXY", "YXZ", "XZY"]:
        rows = [[0, 0, 0, *a] for a in angles]
        anim = parse_bvh(bvh(one_bone(order), rows))
        expected = Rotation.from_euler(order, angles, degrees=True)
        got = Rotation.from_quat(anim.rotations[:, 0])
        assert (expected.inv() * got).magnitude().max() < 1e-12
        np.testing.assert_allclose(anim.positions[:, 1], expected.apply([1, 2, 3]), atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(anim.rotations, axis=-1), 1, atol=1e-14)


def test_attributes_and_multiple_roots():
    hierarchy = """
ROOT First
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
}
ROOT Second
{
  OFFSET 1 1 1
  CHANNELS 1 Zrotation
  End Site
  {
    OFFSET 1 0 0
  }
}
"""
    anim = parse_bvh(bvh(hierarchy, [[1, 2, 3, 90]], frame_time="0.5"), source="x")
    assert isinstance(anim, Animation)
    assert anim.names == ("First", "Second")
    np.testing.assert_array_equal(anim.parents, [-1, -1])
    assert anim.frame_time == 0.5 and anim.fps == 2.0
    assert anim.n_frames == 1 and anim.n_joints == 2
    assert anim.positions.dtype == np.float64 and anim.rotations.shape == (1, 2, 4)
    np.testing.assert_allclose(anim.positions[0], [[1, 2, 3], [1, 1, 1]])
    check_rotation(anim.rotations[0, 1], compose([("Z", 90)]))
    assert anim.motion.shape == (1, 4)
    assert "1 frames" in repr(anim) and anim.source == "x"
    assert anim.size() == pytest.approx(2.0)  # rest pose spans 0..2 along x, end site incl.


# --------------------------------------------------------------------------------------------
# Real-world formatting


CLEAN = bvh(one_bone("ZXY"), [[1, 2, 3, 90, 0, 0], [4, 5, 6, 0, 90, 0], [0, 0, 0, 0, 0, 90]])


def test_crlf_tabs_spaces_odd_indentation_inline_braces():
    text = CLEAN.decode()
    messy = text.replace("\n", "\r\n").replace("  ", "\t \t")
    messy = messy.replace("ROOT Root\r\n{", "ROOT Root {").replace("1 2 3 90", "1\t\t2   3 90")
    messy = messy.replace("End Site\r\n", "   End   Site\r\n").replace("hierarchy", "HIERARCHY")
    a, b = parse_bvh(CLEAN), parse_bvh(messy.encode())
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.rotations, b.rotations)
    # Classic Mac line endings, no final newline, blank lines between rows.
    mac = parse_bvh(text.rstrip("\n").replace("\n", "\r").encode())
    np.testing.assert_array_equal(mac.positions, a.positions)
    blank = parse_bvh(text.replace("90 0 0\n", "90 0 0\n\n  \n").encode() + b"\n\n")
    np.testing.assert_array_equal(blank.positions, a.positions)
    # A UTF-8 byte-order mark (Windows exporters), also inside gzip.
    bom = parse_bvh(b"\xef\xbb\xbf" + messy.encode())
    np.testing.assert_array_equal(bom.positions, a.positions)
    np.testing.assert_array_equal(parse_bvh(gzip.compress(b"\xef\xbb\xbf" + CLEAN)).positions,
                                  a.positions)


def test_joint_names_with_spaces_and_lowercase_channels():
    text = (
        CLEAN.decode()
        .replace("JOINT Child", "JOINT Left Fore Arm")
        .replace("Zrotation", "zROTATION")
    )
    anim = parse_bvh(text.encode())
    assert anim.names == ("Root", "Left Fore Arm")
    assert anim.channels[0][3] == "Zrotation"


@pytest.mark.parametrize("header_frames", [1, 7, 0])
def test_header_frame_count_mismatch_warns_and_uses_rows(header_frames):
    text = bvh(one_bone("ZXY"), [[0] * 6] * 3, frames=header_frames)
    with pytest.warns(BVHWarning, match=f"header says {header_frames} frames but 3"):
        anim = parse_bvh(text)
    assert anim.n_frames == 3


def test_no_warning_when_counts_agree():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert parse_bvh(CLEAN).n_frames == 3


def test_gzip_paths_and_file_objects(tmp_path):
    plain = tmp_path / "a.bvh"
    plain.write_bytes(CLEAN)
    packed = tmp_path / "a.bvh.gz"
    packed.write_bytes(gzip.compress(CLEAN))
    ref = load_bvh(plain)
    for src in (packed, str(packed), io.BytesIO(gzip.compress(CLEAN)), io.BytesIO(CLEAN)):
        np.testing.assert_array_equal(load_bvh(src).positions, ref.positions)
    assert load_bvh(plain).source == str(plain)
    with pytest.raises(BVHError, match="gzip") as caught:
        parse_bvh(gzip.compress(CLEAN)[:30])
    # the reason in full (it was cut to "Compressed file ended before the end-...")
    assert "end-of-stream marker" in str(caught.value)


def test_hundred_thousand_frames_are_fast():
    rows = [b"1 2 3 10 20 30 5 6 7", b"-1.5e0 2.25 3 -10 20.5 -30 5 6 7", b"0 0 0 0 0 0 0 0 0"]
    hierarchy = """
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Child
  {
    OFFSET 0 1 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
"""
    head = bvh(hierarchy, [], frames=99999)
    body = b"\n".join(rows * 33333) + b"\n"
    t0 = time.perf_counter()
    anim = parse_bvh(head + body)
    elapsed = time.perf_counter() - t0
    assert anim.n_frames == 99999
    np.testing.assert_array_equal(anim.motion[1], [-1.5, 2.25, 3, -10, 20.5, -30, 5, 6, 7])
    np.testing.assert_array_equal(anim.motion[99998], np.zeros(9))
    assert elapsed < 15  # ~1 s on an idle core; generous for a shared machine


# --------------------------------------------------------------------------------------------
# The bundled clip against an independent computation


def _independent_fk(anim):
    """Forward kinematics joint by joint with scipy's Rotation (intrinsic upper-case seq)."""
    n = anim.motion.shape[0]
    pos = np.zeros((n, anim.n_joints, 3))
    rots = []
    col = 0
    for j, chans in enumerate(anim.channels):
        off = np.tile(anim.offsets[j], (n, 1))
        seq, cols = "", []
        for c in chans:
            if c.endswith("position"):
                off[:, "XYZ".index(c[0])] = anim.motion[:, col]
            else:
                seq += c[0]
                cols.append(col)
            col += 1
        local = (
            Rotation.from_euler(seq, anim.motion[:, cols], degrees=True)
            if seq
            else Rotation.identity(n)
        )
        p = anim.parents[j]
        if p < 0:
            pos[:, j] = off
            rots.append(local)
        else:
            pos[:, j] = pos[:, p] + rots[p].apply(off)
            rots.append(rots[p] * local)
    return pos, rots


def test_bundled_clip_matches_independent_fk():
    anim = sample("jumps")
    text = gzip.decompress(sample_path("jumps").read_bytes()).decode()
    names = re.findall(r"(?:ROOT|JOINT)\s+(\S+)", text)
    assert anim.names == tuple(names) and anim.n_joints == 31
    body = text.split("Frame Time:")[1].split("\n", 1)[1]
    motion = np.loadtxt(io.StringIO(body))
    assert anim.n_frames == 2752 == motion.shape[0]
    np.testing.assert_array_equal(anim.motion, motion)
    assert anim.frame_time == pytest.approx(0.0083333)
    pos, rots = _independent_fk(anim)
    height = anim.size()
    assert 20 < height < 40  # CMU units; ~26 for subject 01
    assert np.abs(anim.positions - pos).max() < 1e-6 * height
    for j, r in enumerate(rots):
        got = Rotation.from_quat(anim.rotations[:, j])
        assert (r.inv() * got).magnitude().max() < 1e-9


def synth_bvh(n_frames, n_joints, seed=0):
    """A random BVH: a random tree, all six Euler orders mixed, some 6-channel joints.

    Used here for a cross-check, and to time the reader (7,000 frames x 22 joints)."""
    rng = np.random.default_rng(seed)
    orders = ["".join(p) for p in itertools.permutations("XYZ")]
    parents = [-1] + [int(rng.integers(0, j)) for j in range(1, n_joints)]
    kids = {j: [k for k in range(n_joints) if parents[k] == j] for j in range(n_joints)}
    lines, n_ch = ["HIERARCHY"], 0
    # Iterative pre-order emit (the file order of the joints is the pre-order).
    stack = [(0, 0, False)]
    while stack:
        j, depth, closing = stack.pop()
        ind = "\t" * depth
        if closing:
            if not kids[j]:
                lines += [ind + "\tEnd Site", ind + "\t{", ind + "\t\tOFFSET 0 1 0", ind + "\t}"]
            lines.append(ind + "}")
            continue
        x, y, z = rng.normal(size=3)
        rot = " ".join(a + "rotation" for a in orders[j % 6])
        six = j == 0 or j % 5 == 3
        chans = f"CHANNELS 6 Xposition Yposition Zposition {rot}" if six else f"CHANNELS 3 {rot}"
        n_ch += 6 if six else 3
        kw = "ROOT" if j == 0 else "JOINT"
        lines += [f"{ind}{kw} J{j}", ind + "{", f"{ind}\tOFFSET {x:.5f} {y:.5f} {z:.5f}"]
        lines.append(ind + "\t" + chans)
        stack.append((j, depth, True))
        stack.extend((k, depth + 1, False) for k in reversed(kids[j]))
    values = rng.uniform(-180, 180, size=(n_frames, n_ch))
    lines += ["MOTION", f"Frames: {n_frames}", "Frame Time: 0.0083333"]
    body = "\n".join(" ".join(f"{v:.4f}" for v in row) for row in values)
    return ("\n".join(lines) + "\n" + body + "\n").encode()


def test_random_tree_with_mixed_orders_matches_independent_fk():
    anim = parse_bvh(synth_bvh(300, 22, seed=5))
    assert sorted(anim.names) == sorted(f"J{j}" for j in range(22))
    assert all(p < j for j, p in enumerate(anim.parents))
    pos, rots = _independent_fk(anim)
    assert np.abs(anim.positions - pos).max() < 1e-9 * max(1.0, np.abs(pos).max())
    for j, r in enumerate(rots):
        assert (r.inv() * Rotation.from_quat(anim.rotations[:, j])).magnitude().max() < 1e-9


def test_sample_errors():
    with pytest.raises(ValueError, match="unknown sample 'jump'.*did you mean 'jumps'"):
        sample("jump")
    with pytest.raises(TypeError, match="name"):
        sample(3)


# --------------------------------------------------------------------------------------------
# Malformed files: one exception type, with the line number and what was expected


GOOD = CLEAN.decode()  # line 16 "MOTION", 17 "Frames: 3", 18 "Frame Time", 19-21 rows


def _lines():
    return GOOD.split("\n")


def _replace_line(n, new):
    lines = _lines()
    lines[n - 1] = new
    return "\n".join(lines)


MALFORMED = {
    "empty file": ("", 1, "HIERARCHY"),
    "missing HIERARCHY": (GOOD.replace("HIERARCHY\n", ""), 1, "HIERARCHY"),
    "missing MOTION": (GOOD.split("MOTION")[0], 15, "'ROOT' or 'MOTION'"),
    "missing closing brace": (GOOD.replace("    }\n  }\n}", "    }\n  }"), 15, "'}'"),
    "extra closing brace": (GOOD.replace("}\nMOTION", "}\n}\nMOTION"), 16, "'ROOT' or 'MOTION'"),
    "missing opening brace": (_replace_line(3, ""), 4, "'{'"),
    "unknown channel": (GOOD.replace("Xrotation", "Wrotation"), 5, "channel name"),
    "too few channels": (GOOD.replace("CHANNELS 6", "CHANNELS 7"), 6, "channel name"),
    "bad channel count": (GOOD.replace("CHANNELS 0", "CHANNELS x"), 9, "channel count"),
    "offset too short": (_replace_line(8, "    OFFSET 1 2"), 9, "finite number"),
    "offset not a number": (_replace_line(8, "    OFFSET 1 2 zz"), 8, "finite number"),
    "offset NaN": (_replace_line(8, "    OFFSET 1 nan 3"), 8, "finite number"),
    "junk in a joint": (_replace_line(9, "    CHANNEL 0"), 9, "'CHANNELS'"),
    "missing joint name": (_replace_line(6, "  JOINT"), 6, "joint name"),
    "missing Frames line": (_replace_line(17, "Time: 3"), 17, "Frames"),
    "negative frames": (_replace_line(17, "Frames: -2"), 17, "non-negative"),
    "missing Frame Time": (_replace_line(18, "Frame: 0.04"), 18, "Frame Time"),
    "zero frame time": (_replace_line(18, "Frame Time: 0"), 18, "positive"),
    "negative frame time": (_replace_line(18, "Frame Time: -0.1"), 18, "positive"),
    "NaN frame time": (_replace_line(18, "Frame Time: nan"), 18, "positive"),
    "text frame time": (_replace_line(18, "Frame Time: fast"), 18, "positive"),
    "subnormal frame time": (_replace_line(18, "Frame Time: 1e-320"), 18, "frame rate"),
    "no frames": (GOOD.split("\n1 2 3")[0] + "\n", 19, "no frames"),
    "row too short": (_replace_line(20, "4 5 6 0 90"), 20, "expected 6 values"),
    "row too long": (_replace_line(21, "0 0 0 0 0 90 1"), 21, "expected 6 values"),
    "non-numeric value": (_replace_line(20, "4 5 6 0 9o 0"), 20, "expected a number"),
    "two dots": (_replace_line(20, "4 5 6 0 9.0.1 0"), 20, "expected a number"),
    "inner sign": (_replace_line(19, "1 2 3 90-1 0 0"), 19, "expected a number"),
    "comma decimal": (_replace_line(19, "1 2 3 90,5 0 0"), 19, "expected a number"),
    "NaN value": (_replace_line(21, "0 0 0 0 nan 90"), 21, "NaN"),
    "infinite value": (_replace_line(21, "0 0 0 0 -inf 90"), 21, "infinite"),
    "overflow": (_replace_line(19, "1 2 3 1e999 0 0"), 19, "infinite"),
    "non-ascii": (_replace_line(19, "1 2 3 90 0 \u00e9"), 19, "expected a number"),
    "trailing junk": (GOOD + "end\n", 22, "expected"),
}


def test_good_file_line_layout():
    lines = _lines()
    assert lines[15] == "MOTION" and lines[18] == "1 2 3 90 0 0" and lines[20] == "0 0 0 0 0 90"


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_files_raise_with_line_number(case):
    text, line, expected = MALFORMED[case]
    with pytest.raises(BVHError) as info:
        parse_bvh(text.encode())
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert re.search(rf"\bline {line}\b", msg), msg
    assert expected in msg, msg


def test_no_channels_at_all():
    hierarchy = "ROOT R\n{\n  OFFSET 0 0 0\n  CHANNELS 0\n}"
    with pytest.raises(BVHError, match="no channels"):
        parse_bvh(bvh(hierarchy, ["", ""]))


def test_deep_nesting_does_not_overflow():
    depth = 5000
    parts = [f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n" for i in range(depth)]
    hierarchy = "ROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n" + "".join(parts)
    hierarchy += "}\n" * (depth + 1)
    anim = parse_bvh(bvh(hierarchy, [[0] * (depth + 1)]))
    assert anim.n_joints == depth + 1
    np.testing.assert_allclose(anim.positions[0, -1], [0, depth, 0])
    with pytest.raises(BVHError, match="expected"):
        parse_bvh(bvh(hierarchy[:-4], [[0] * (depth + 1)]))


# --------------------------------------------------------------------------------------------
# Fuzzing: an Animation or a BVHError, nothing else, and quickly

FUZZ_BASE = bvh(
    """
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Spine
  {
    OFFSET 0 1.5 -0.25
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
""",
    [[0.5, 1, -2, 10, 20, 30, 1.5e1, -2, 3], [1, 1, 1, 0, 0, 0, 0, 0, 0]],
)


def _parse_or_bvherror(data):
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BVHWarning)
            result = parse_bvh(data)
    except BVHError:
        result = None
    assert time.perf_counter() - t0 < 2.0
    if result is not None:
        assert isinstance(result, Animation)
        assert np.isfinite(result.positions).all() and np.isfinite(result.rotations).all()
    return result


@given(st.integers(0, len(FUZZ_BASE)), st.booleans())
def test_fuzz_truncation(cut, packed):
    data = FUZZ_BASE[:cut]
    _parse_or_bvherror(gzip.compress(data) if packed else data)


@given(
    st.lists(st.tuples(st.integers(0, len(FUZZ_BASE) - 1), st.integers(0, 255)), max_size=6),
    st.booleans(),
)
def test_fuzz_byte_flips(flips, packed):
    data = bytearray(FUZZ_BASE)
    for pos, value in flips:
        data[pos] = value
    data = bytes(data)
    if packed:
        data = gzip.compress(data)
    _parse_or_bvherror(data)


@given(st.binary(max_size=200), st.integers(0, len(FUZZ_BASE)))
def test_fuzz_insertions_and_corrupt_gzip(junk, pos):
    _parse_or_bvherror(FUZZ_BASE[:pos] + junk + FUZZ_BASE[pos:])
    packed = gzip.compress(FUZZ_BASE)
    _parse_or_bvherror(packed[: max(2, pos % len(packed))] + junk)
