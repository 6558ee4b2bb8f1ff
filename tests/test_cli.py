"""The command line through its real entry points: ``main(argv)`` and ``python -m keyposes``."""

import csv
import dataclasses
import io
import json
import os
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import keyposes
from keyposes.cli import main
from keyposes.curve import curve_from_animation
from keyposes.io.bvh import load_bvh

os.environ.setdefault("MPLBACKEND", "Agg")

N_TINY = 40
TINY_FRAME_TIME = 1 / 30


def tiny_bvh_text(n=N_TINY):
    """A 4-joint skeleton that walks forward, bobs, and swings its spine and leg."""
    lines = [
        "HIERARCHY",
        "ROOT Hips",
        "{",
        "  OFFSET 0 0 0",
        "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        "  JOINT Spine",
        "  {",
        "    OFFSET 0 10 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    JOINT Head",
        "    {",
        "      OFFSET 0 10 0",
        "      CHANNELS 3 Zrotation Xrotation Yrotation",
        "      End Site",
        "      {",
        "        OFFSET 0 5 0",
        "      }",
        "    }",
        "  }",
        "  JOINT LeftLeg",
        "  {",
        "    OFFSET 3 -2 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    End Site",
        "    {",
        "      OFFSET 0 -18 0",
        "    }",
        "  }",
        "}",
        "MOTION",
        f"Frames: {n}",
        f"Frame Time: {TINY_FRAME_TIME:.7f}",
    ]
    for f in range(n):
        t = f / (n - 1)
        x = 30 * t
        y = 20 + 3 * np.sin(4 * np.pi * t)
        spine = 25 * np.sin(2 * np.pi * t)
        head = 15 * np.cos(3 * np.pi * t)
        leg = 40 * np.sin(4 * np.pi * t + 0.5)
        row = [x, y, 0, 0, 0, 10 * t, spine, 0, 0, 0, head, 0, 0, leg, 0]
        lines.append(" ".join(f"{v:.4f}" for v in row))
    return "\n".join(lines) + "\n"


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.bvh"
    path.write_text(tiny_bvh_text())
    return path


@pytest.fixture
def sample_file():
    from keyposes._sample import sample_path

    return Path(str(sample_path("jumps")))


