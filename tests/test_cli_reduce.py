"""``keyposes reduce`` and ``keyposes select --max-error`` through ``main(argv)``."""

import json
import os
import re

import numpy as np
import pytest

import keyposes
from keyposes import _defaults
from keyposes.cli import main
from keyposes.io.bvh import load_bvh

os.environ.setdefault("MPLBACKEND", "Agg")
pytestmark = pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")


def walk_text(n=60):
    """A 3-joint skeleton walking forward and swinging."""
    head = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 8 0
    }
  }
  JOINT Leg
  {
    OFFSET 3 -2 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -18 0
    }
  }
}
MOTION
"""
    rows = []
    for f in range(n):
        t = f / (n - 1)
        rows.append([30 * t, 20 + 3 * np.sin(4 * np.pi * t), 0, 0, 0, 170 * t,
                     25 * np.sin(2 * np.pi * t), 0, 0, 0, 40 * np.sin(4 * np.pi * t + 0.5), 0])
    body = "\n".join(" ".join(f"{v:.5f}" for v in r) for r in rows)
    return head + f"Frames: {n}\nFrame Time: 0.0333333\n" + body + "\n"


@pytest.fixture
def walk(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(walk_text())
    return path


def _select_frames(capsys, argv):
    assert main(argv) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    return [int(x) for x in line.split("frames:")[1].split()], line


def test_reduce_keeps_exactly_the_frames_select_prints(walk, tmp_path, capsys):
    # reduce scores keys by the cubic error on joint positions (REDUCE_ERROR): with
    # --refine 0 it keeps the frames select prints with --error cubic, and with --error
    # interp select's own.
    frames, _ = _select_frames(capsys, ["select", str(walk), "-k", "7", "-q", "--error",
                                        "cubic"])
    interp, _ = _select_frames(capsys, ["select", str(walk), "-k", "7", "-q"])
    assert frames != interp  # so the keys below tell the default seed (cubic) from interp
    assert main(["reduce", str(walk), "-k", "7", "--out", str(tmp_path / "i.bvh"), "--keys",
                 str(tmp_path / "i.json"), "-q", "--error", "interp", "--refine", "0"]) == 0
    assert "interp error" in capsys.readouterr().out
    assert json.loads((tmp_path / "i.json").read_text())["keyframes"] == interp
    out = tmp_path / "out.bvh"
    keys = tmp_path / "keys.json"
    assert main(["reduce", str(walk), "-k", "7", "--out", str(out), "--keys", str(keys),
                 "-q", "--refine", "0"]) == 0
    summary = capsys.readouterr().out.strip()
    assert summary.startswith("kept 7 of 60 frames (C_k = ") and f"wrote {out}" in summary
    assert re.search(r"\(C_k = [\d.e+-]+, cubic error\), quaternion rotations, broken "
                     r"tangents: max error", summary)
    obj = json.loads(keys.read_text())
    assert obj["keyframes"] == frames
    back = load_bvh(out)
    red = keyposes.reduce(load_bvh(walk), frames)
    np.testing.assert_allclose(back.positions, red.reconstructed.positions, atol=1e-9)
    assert f"max error {red.max_error:.4g}" in summary


def test_reduce_refines_selects_keys_by_default(walk, tmp_path, capsys):
    # The default moves select's keys by up to REDUCE_REFINE frames where the reduction
    # plays closer: the keys written are reduce(..., refine=REDUCE_REFINE)'s, the summary
    # says how many moved, and the motion is no further off than with select's keys.
    frames, _ = _select_frames(capsys, ["select", str(walk), "-k", "7", "-q", "--error",
                                        "cubic"])
    out, keys = tmp_path / "out.bvh", tmp_path / "keys.json"
    assert main(["reduce", str(walk), "-k", "7", "--out", str(out), "--keys", str(keys),
                 "-q"]) == 0
    summary = capsys.readouterr().out.strip()
    anim = load_bvh(walk)
    red = keyposes.reduce(anim, frames, refine=_defaults.REDUCE_REFINE)
    seed = keyposes.reduce(anim, frames)
    assert json.loads(keys.read_text())["keyframes"] == red.keyframes.tolist()
    assert red.keyframes.tolist() != frames and red.max_error <= seed.max_error
    assert red.mean_error < seed.mean_error
    assert (f"broken tangents, {red.moved} of 7 keys moved by up to "
            f"{_defaults.REDUCE_REFINE} frames") in summary
    assert f"max error {red.max_error:.4g}" in summary
    np.testing.assert_allclose(load_bvh(out).positions, red.reconstructed.positions,
                               atol=1e-9)
    # Other tangents: no refinement unless asked for, and asking is a usage error.
    assert main(["reduce", str(walk), "-k", "7", "--out", str(out), "--keys", str(keys),
                 "-q", "--tangents", "continuous"]) == 0
    assert json.loads(keys.read_text())["keyframes"] == frames
    assert "moved" not in capsys.readouterr().out


def test_reduce_with_analysis_options_matches_select(walk, tmp_path, capsys):
    opts = ["--mode", "translation", "--step", "2", "--joints", "Hips", "Leg"]
    frames, _ = _select_frames(capsys, ["select", str(walk), "-k", "5", "-q", *opts,
                                        "--error", "cubic"])
    keys = tmp_path / "keys.json"
    assert main(["reduce", str(walk), "-k", "5", "--out", str(tmp_path / "o.bvh"),
                 "--keys", str(keys), "-q", "--refine", "0", *opts]) == 0
    assert json.loads(keys.read_text())["keyframes"] == frames
    assert "(frames 0..58)" in capsys.readouterr().out  # --step 2 stops at frame 58


def test_select_max_error_is_the_smallest_k_within_it(walk, capsys):
    anim = load_bvh(walk)
    curve = keyposes.curve_from_animation(anim, mode="translation")
    res = keyposes.analyze(curve)
    tol = float(res.selections.error(6)) * 1.0001
    k = res.selections.k_for(tol)
    frames, line = _select_frames(capsys, ["select", str(walk), "--max-error", repr(tol),
                                           "-q"])
    assert frames == res.keyframes(k).tolist()
    assert line.startswith(f"k={k}") and "file units" in line
    pct = 100 * tol / anim.size()
    frames_pct, line = _select_frames(capsys, ["select", str(walk), "--max-error",
                                               f"{pct!r}%", "-q"])
    assert frames_pct == frames and "of the skeleton's height" in line


def test_reduce_max_error_takes_fewer_keys_when_refined_ones_play_within_it(walk, tmp_path,
                                                                           capsys):
    # C_k <= 1% of the height needs 5 keys (what --refine 0 keeps); refined, 4 of the
    # selection's keys play within it, and the rebuilt motion keeps the promise.
    anim = load_bvh(walk)
    tol = 0.01 * anim.size()
    keys = tmp_path / "keys.json"
    assert main(["reduce", str(walk), "--max-error", "1%", "--out", str(tmp_path / "a.bvh"),
                 "--keys", str(keys), "-q", "--refine", "0"]) == 0
    assert "kept 5 of 60 frames" in capsys.readouterr().out
    assert main(["reduce", str(walk), "--max-error", "1%", "--out", str(tmp_path / "b.bvh"),
                 "--keys", str(keys), "-q"]) == 0
    summary = capsys.readouterr().out
    assert "kept 4 of 60 frames" in summary
    assert "fewer than the 5 with C_k within --max-error" in summary
    frames, _ = _select_frames(capsys, ["select", str(walk), "-k", "4", "-q", "--error",
                                        "cubic"])
    red = keyposes.reduce(anim, frames, refine=_defaults.REDUCE_REFINE)
    assert json.loads(keys.read_text())["keyframes"] == red.keyframes.tolist()
    err = np.linalg.norm(load_bvh(tmp_path / "b.bvh").positions - anim.positions, axis=-1)
    assert err.max() <= tol + 1e-12 and red.breakdowns.size == 0


def test_reduce_max_error_holds_for_the_rebuilt_motion(walk, tmp_path, capsys):
    out = tmp_path / "o.bvh"
    assert main(["reduce", str(walk), "--max-error", "1%", "--out", str(out), "-q"]) == 0
    summary = capsys.readouterr().out
    anim = load_bvh(walk)
    err = np.linalg.norm(load_bvh(out).positions - anim.positions, axis=-1).max()
    assert err <= 0.01 * anim.size() + 1e-12
    assert re.search(r"kept \d+ of 60 frames", summary)


def test_reduce_to_gltf_with_a_picture(walk, tmp_path, capsys):
    pytest.importorskip("pygltflib")
    pytest.importorskip("matplotlib")
    out, png = tmp_path / "o.glb", tmp_path / "o.png"
    assert main(["reduce", str(walk), "-k", "6", "--out", str(out), "--plot", str(png),
                 "-q", "--tangents", "continuous"]) == 0
    import pygltflib

    g = pygltflib.GLTF2().load(str(out))
    assert g.animations[0].samplers[0].interpolation == "CUBICSPLINE"
    assert png.stat().st_size > 1000
    line = capsys.readouterr().out
    assert "quaternion rotations, continuous tangents: max error" in line
    assert "CUBICSPLINE: three.js and Babylon.js play it as reported; Blender's importer " \
        "ignores its tangents" in line
    assert main(["reduce", str(walk), "-k", "6", "--out", str(out), "-q",
                 "--gltf-samplers", "linear", "--rotations", "euler"]) == 0
    line = capsys.readouterr().out
    assert "euler rotations, broken tangents" in line and "LINEAR samplers" in line
    g = pygltflib.GLTF2().load(str(out))
    assert {s.interpolation for s in g.animations[0].samplers} == {"LINEAR"}


@pytest.mark.parametrize(("argv", "code", "message"), [
    (["-k", "5"], 2, "the following arguments are required: --out"),
    (["-k", "5", "--max-error", "1", "--out", "o.bvh"], 2, "not allowed with argument"),
    (["--out", "o.bvh"], 2, "one of the arguments -k --max-error is required"),
    (["-k", "5", "--out", "o.txt"], 2, "--out must be a .bvh, .bvh.gz or .glb file name"),
    (["-k", "5", "--out", "o.bvh", "--keys", "k.txt"], 2, "--keys must be a .json file name"),
    (["--max-error", "-1", "--out", "o.bvh"], 2, "a finite number >= 0"),
    (["--max-error", "abc%", "--out", "o.bvh"], 2, "a number of file units"),
    (["-k", "500", "--out", "o.bvh"], 1, "more than the 60 analysed frames"),
    (["-k", "5", "--out", "o.bvh", "--refine", "-1"], 2, "whole number >= 0"),
    (["-k", "5", "--out", "o.bvh", "--refine", "2.5"], 2, "must be a whole number"),
    (["-k", "5", "--out", "o.bvh", "--refine", "3", "--tangents", "linear"], 2,
     "--refine needs --tangents broken"),
])
def test_reduce_usage_errors(walk, tmp_path, capsys, argv, code, message):
    os.chdir(tmp_path)
    assert main(["reduce", str(walk), *argv]) == code
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o.bvh").exists()


def test_reduce_never_overwrites_the_input(walk, capsys):
    before = walk.read_bytes()
    assert main(["reduce", str(walk), "-k", "5", "--out", str(walk)]) == 2
    assert "is the input file" in capsys.readouterr().err
    assert walk.read_bytes() == before


def test_a_skeleton_without_height_gets_no_nan_percentages(walk, tmp_path, capsys):
    flat = tmp_path / "flat.bvh"  # every offset zero: only the root's path moves
    flat.write_text(re.sub(r"OFFSET [-\d. ]+", "OFFSET 0 0 0", walk_text()))
    anim = load_bvh(flat)
    assert anim.size() == 0
    out = tmp_path / "o.bvh"
    assert main(["reduce", str(flat), "-k", "5", "--out", str(out), "-q"]) == 0
    line = capsys.readouterr().out.strip()
    assert "nan" not in line and "% of height" not in line
    assert re.search(r"max error [\d.e+-]+ \(Hips at frame \d+\), mean [\d.e+-]+; wrote ", line)
    red = keyposes.reduce(anim, [0, 30, 59])
    assert "nan" not in red.summary() and red.percent_text(red.max_error) == ""
    walked = keyposes.reduce(load_bvh(walk), [0, 30, 59])
    assert re.search(r"max error [\d.]+ \([\d.]+% of height, \w+ at frame \d+\), mean "
                     r"[\d.]+ \([\d.]+%\); linear", walked.summary())


def test_reduce_to_gltf_refuses_values_beyond_float32(walk, tmp_path, capsys):
    pytest.importorskip("pygltflib")
    big = tmp_path / "big.bvh"
    big.write_text(walk_text().replace("\n0.00000 20.00000", "\n1e300 20.00000", 1))
    assert load_bvh(big).motion[0, 0] == 1e300
    out = tmp_path / "o.glb"
    assert main(["reduce", str(big), "-k", "5", "--out", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    assert f"--out {out}: joint 'Hips''s translation keys" in err and "float32" in err
    assert not out.exists()


def test_reduce_scores_keys_by_the_cubic_error_on_positions_only(walk, tmp_path, capsys):
    # The cubic error takes joint positions only: with rotation locators (--mode both) the
    # analysis keeps its own default error.
    assert main(["reduce", str(walk), "-k", "5", "--out", str(tmp_path / "o.bvh"), "-q",
                 "--mode", "both"]) == 0
    assert ", interp error)" in capsys.readouterr().out
    assert main(["reduce", str(walk), "-k", "5", "--out", str(tmp_path / "o.bvh"), "-q"]) == 0
    assert ", cubic error)" in capsys.readouterr().out
