"""The command line's parts of docs/paper.md: --weighting, --joints-table, the distance
matrix of compare, compare across takes and the nearest takes of a batch store."""

import json
import os

import numpy as np
import pytest

import keyposes
from keyposes.cli import main
from keyposes.curve import curve_from_animation
from keyposes.io.bvh import load_bvh

os.environ.setdefault("MPLBACKEND", "Agg")


def _take(path, n, phase):
    """A 3-joint skeleton walking forward and bobbing (phase shifts the bobbing)."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
             "  JOINT Spine", "  {", "    OFFSET 0 10 0",
             "    CHANNELS 3 Zrotation Xrotation Yrotation", "    End Site", "    {",
             "      OFFSET 0 5 0", "    }", "  }", "}", "MOTION", f"Frames: {n}",
             "Frame Time: 0.0333333"]
    for f in range(n):
        t = f / (n - 1)
        row = [30 * t, 20 + 3 * np.sin(4 * np.pi * t + phase), 0, 0, 0, 0,
               25 * np.sin(2 * np.pi * t + phase), 0, 0]
        lines.append(" ".join(f"{v:.4f}" for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path


def run_main(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_diagram_weighting_gain_is_the_library_diagram(tmp_path, capsys):
    f = _take(tmp_path / "a.bvh", 40, 0.0)
    code, out, _ = run_main(["diagram", f, "--weighting", "gain", "--json",
                             tmp_path / "d.json"], capsys)
    assert code == 0
    obj = json.loads((tmp_path / "d.json").read_text())
    assert obj["settings"]["weighting"] == "gain"
    res = keyposes.analyze(curve_from_animation(load_bvh(f), mode="translation"),
                           weighting="gain")
    np.testing.assert_allclose(obj["saliency"], res.diagram.values, rtol=1e-9, atol=1e-15)
    code, _, err = run_main(["diagram", f, "--weighting", "gains"], capsys)
    assert code == 2 and "invalid choice: 'gains'" in err


def test_diagram_joints_table(tmp_path, capsys):
    f = _take(tmp_path / "a.bvh", 40, 0.0)
    code, out, _ = run_main(["diagram", f, "-n", "3", "--joints-table", "--json",
                             tmp_path / "d.json"], capsys)
    assert code == 0
    assert "which joints drive each key pose" in out
    obj = json.loads((tmp_path / "d.json").read_text())
    rows = obj["joint_shares"]
    assert [r["frame"] for r in rows] == [k["frame"] for k in obj["keyposes"]]
    for r in rows:
        assert set(r) == {"frame", "Hips", "Spine"}
        assert r["Hips"] + r["Spine"] == pytest.approx(1.0)


def test_diagram_joints_table_refuses_line_error(tmp_path, capsys):
    # The shares split interpolation error (as joint_shares does, which refuses line error):
    # with --error line they were computed for another error than the one that chose the sets.
    f = _take(tmp_path / "a.bvh", 40, 0.0)
    code, out, err = run_main(["diagram", f, "--joints-table", "--error", "line", "--json",
                               tmp_path / "d.json"], capsys)
    assert code == 2 and out == ""
    assert "--joints-table splits the interpolation error" in err
    assert "does not apply to --error line" in err
    assert not (tmp_path / "d.json").exists()


def test_diagram_joints_picture(tmp_path, capsys):
    f = _take(tmp_path / "a.bvh", 40, 0.0)
    code, out, _ = run_main(["diagram", f, "-n", "3", "--joints-table", "--plot",
                             tmp_path / "d.png", "--panels", "diagram"], capsys)
    assert code == 0
    data = (tmp_path / "d-joints.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_weightings_and_distance_matrix(tmp_path, capsys):
    f = _take(tmp_path / "a.bvh", 40, 0.0)
    code, out, _ = run_main(["compare", f, "--weightings", "uniform", "gain", "--json",
                             tmp_path / "c.json"], capsys)
    assert code == 0
    assert "diagram distances" in out
    obj = json.loads((tmp_path / "c.json").read_text())
    D = np.array(obj["distances"])
    assert D.shape == (2, 2) and D[0, 0] == 0 and D[0, 1] == D[1, 0] > 0
    ref = keyposes.diagram_distance(np.array(obj["runs"][0]["saliency"]),
                                    np.array(obj["runs"][1]["saliency"]))
    assert D[0, 1] == pytest.approx(ref)
    code, _, err = run_main(["compare", f, "--weighting", "gain", "--weightings", "uniform",
                             "gain"], capsys)
    assert code == 2 and "--weightings only" in err


def test_compare_across_takes(tmp_path, capsys):
    a = _take(tmp_path / "a.bvh", 40, 0.0)
    b = _take(tmp_path / "b.bvh", 60, 0.1)
    c = _take(tmp_path / "c.bvh", 50, 2.0)
    code, out, _ = run_main(["compare", a, b, c, "-n", "4", "--json", tmp_path / "t.json"],
                            capsys)
    assert code == 0
    obj = json.loads((tmp_path / "t.json").read_text())
    D = np.array(obj["distances"])
    assert D.shape == (3, 3) and np.allclose(D, D.T) and D[0, 1] < D[0, 2]
    assert "key poses of take 1 matched to take 2" in out
    code, _, err = run_main(["compare", a, b, "--sigmas", "1", "2"], capsys)
    assert code == 2 and "several files" in err
    code, out, _ = run_main(["compare", a, b, "--axis", "seconds"], capsys)
    assert code == 0 and "in seconds" in out


def test_compare_nearest_in_a_store(tmp_path, capsys):
    takes = [_take(tmp_path / f"{n}.bvh", 40 + 5 * i, ph)
             for i, (n, ph) in enumerate((("a", 0.0), ("b", 0.1), ("c", 2.0)))]
    store = tmp_path / "store"
    code, _, _ = run_main(["batch", *takes, "--out", store, "--scheduler", "sequential", "-q"],
                          capsys)
    assert code == 0
    code, out, _ = run_main(["compare", "--store", store, "--nearest", "a.bvh", "--json",
                             tmp_path / "n.json"], capsys)
    assert code == 0
    near = json.loads((tmp_path / "n.json").read_text())["nearest"]
    assert [n["take"].rsplit("/", 1)[-1] for n in near] == ["b.bvh", "c.bvh"]
    code, _, err = run_main(["compare", "--store", store, "--nearest", "zz.bvh"], capsys)
    assert code == 1 and "is not a take" in err
    code, _, err = run_main(["compare", "--store", store], capsys)
    assert code == 2 and "go together" in err