def run_main(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def library_result(path, *, mode="translation", step=1, sigma=2.0, k_max=None):
    anim = load_bvh(path)
    curve = curve_from_animation(anim, mode=mode, step=step)
    return anim, keyposes.analyze(curve, sigma=sigma, k_max=k_max)


# ---------------------------------------------------------------------------------------------
# help


@pytest.mark.parametrize("command", ["diagram", "select", "compare", "demo"])
def test_help_of_every_subcommand_has_an_example(command, capsys):
    code, out, err = run_main([command, "--help"], capsys)
    assert code == 0
    assert "examples:" in out and f"keyposes {command}" in out
    assert err == ""


def test_top_level_help_lists_the_commands(capsys):
    code, out, _ = run_main(["--help"], capsys)
    assert code == 0
    for command in ("diagram", "select", "compare", "demo"):
        assert command in out


# ---------------------------------------------------------------------------------------------
# diagram


def test_diagram_json_matches_the_library(tiny, tmp_path, capsys):
    out_json = tmp_path / "out" / "d.json"
    code, out, err = run_main(
        ["diagram", tiny, "--step", "1", "-n", "4", "--json", out_json], capsys
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    anim, res = library_result(tiny)
    frames = res.keyposes(4)
    assert [kp["frame"] for kp in data["keyposes"]] == frames.tolist()
    assert [kp["rank"] for kp in data["keyposes"]] == list(range(1, len(frames) + 1))
    for kp in data["keyposes"]:
        assert kp["time"] == pytest.approx(kp["frame"] * anim.frame_time)
        assert kp["saliency"] == pytest.approx(res.diagram.values[kp["frame"]], rel=1e-12)
    np.testing.assert_allclose(data["saliency"], res.diagram.values, rtol=1e-12)
    np.testing.assert_allclose(data["raw"], res.diagram.raw, rtol=1e-12)
    assert data["frame"] == list(range(N_TINY))
    ks = res.selections.ks
    assert data["errors"]["k"] == ks.tolist()
    np.testing.assert_allclose(
        np.array(data["errors"]["error"], dtype=float), res.selections.errors[ks], rtol=1e-12
    )
    s = data["settings"]
    assert s["mode"] == "translation" and s["sigma"] == 2.0 and s["step"] == 1
    assert s["n_frames"] == N_TINY and s["joints"] == list(anim.names)
    assert data["frame_time"] == pytest.approx(TINY_FRAME_TIME, rel=1e-6)
    # The printed table: a header and one row per key pose, same frames.
    lines = out.strip().splitlines()
    assert lines[0].split()[:2] == ["rank", "frame"]
    assert [int(line.split()[1]) for line in lines[1:]] == frames.tolist()


def test_diagram_csv_and_frame_range_step(tiny, tmp_path, capsys):
    out_csv = tmp_path / "k.csv"
    out_json = tmp_path / "k.json"
    code, _, err = run_main(
        ["diagram", tiny, "--frames", "5:34", "--step", "2", "--sigma", "1", "--csv", out_csv,
         "--json", out_json, "-q"],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    assert data["frame"] == list(range(5, 35, 2))
    rows = list(csv.DictReader(io.StringIO(out_csv.read_text())))
    assert [int(r["frame"]) for r in rows] == [kp["frame"] for kp in data["keyposes"]]
    assert rows and all(5 <= int(r["frame"]) <= 34 for r in rows)
    assert float(rows[0]["saliency"]) == data["keyposes"][0]["saliency"]


def test_diagram_rotation_mode_and_pins(tiny, tmp_path, capsys):
    out_json = tmp_path / "r.json"
    code, _, err = run_main(
        ["diagram", tiny, "-m", "both", "-j", "Hips", "Head", "--fixed", "17",
         "--json", out_json, "-q"],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    assert data["settings"]["mode"] == "both"
    assert data["settings"]["joints"] == ["Hips", "Head"]
    assert data["settings"]["fixed"] == [17]


def test_diagram_plot_png_is_a_valid_picture(tiny, tmp_path, capsys):
    from keyposes import plot

    out_png = tmp_path / "pics" / "d.png"
    code, _, err = run_main(["diagram", tiny, "--plot", out_png, "-q"], capsys)
    assert code == 0, err
    anim, res = library_result(tiny)
    expected = plot.plot_summary(res, anim).get_size_inches() * 100
    assert png_size(out_png) == tuple(int(round(v)) for v in expected)


def test_diagram_separate_pictures_and_formats(tiny, tmp_path, capsys):
    code, _, err = run_main(
        ["diagram", tiny, "--plot", tmp_path / "d.svg", "--separate", "--panels", "diagram",
         "trail", "-q"],
        capsys,
    )
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".svg") == [
        "d-diagram.svg",
        "d-trail.svg",
    ]
    assert (tmp_path / "d-diagram.svg").read_text().lstrip().startswith("<?xml")
    code, _, err = run_main(["diagram", tiny, "--plot", tmp_path / "d.pdf", "-q"], capsys)
    assert code == 0, err
    assert (tmp_path / "d.pdf").read_bytes()[:5] == b"%PDF-"


def test_diagram_on_the_bundled_clip(sample_file, tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, out, err = run_main(
        ["diagram", sample_file, "--step", "16", "-n", "5", "--json", out_json], capsys
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    _, res = library_result(sample_file, step=16)
    assert [kp["frame"] for kp in data["keyposes"]] == res.keyposes(5).tolist()
    assert all(kp["frame"] % 16 == 0 for kp in data["keyposes"])
    assert len(out.strip().splitlines()) == 1 + len(data["keyposes"])


def test_auto_step_is_announced_and_recorded(sample_file, tmp_path, capsys):
    out_json = tmp_path / "a.json"
    # rotation locators on every joint: far too dear for every frame, so auto steps
    code, _, err = run_main(["diagram", sample_file, "-m", "both", "--json", out_json], capsys)
    assert code == 0
    step = json.loads(out_json.read_text())["settings"]["step"]
    assert step > 1
    assert "frame" in err and "--step 1" in err


# ---------------------------------------------------------------------------------------------
# select


def test_select_json_matches_the_library(tiny, tmp_path, capsys):
    out_json = tmp_path / "s.json"
    out_csv = tmp_path / "s.csv"
    code, out, err = run_main(
        ["select", tiny, "-k", "5", "3", "--json", out_json, "--csv", out_csv, "-q"], capsys
    )
    assert code == 0, err
    assert err == ""
    data = json.loads(out_json.read_text())
    _, res = library_result(tiny, k_max=5)
    assert [s["k"] for s in data["selections"]] == [3, 5]
    for s in data["selections"]:
        assert [kf["frame"] for kf in s["keyframes"]] == res.keyframes(s["k"]).tolist()
        assert s["error"] == pytest.approx(res.selections.error(s["k"]), rel=1e-12)
    lines = out.strip().splitlines()
    assert lines[0].startswith("k=3") and lines[1].startswith("k=5")
    rows = list(csv.DictReader(io.StringIO(out_csv.read_text())))
    assert len(rows) == 3 + 5


def test_select_with_pins_and_plot(tiny, tmp_path, capsys):
    out_json = tmp_path / "p.json"
    out_png = tmp_path / "p.png"
    code, _, err = run_main(
        ["select", tiny, "-k", "4", "--fixed", "7", "--json", out_json, "--plot", out_png,
         "-q"],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    assert 7 in [kf["frame"] for kf in data["selections"][0]["keyframes"]]
    w, h = png_size(out_png)
    assert w == 1200 and h > 300


def test_select_on_the_bundled_clip(sample_file, capsys):
    code, out, err = run_main(["select", sample_file, "--step", "16", "-k", "6", "-q"], capsys)
    assert code == 0, err
    _, res = library_result(sample_file, step=16, k_max=6)
    assert out.split("frames:")[1].split() == [str(f) for f in res.keyframes(6)]


def test_select_with_a_long_take_method_reports_status(sample_file, tmp_path, capsys):
    out_json = tmp_path / "seg.json"
    code, out, err = run_main(
        ["select", sample_file, "--step", "4", "--method", "segmented", "--window", "120",
         "-k", "30", "--json", out_json, "-q"],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    assert data["settings"]["method"] == "segmented"
    sel = data["selections"][0]
    assert sel["status"] in ("exact", "certified", "approximate")
    assert len(sel["keyframes"]) == 30
    code, _, err = run_main(
        ["select", sample_file, "--step", "4", "--method", "segmented", "--window", "120",
         "-k", "3"],
        capsys,
    )
    assert code == 1 and "-k 3 is less than" in err and "k_max" not in err and err.count("\n") == 1


# ---------------------------------------------------------------------------------------------
# compare


def test_compare_json_matches_the_library(tiny, tmp_path, capsys):
    out_json = tmp_path / "c.json"
    out_png = tmp_path / "c.png"
    code, out, err = run_main(
        ["compare", tiny, "--sigmas", "1", "3", "-n", "3", "--json", out_json,
         "--plot", out_png, "-q"],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out_json.read_text())
    assert [r["settings"]["sigma"] for r in data["runs"]] == [1.0, 3.0]
    for run in data["runs"]:
        _, res = library_result(tiny, sigma=run["settings"]["sigma"])
        np.testing.assert_allclose(run["saliency"], res.diagram.values, rtol=1e-12)
        assert [kp["frame"] for kp in run["keyposes"]] == res.keyposes(3).tolist()
    assert "run 1:" in out and "run 2:" in out
    w, h = png_size(out_png)
    assert (w, h) == (1200, int(round((2.4 * 2 + 1.0) * 100)))


def test_compare_modes_on_the_bundled_clip(sample_file, tmp_path, capsys):
    out_json = tmp_path / "m.json"
    code, _, err = run_main(
        ["compare", sample_file, "--modes", "translation", "rotation", "-r", "Head",
         "LeftHand", "--step", "24", "--json", out_json, "-q"],
        capsys,
    )
    assert code == 0, err
    runs = json.loads(out_json.read_text())["runs"]
    assert [r["settings"]["mode"] for r in runs] == ["translation", "rotation"]
    assert runs[0]["frame"] == runs[1]["frame"]


# ---------------------------------------------------------------------------------------------
# demo


def test_demo_writes_its_picture_here(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_main(["demo", "--step", "16", "-q"], capsys)
    assert code == 0, err
    assert err == ""
    w, h = png_size(tmp_path / "keyposes-demo.png")
    assert w == 1200 and h > 800
    assert out.splitlines()[0].split()[:2] == ["rank", "frame"]


def test_python_dash_m_keyposes(tiny, tmp_path):
    out_json = tmp_path / "m.json"
    proc = subprocess.run(
        [sys.executable, "-m", "keyposes", "diagram", str(tiny), "--json", str(out_json),
         "-n", "2", "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert len(json.loads(out_json.read_text())["keyposes"]) == 2
    proc = subprocess.run(
        [sys.executable, "-m", "keyposes", "diagram", str(tmp_path / "missing.bvh")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------------------------
# errors: one line on stderr, 2 for usage, 1 for bad input


def _malformed(tmp_path):
    p = tmp_path / "bad.bvh"
    p.write_text(tiny_bvh_text().replace("CHANNELS 3 Zrotation", "CHANNELS three Zrotation", 1))
    return p


ERROR_CASES = [
    # (argv with {tiny}/{tmp} placeholders, exit status, words in the message)
    (["diagram", "{tmp}/missing.bvh"], 1, "no such file"),
    (["diagram", "{bad}"], 1, "bvh"),
    (["diagram", "{tiny}", "-j", "Haed"], 1, "did you mean Head"),
    (["diagram", "{tiny}", "--trail-joint", "Spin", "--plot", "{tmp}/t.png"], 1, "Spine"),
    (["diagram", "{tiny}", "--frames", "0:1"], 1, "at least 3"),
    (["diagram", "{tiny}", "--fixed", "500"], 1, "pinned frame 500"),
    (["select", "{tiny}", "-k", "41"], 1, "k=41"),
    (["diagram", "{tiny}", "--plot", "{tmp}/x.jpg"], 2, ".png"),
    (["diagram", "{tiny}", "--json", "{tiny}"], 2, "refusing to overwrite"),
    (["diagram", "{tiny}", "--sigma", "-1"], 2, "sigma"),
    (["diagram", "{tiny}", "--frames", "9"], 2, "START:END"),
    (["diagram", "{tiny}", "--error", "line", "-m", "rotation"], 2, "translation"),
    (["diagram"], 2, "FILE"),
    (["diagram", "{tiny}", "--separate"], 2, "--plot"),
    (["diagram", "{tiny}", "--bogus"], 2, "unrecognized"),
    (["select", "{tiny}"], 2, "-k"),
    (["select", "{tiny}", "-k", "1"], 2, "-k must be a whole number >= 2"),
    (["compare", "{tiny}", "--modes", "rotation"], 2, "at least two"),
    (["frobnicate"], 2, "invalid choice"),
    ([], 2, "choose a command"),
]


@pytest.mark.parametrize(("argv", "status", "words"), ERROR_CASES)
def test_errors_are_one_line_with_their_status(argv, status, words, tiny, tmp_path, capsys):
    bad = _malformed(tmp_path)
    argv = [a.format(tiny=tiny, tmp=tmp_path, bad=bad) for a in argv]
    code, out, err = run_main(argv, capsys)
    assert code == status
    assert err.count("\n") == 1 and err.startswith("keyposes: error: ")
    assert words.lower() in err.lower()
    assert "Traceback" not in err
    assert tiny.read_text() == tiny_bvh_text()  # the input is never touched


def test_missing_matplotlib_is_bad_input_with_the_install_command(tiny, tmp_path, capsys,
                                                                 monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    code, _, err = run_main(["diagram", tiny, "--plot", tmp_path / "x.png"], capsys)
    assert code == 1
    assert 'pip install "keyposes[plot]"' in err and err.count("\n") == 1


def test_demo_without_matplotlib_says_its_picture_needs_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.chdir(tmp_path)
    code, _, err = run_main(["demo"], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "keyposes demo draws a picture" in err and 'pip install "keyposes[plot]"' in err
    assert "--plot" not in err  # (the demo was not given one)
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------------------------------------
# stderr: quiet, notes, progress


def test_quiet_prints_nothing_on_stderr(tiny, tmp_path, capsys):
    code, out, err = run_main(
        ["diagram", tiny, "--plot", tmp_path / "q.png", "--json", tmp_path / "q.json",
         "--csv", tmp_path / "q.csv", "--quiet"],
        capsys,
    )
    assert code == 0
    assert err == ""
    assert out  # the table still goes to stdout


def test_notes_name_the_files_written(tiny, tmp_path, capsys):
    code, _, err = run_main(["diagram", tiny, "--json", tmp_path / "n.json"], capsys)
    assert code == 0
    assert f"wrote {tmp_path / 'n.json'}" in err


def test_warnings_become_one_line_notes(tiny, capsys):
    tiny.write_text(tiny_bvh_text().replace(f"Frames: {N_TINY}", f"Frames: {N_TINY + 1}"))
    code, _, err = run_main(["diagram", tiny, "-n", "2"], capsys)
    assert code == 0
    assert err.startswith("keyposes: warning: ") and err.count("\n") == 1
    assert "41" in err
    code, _, err = run_main(["diagram", tiny, "-n", "2", "-q"], capsys)
    assert code == 0 and err == ""


class _FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal(tiny, monkeypatch, capsys):
    from keyposes.cli import console

    fake = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    assert main(["diagram", str(tiny), "-q"]) == 0  # quiet: nothing, even while compiling
    assert fake.getvalue() == ""
    fake = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    # kernels compiled above; quicker than PROGRESS_MIN_SECONDS (an hour here, so that a
    # busy machine cannot push the run over it): no line
    monkeypatch.setattr(console, "PROGRESS_MIN_SECONDS", 3600.0)
    assert main(["diagram", str(tiny)]) == 0
    assert "analysing" not in fake.getvalue()
    monkeypatch.setattr(console, "PROGRESS_MIN_SECONDS", 0.0)
    fake = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    assert main(["diagram", str(tiny)]) == 0
    shown = fake.getvalue()
    assert "analysing 40 frames" in shown and "[####" in shown and shown.endswith("\n")
    capsys.readouterr()
    assert main(["diagram", str(tiny)]) == 0  # capsys' stderr is no terminal
    assert "analysing" not in capsys.readouterr().err


def test_reading_a_long_take_shows_a_line_from_the_start(tiny, monkeypatch):
    """A file the reader is expected to take a second or more on (its size over
    run.READ_BYTES_PER_SECOND) says it is being read from the start; a quick one nothing."""
    from keyposes.cli import run

    fake = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    assert main(["diagram", str(tiny)]) == 0
    assert "reading" not in fake.getvalue()
    monkeypatch.setattr(run, "READ_BYTES_PER_SECOND", tiny.stat().st_size / 2.0)  # 2 s
    fake = _FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    assert main(["diagram", str(tiny)]) == 0
    shown = fake.getvalue()
    assert f"reading {tiny.name}" in shown
    assert shown.index("reading") < shown.find("analysing") or "analysing" not in shown


def test_importing_keyposes_loads_neither_cli_nor_matplotlib():
    code = (
        "import sys, keyposes; "
        "bad = [m for m in ('matplotlib', 'keyposes.cli', 'keyposes.plot') if m in sys.modules];"
        "print(bad)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_kernels_cache_in_the_temporary_folder_where_numba_has_no_place(tmp_path):
    # a read-only install used by an account without a writable home: Numba finds no cache
    # locator and refused every cache=True kernel at import ("cannot cache function ..."),
    # a RuntimeError the CLI called an internal bug; here no locator but a given folder's
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(NUMBA_CACHE_LOCATOR_CLASSES="UserProvidedCacheLocator", TMPDIR=str(tmp_path))
    code = ("import numba, keyposes._kernels.table, keyposes._kernels.lazy; "
            "print(numba.config.CACHE_DIR)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().startswith(str(tmp_path / "keyposes-numba-"))


# ---------------------------------------------------------------------------------------------
# outputs: never the input, never each other, never half-written


def _bvh_with_frames(path, n):
    """A valid BVH file of ``n`` frames (the tiny skeleton's first ``n`` rows)."""
    head, motion = tiny_bvh_text().split("MOTION\n")
    rows = motion.splitlines()[2:2 + n]
    path.write_text(head + f"MOTION\nFrames: {n}\nFrame Time: {TINY_FRAME_TIME:.7f}\n"
                    + "".join(r + "\n" for r in rows))
    return path


def test_separate_pictures_never_overwrite_the_input(tiny, tmp_path, capsys):
    # The input happens to have the name --separate derives from --plot.
    victim = tmp_path / "take-diagram.pdf"
    victim.write_text(tiny_bvh_text())
    code, _, err = run_main(
        ["diagram", victim, "--plot", tmp_path / "take.pdf", "--separate", "--panels",
         "diagram"],
        capsys,
    )
    assert code == 2 and err.count("\n") == 1
    assert "input file" in err and "take-diagram.pdf" in err
    assert victim.read_text() == tiny_bvh_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["take-diagram.pdf", "tiny.bvh"]


@pytest.mark.parametrize(
    "outputs",
    [
        ["--plot", "{tmp}/o.png", "--separate", "--json", "{tmp}/o-diagram.png"],
        ["--plot", "{tmp}/o.png", "--separate", "--panels", "poses", "--csv", "{tmp}/o-poses.png"],
        ["--json", "{tmp}/same", "--csv", "{tmp}/same"],
        ["--json", "{tmp}/a/../same", "--csv", "{tmp}/same"],
        ["--plot", "{tmp}/o.png", "--json", "{tmp}/o.png"],
    ],
)
def test_two_outputs_on_one_file_are_a_usage_error(outputs, tiny, tmp_path, capsys):
    (tmp_path / "a").mkdir()
    argv = ["diagram", tiny, *[a.format(tmp=tmp_path) for a in outputs]]
    code, out, err = run_main(argv, capsys)
    assert code == 2 and err.count("\n") == 1 and "same file" in err
    assert out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "tiny.bvh"]  # nothing written


def test_outputs_that_name_the_input_are_refused_for_every_command(tiny, tmp_path, capsys):
    link = tmp_path / "link.json"
    link.symlink_to(tiny)
    for argv in (
        ["select", tiny, "-k", "3", "--csv", tiny],
        ["compare", tiny, "--sigmas", "1", "2", "--json", link],
        ["diagram", tiny, "--csv", link],
    ):
        code, _, err = run_main(argv, capsys)
        assert code == 2 and "input file" in err and err.count("\n") == 1
    assert tiny.read_text() == tiny_bvh_text()


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
@pytest.mark.parametrize("opt", ["--json", "--csv"])
def test_a_full_disk_is_one_line_exit_1(opt, tiny, capsys):
    code, out, err = run_main(["diagram", tiny, "-q", opt, "/dev/full"], capsys)
    assert code == 1
    assert err == "keyposes: error: cannot write /dev/full: No space left on device\n"
    assert out == ""


class _FullDisk:
    """A file that takes a few characters, then fails as a full disk does."""

    def __init__(self, f):
        self._f = f

    def write(self, data):
        self._f.write(data[:7])
        raise OSError(28, "No space left on device")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()
        return False


@pytest.mark.parametrize("opt", ["--json", "--csv", "--plot"])
def test_a_failed_write_leaves_the_old_file_and_no_half_file(opt, tiny, tmp_path, capsys,
                                                             monkeypatch):
    import builtins

    import matplotlib.figure

    import keyposes._files as files

    name = {"--json": "out.json", "--csv": "out.csv", "--plot": "out.png"}[opt]
    target = tmp_path / "out" / name
    target.parent.mkdir()
    target.write_bytes(b"the previous run's output")
    if opt == "--plot":
        def savefig(self, fh, **kwargs):
            _FullDisk(fh).write(b"\x89PNG half a picture")

        monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    else:
        monkeypatch.setattr(files, "open", lambda *a, **k: _FullDisk(builtins.open(*a, **k)),
                            raising=False)
    code, _, err = run_main(["diagram", tiny, "-q", opt, target], capsys)
    assert code == 1
    assert err == f"keyposes: error: cannot write {target}: No space left on device\n"
    assert target.read_bytes() == b"the previous run's output"
    assert sorted(p.name for p in target.parent.iterdir()) == [name]  # no temporary left


def test_outputs_keep_links_and_permissions(tiny, tmp_path, capsys):
    real = tmp_path / "real.json"
    real.write_text("{}")
    real.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(real)
    code, _, err = run_main(["diagram", tiny, "-q", "--json", link], capsys)
    assert code == 0, err
    assert link.is_symlink() and json.loads(real.read_text())["keyposes"]
    assert real.stat().st_mode & 0o777 == 0o640
    new = tmp_path / "new.csv"
    old_umask = os.umask(0o022)
    try:
        assert run_main(["diagram", tiny, "-q", "--csv", new], capsys)[0] == 0
    finally:
        os.umask(old_umask)
    assert new.stat().st_mode & 0o777 == 0o644  # as open() makes it, not a private temp file


# ---------------------------------------------------------------------------------------------
# analysis errors: one line, in the command line's words


def _strict_json(path):
    def refuse(token):
        raise AssertionError(f"{token} in the JSON")

    return json.loads(Path(path).read_text(), parse_constant=refuse)


@pytest.mark.parametrize(
    "argv",
    [
        ["diagram", "{tiny}", "--sigma", "1e-300", "--json", "{tmp}/s.json"],
        ["diagram", "{tiny}", "--sigma", "1e-160", "--json", "{tmp}/s.json"],
        ["diagram", "{tiny}", "--sigma", "1e308", "--json", "{tmp}/s.json"],
        ["compare", "{tiny}", "--sigmas", "1", "1e-300", "--json", "{tmp}/s.json"],
    ],
)
def test_extreme_sigma_never_gives_a_traceback_or_bad_json(argv, tiny, tmp_path, capsys):
    code, _, err = run_main([a.format(tiny=tiny, tmp=tmp_path) for a in argv], capsys)
    assert code in (0, 1), err
    out_json = tmp_path / "s.json"
    if code == 1:
        assert err.startswith("keyposes: error: ") and err.count("\n") == 1
        assert "unexpected" not in err
        assert not out_json.exists()
    else:
        _strict_json(out_json)  # null where the library gave NaN, never NaN
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "1e999", "0", "abc"])
def test_sigma_must_be_finite_and_positive(value, tiny, capsys):
    code, _, err = run_main(["diagram", tiny, "--sigma", value], capsys)
    assert code == 2 and "--sigma" in err and err.count("\n") == 1
    code, _, err = run_main(["compare", tiny, "--sigmas", "1", value], capsys)
    assert code == 2 and err.count("\n") == 1  # "-inf" reads as an option: still usage
    assert "--sigmas" in err or value == "-inf"


def test_nan_in_the_results_is_written_as_null(tiny, tmp_path, capsys, monkeypatch):
    from keyposes.cli import output
    from keyposes.diagram import SaliencyDiagram

    real = keyposes.analyze

    def nan_diagram(*args, **kwargs):
        res = real(*args, **kwargs)
        d = res.diagram
        raw = d.raw.copy()
        raw[5] = np.nan
        diag = SaliencyDiagram(raw, np.full_like(d.values, np.nan), d.sigma, d.ks)
        return dataclasses.replace(res, diagram=diag)

    monkeypatch.setattr(keyposes, "analyze", nan_diagram)
    code, _, err = run_main(["diagram", tiny, "-q", "--json", tmp_path / "n.json",
                             "--csv", tmp_path / "n.csv"], capsys)
    assert code == 0, err
    data = _strict_json(tmp_path / "n.json")
    assert data["saliency"] == [None] * N_TINY and data["raw"][5] is None
    assert output.json_safe({"a": [1.0, float("inf"), (2, float("nan"))]}) == {
        "a": [1.0, None, [2, None]]
    }


@pytest.mark.parametrize("error", [ValueError("sigma must be fine"), TypeError("bad type"),
                                   ZeroDivisionError("float division by zero"),
                                   OverflowError("cannot convert float infinity to integer")])
def test_any_analysis_error_is_one_line_exit_1(error, tiny, tmp_path, capsys, monkeypatch):
    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(keyposes, "analyze", fail)
    for argv in (["diagram", tiny], ["select", tiny, "-k", "3"],
                 ["compare", tiny, "--sigmas", "1", "2"]):
        code, out, err = run_main(argv, capsys)
        assert code == 1 and out == "" and err.count("\n") == 1, err
        assert err.startswith("keyposes: error: ") and str(error) in err
    monkeypatch.undo()
    monkeypatch.setattr("keyposes.diagram.saliency_diagram", fail)  # compare's re-blur
    code, _, err = run_main(["compare", tiny, "--sigmas", "1", "2"], capsys)
    assert code == 1 and err.count("\n") == 1 and str(error) in err


def test_an_unexpected_exception_is_still_one_line(tiny, capsys, monkeypatch):
    from keyposes.cli import diagram

    def bug(*args, **kwargs):
        raise KeyError("oops")

    monkeypatch.setattr(diagram, "table", bug)
    code, _, err = run_main(["diagram", tiny], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "unexpected KeyError" in err and "KEYPOSES_DEBUG=1" in err


@pytest.mark.parametrize("n", [1, 2])
def test_too_few_frames_is_said_in_frames(n, tmp_path, capsys):
    short = _bvh_with_frames(tmp_path / "short.bvh", n)
    for argv in (["diagram", short], ["select", short, "-k", "2"]):
        code, _, err = run_main(argv, capsys)
        assert code == 1 and err.count("\n") == 1
        assert f"has {n} frame(s); need at least 3 frames" in err
        assert "start, stop" not in err and "at least 2" not in err


def test_frame_range_and_step_messages_name_their_options(tiny, capsys):
    code, _, err = run_main(["diagram", tiny, "--frames", "5:6"], capsys)
    assert code == 1 and "--frames 5:6 selects 2" in err and "at least 3 frames" in err
    code, _, err = run_main(["diagram", tiny, "--frames", "38:"], capsys)
    assert code == 1 and "--frames 38: selects 2" in err
    code, _, err = run_main(["diagram", tiny, "--step", "30"], capsys)
    assert code == 1 and "--step 30 leaves 2 of the 40 frames" in err
    assert "at least 3 frames" in err


def test_banded_messages_name_command_line_options(tmp_path, capsys):
    walk = tmp_path / "walk.bvh"
    walk.write_text(tiny_bvh_text(200))
    code, _, err = run_main(["select", walk, "-k", "11", "--method", "banded", "--band", "20"],
                            capsys)
    assert code == 1 and err.count("\n") == 1
    assert "--band" in err and "-k" in err
    for library_word in ("uncertified=", "k_max", "band="):
        assert library_word not in err
    code, _, err = run_main(["select", walk, "-k", "11", "150", "--method", "banded",
                             "--band", "20"], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "k=11 is out of reach of the banded method" in err and "--band" in err
    assert "cuts" not in err  # the banded method has none
    assert "--uncertified" in err


def test_uncertified_gives_the_bands_optimum_marked_approximate(tmp_path, capsys):
    walk = tmp_path / "walk.bvh"
    walk.write_text(tiny_bvh_text(200))
    out_json = tmp_path / "sel.json"
    args = ["select", walk, "-k", "11", "150", "--method", "banded", "--band", "20",
            "--step", "1", "-q", "--json", out_json]
    code, _, err = run_main(args, capsys)
    assert code == 1 and "--uncertified" in err
    code, _, err = run_main(args + ["--uncertified"], capsys)
    assert code == 0, err
    rows = {r["k"]: r for r in json.loads(out_json.read_text())["selections"]}
    assert rows[11]["status"] == "approximate" and len(rows[11]["keyframes"]) == 11
    assert rows[150]["status"] in ("certified", "approximate")


def test_rotation_joints_need_locators(tiny, capsys):
    code, _, err = run_main(["diagram", tiny, "-r", "Head"], capsys)
    assert code == 2 and "--rotation-joints" in err and "--mode" in err
    code, _, err = run_main(["select", tiny, "-k", "3", "-m", "translation", "-r", "Head"],
                            capsys)
    assert code == 2 and "--rotation-joints" in err
    code, _, err = run_main(["compare", tiny, "--sigmas", "1", "2", "-r", "Head"], capsys)
    assert code == 2 and "--rotation-joints" in err
    # With a mode that has locators among the runs, -r is for those runs.
    code, out, err = run_main(["compare", tiny, "--modes", "translation", "rotation", "-r",
                               "Head", "-q"], capsys)
    assert code == 0, err
    assert "run 1: translation, sigma 2\n" in out and "locators on Head" in out


def test_compare_refuses_joints_with_joint_sets(tiny, capsys):
    code, out, err = run_main(["compare", tiny, "--joint-sets", "Hips,Head", "Spine", "-j",
                               "Head"], capsys)
    assert code == 2 and "--joint-sets" in err and "--joints" in err and out == ""


def test_compare_refuses_line_error_beside_locators_in_its_own_words(tiny, capsys):
    # it said "use it with --mode translation", an option compare does not have
    code, out, err = run_main(["compare", tiny, "--errors", "interp", "line", "--modes",
                               "translation", "rotation"], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "--errors line works on joint positions only" in err and "--mode " not in err


@pytest.mark.parametrize(("one", "many"), [(["-m", "rotation"], ["--modes", "translation",
                                                                 "both"]),
                                           (["--error", "line"], ["--errors", "interp", "line"]),
                                           (["--sigma", "3"], ["--sigmas", "1", "4"])])
def test_compare_refuses_a_setting_and_its_list(one, many, tiny, capsys):
    code, out, err = run_main(["compare", tiny, *one, *many], capsys)
    assert code == 2 and many[0] in err and out == ""
    # each alone is fine: the single value is shared by the runs of another list
    other = ["--sigmas", "1", "4"] if many[0] != "--sigmas" else ["--errors", "interp", "line"]
    code, _, err = run_main(["compare", tiny, "-q", *one, *other], capsys)
    assert code == 0, err


# ---------------------------------------------------------------------------------------------
# inputs that are not plain readable files


def test_a_fifo_is_refused_at_once(tmp_path, capsys):
    fifo = tmp_path / "x.bvh"
    os.mkfifo(fifo)
    code, out, err = run_main(["diagram", fifo], capsys)  # blocked in open() before
    assert code == 1 and out == "" and err.count("\n") == 1
    assert "not a regular file" in err and str(fifo) in err


def test_a_device_is_refused(capsys):
    code, _, err = run_main(["diagram", "/dev/zero"], capsys)
    assert code == 1 and err.count("\n") == 1 and "not a regular file" in err


def test_an_unreadable_file_is_bad_input_not_a_bug(tiny, capsys, monkeypatch):
    import keyposes.io.bvh

    def denied(path, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(keyposes.io.bvh, "load_bvh", denied)
    code, _, err = run_main(["diagram", tiny], capsys)
    assert code == 1 and err.count("\n") == 1
    assert err == f"keyposes: error: {tiny}: cannot read: Permission denied\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may search any folder")
def test_a_folder_without_search_permission(tiny, capsys):
    folder = tiny.parent
    folder.chmod(0o600)
    try:
        code, _, err = run_main(["diagram", tiny], capsys)
    finally:
        folder.chmod(0o700)
    assert code == 1 and "Permission denied" in err and "unexpected" not in err


def test_out_of_memory_while_reading_is_not_table_advice(tiny, capsys, monkeypatch):
    import keyposes.io.bvh

    def huge(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(keyposes.io.bvh, "load_bvh", huge)
    code, _, err = run_main(["diagram", tiny], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "out of memory while reading" in err and "table" not in err


def test_out_of_memory_while_analysing_names_the_table(tiny, capsys, monkeypatch):
    def huge(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(keyposes, "analyze", huge)
    code, _, err = run_main(["diagram", tiny, "--method", "exact"], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "the exact method needs about" in err
    code, _, err = run_main(["diagram", tiny, "--method", "segmented"], capsys)
    assert code == 1 and "table" not in err and "out of memory analysing" in err


# ---------------------------------------------------------------------------------------------
# which method ran, and why


def test_json_says_which_method_ran_and_why(tiny, tmp_path, capsys):
    out = tmp_path / "m.json"
    code, _, err = run_main(["diagram", tiny, "--json", out], capsys)
    assert code == 0 and "method:" not in err  # the exact method on a short take: no note
    used = json.loads(out.read_text())["method"]
    assert used == {"name": "exact", "requested": "auto",
                    "reason": f"auto: {N_TINY} analysed frames <= 20000",
                    "parameters": {"k_max": N_TINY}}


def test_a_long_take_method_is_said_on_stderr_with_its_parameters(tiny, tmp_path, capsys):
    out = tmp_path / "m.json"
    code, _, err = run_main(["select", tiny, "-k", "8", "--method", "segmented",
                             "--window", "20", "--json", out], capsys)
    assert code == 0
    assert "keyposes: method: segmented (--method segmented; window 20, threshold 0.5)" in err
    used = json.loads(out.read_text())["method"]
    assert used["name"] == "segmented" and used["parameters"]["window"] == 20


def test_a_fallback_to_the_exact_method_is_said(tiny, tmp_path, capsys):
    out = tmp_path / "m.json"
    code, _, err = run_main(["diagram", tiny, "--method", "banded", "--band", "500",
                             "--json", out], capsys)
    assert code == 0
    used = json.loads(out.read_text())["method"]
    assert used["name"] == "exact" and used["requested"] == "banded"
    assert "--band covers the take, so the exact method ran" in used["reason"]
    assert "keyposes: method: exact (--method banded; the banded method's --band" in err


# ---------------------------------------------------------------------------------------------
# key poses: spacing and strength


def test_min_distance_in_frames_or_seconds_spaces_the_key_poses(sample_file, tmp_path, capsys):
    def frames(*extra):
        out = tmp_path / "d.json"
        code, _, err = run_main(["diagram", sample_file, "--step", "4", "-n", "10", "-q",
                                 "--json", out, *extra], capsys)
        assert code == 0, err
        return [r["frame"] for r in json.loads(out.read_text())["keyposes"]]

    every = frames("--min-distance", "0")
    spaced = frames("--min-distance", "60")
    in_seconds = frames("--min-distance", "0.5s")  # 120 fps: 60 frames
    assert spaced == in_seconds
    assert min(abs(a - b) for i, a in enumerate(spaced) for b in spaced[:i]) >= 60
    assert min(abs(a - b) for i, a in enumerate(every) for b in every[:i]) < 60


@pytest.mark.parametrize("bad", ["-1", "abc", "inf", "2ss"])
def test_min_distance_must_be_a_distance(bad, tiny, capsys):
    code, _, err = run_main(["diagram", tiny, "--min-distance", bad], capsys)
    assert code == 2 and "--min-distance" in err and err.count("\n") == 1


def test_outputs_show_prominence_and_rank_gaps(tiny, tmp_path, capsys):
    code, out, _ = run_main(["diagram", tiny, "-n", "3", "--json", tmp_path / "p.json",
                             "--csv", tmp_path / "p.csv", "-q"], capsys)
    assert code == 0
    assert out.splitlines()[0].split() == ["rank", "frame", "time", "(s)", "saliency",
                                           "prominence"]
    rows = json.loads((tmp_path / "p.json").read_text())["keyposes"]
    for r in rows:
        assert 0 < r["prominence"] <= r["saliency"] and 0 <= r["gap"] <= 1
    with open(tmp_path / "p.csv") as f:
        header = next(csv.reader(f))
    assert header == ["rank", "frame", "time", "saliency", "prominence", "gap"]


def test_near_ties_are_said(tiny, capsys, monkeypatch):
    from keyposes.cli import explain

    assert explain.near_ties([{"rank": 1, "gap": 0.5}, {"rank": 2, "gap": 0.0}]) is None
    monkeypatch.setattr("keyposes.diagram.NEAR_TIE", 2.0)  # every rank a near tie
    code, _, err = run_main(["diagram", tiny, "-n", "3"], capsys)
    assert code == 0 and "near ties: ranks 1 and 2" in err


def test_diagram_of_a_still_take_says_so_instead_of_suggesting_a_smaller_sigma(tmp_path, capsys):
    text = tiny_bvh_text().split("MOTION")[0]
    still = " ".join(["1.0"] * 15)
    path = tmp_path / "still.bvh"
    path.write_text(text + "MOTION\nFrames: 30\nFrame Time: 0.0333333\n"
                    + f"{still}\n" * 30)
    code, out, err = run_main(["diagram", path], capsys)
    assert code == 0, err
    assert "warning: every C_k is 0 (up to rounding): the curve never leaves the line" in err
    assert "smaller --sigma" not in err
    code, out, err = run_main(["diagram", path, "--frames", "10:20", "-q"], capsys)
    assert code == 0 and err == ""


def test_a_joint_name_two_joints_share_is_refused_not_guessed(tmp_path, capsys):
    path = tmp_path / "dup.bvh"  # joints Hips, Spine, Spine (the old Head), LeftLeg
    path.write_text(tiny_bvh_text().replace("JOINT Head", "JOINT Spine"))
    assert load_bvh(path).names.count("Spine") == 2
    for argv in (["select", path, "-k", "3", "-j", "Spine"],
                 ["select", path, "-k", "3", "-j", "spine", "Hips"],
                 ["select", path, "-k", "3", "-m", "rotation", "-r", "Spine"],
                 ["diagram", path, "--plot", tmp_path / "d.png", "--trail-joint", "Spine"],
                 ["compare", path, "--joint-sets", "Hips", "Spine,LeftLeg"]):
        code, out, err = run_main(argv, capsys)
        assert code == 1, err
        assert re.search(r"'[Ss]pine' is ambiguous: 2 joints of the file have that name "
                         r"\('Spine', 'Spine': joints 1, 2 in file order\); rename one", err)
    assert not (tmp_path / "d.png").exists()
    code, out, err = run_main(["select", path, "-k", "3", "-j", "Hips", "LeftLeg"], capsys)
    assert code == 0, err


def test_frames_past_the_end_of_the_file_are_said_not_silently_cut(tiny, tmp_path, capsys):
    out_json = tmp_path / "f.json"
    code, out, err = run_main(["select", tiny, "-k", "3", "--frames", "5:100", "--json",
                               out_json], capsys)
    assert code == 0, err
    assert (f"keyposes: warning: --frames 5:100 goes past the file's last frame "
            f"{N_TINY - 1}; analysing frames 5..{N_TINY - 1}") in err
    assert json.loads(out_json.read_text())["settings"]["frames"] == [5, N_TINY - 1]
    code, out, err = run_main(["compare", tiny, "--sigmas", "1", "2", "--frames", "0:99"],
                              capsys)
    assert code == 0 and err.count("goes past the file's last frame") == 1  # once, not per run
    for frames in ("5:", f"5:{N_TINY - 1}", ":20"):
        code, out, err = run_main(["select", tiny, "-k", "3", "--frames", frames], capsys)
        assert code == 0 and "goes past" not in err


@pytest.mark.skipif(not os.path.exists("/dev/stdout"), reason="no /dev/stdout")
def test_csv_to_dev_stdout_on_a_pipe(tiny):
    # /dev/stdout on a pipe resolves to /proc/PID/fd/pipe:[N], which cannot be opened: the
    # write failed with 'cannot write /dev/stdout: No such file or directory'.
    proc = subprocess.run(
        [sys.executable, "-m", "keyposes", "select", str(tiny), "-k", "3", "--csv",
         "/dev/stdout", "-q"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "k,error,frame,time" and len(lines) == 1 + 3 + 1
    assert lines[-1].startswith("k=3  C_k=")


@pytest.mark.parametrize("opt", ["--json", "--csv"])
def test_dash_is_not_taken_for_a_file_name(tiny, tmp_path, capsys, monkeypatch, opt):
    monkeypatch.chdir(tmp_path)  # '-' was written here as a file of that name
    code, out, err = run_main(["diagram", tiny, opt, "-"], capsys)
    assert code == 2
    assert f"{opt} -: outputs are files ('-' is not standard output here)" in err
    assert not (tmp_path / "-").exists()


def test_no_spike_note_gives_advice_that_can_help(tmp_path, capsys):
    # with 3 frames no --sigma makes the middle frame a spike: the note said to try one
    three = _bvh_with_frames(tmp_path / "three.bvh", 3)
    code, _, err = run_main(["diagram", three], capsys)
    assert code == 0, err
    assert "with 3 analysed frames the middle one" in err and "--sigma" not in err
    longer = _bvh_with_frames(tmp_path / "longer.bvh", 40)
    code, _, err = run_main(["diagram", longer, "--sigma", "1000"], capsys)
    assert code == 0, err
    assert "no spikes besides its ends; try a smaller --sigma" in err


def test_a_misspelt_option_gets_the_closest_names_and_the_commands_help(tiny, capsys):
    code, out, err = run_main(["diagram", tiny, "--sigam", "3"], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert ("unrecognized arguments: --sigam 3; --sigam: did you mean --sigma? "
            "(see 'keyposes diagram --help')") in err
    code, _, err = run_main(["select", tiny, "-k", "4", "--jason=x.json"], capsys)
    assert code == 2 and "did you mean --json" in err and "'keyposes select --help'" in err
    code, _, err = run_main(["diagram", tiny, "stray"], capsys)
    assert code == 2 and "unrecognized arguments: stray (see 'keyposes diagram --help')" in err


def test_a_misspelt_choice_gets_the_closest_one(tiny, capsys):
    code, _, err = run_main(["selct", tiny], capsys)
    assert code == 2 and "invalid choice: 'selct'" in err and "did you mean 'select'?" in err
    code, _, err = run_main(["diagram", tiny, "-m", "rotaton"], capsys)
    assert code == 2 and "did you mean 'rotation'?" in err
    code, _, err = run_main(["diagram", tiny, "-m", "xyz"], capsys)
    assert code == 2 and "did you mean" not in err


def test_did_you_mean_reads_both_argparse_wordings():
    from keyposes.cli.options import did_you_mean

    for listed in ("'diagram', 'select'", "diagram, select"):
        message = f"argument COMMAND: invalid choice: 'selct' (choose from {listed})"
        assert did_you_mean(message) == "; did you mean 'select'?"
    assert did_you_mean("unrecognized arguments: x") == ""
