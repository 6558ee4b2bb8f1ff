"""The command line on long takes: every k asked for, which method ran (stderr, JSON,
title), and --method exact refused up front when the machine lacks the memory."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

import keyposes
import naive
from keyposes import _defaults
from keyposes.cli import main

os.environ.setdefault("MPLBACKEND", "Agg")


def run_main(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def sample_file():
    from keyposes._sample import sample_path

    return Path(str(sample_path("jumps")))


@pytest.fixture
def long_take(monkeypatch):
    """Every 8th frame of the bundled clip (344 frames) is a long take: limit 200,
    subsample of 60 frames (step 6), small k up to 8."""
    monkeypatch.setattr(_defaults, "AUTO_EXACT_MAX", 200)
    monkeypatch.setattr(_defaults, "REFINE_FRAMES", 60)
    monkeypatch.setattr(_defaults, "REFINE_K", 8)


def test_small_k_on_a_long_take_is_given(long_take, sample_file, tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, out, err = run_main(["select", sample_file, "--step", "8", "-k", "2", "3", "6",
                               "--json", out_json], capsys)
    assert code == 0, err
    assert ("keyposes: method: refined (auto: 344 analysed frames > 200, the exact method's "
            "limit): k 2..6 by the exact DP on every 6th frame, each keyframe then refined "
            "within +-6 frames at full resolution; every C_k is the true error of its set"
            ) in err
    data = json.loads(out_json.read_text())
    used = data["method"]
    assert used["name"] == "refined" and used["requested"] == "auto"
    assert used["parameters"] == {"step": 6, "refine_window": 6, "refined_k": [2, 6],
                                  "k_max": 6}
    X = keyposes.curve_from_animation(keyposes.load_bvh(sample_file), step=8).positions
    for s in data["selections"]:
        assert s["status"] == ("exact" if s["k"] == 2 else "approximate")  # one 2-set
        assert s["by"] == "refined"
        rows = [kf["frame"] // 8 for kf in s["keyframes"]]
        assert len(rows) == s["k"]
        assert s["error"] == pytest.approx(naive.curve_set_cost(X, rows), rel=1e-9)
    assert "(approximate)" in out.splitlines()[1] and "(" not in out.splitlines()[0]


def test_every_k_with_larger_k(long_take, sample_file, tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, out, err = run_main(["select", sample_file, "--step", "8", "-k", "3", "40",
                               "--window", "60", "--json", out_json, "-q"], capsys)
    assert code == 0, err
    data = json.loads(out_json.read_text())
    p = data["method"]["parameters"]
    assert p["window"] == 60 and p["segmented_k"][1] == 40 and p["refined_k"][0] == 2
    assert [s["k"] for s in data["selections"]] == [3, 40]
    assert data["selections"][1]["by"] in ("refined", "segmented", "banded")


def test_explicit_segmented_says_where_every_k_is(sample_file, capsys):
    code, _, err = run_main(["select", sample_file, "--step", "8", "--method", "segmented",
                             "--window", "60", "-k", "3"], capsys)
    assert code == 1 and "--method refined or auto gives every k" in err


def test_the_title_names_the_method(long_take, sample_file, tmp_path, capsys, monkeypatch):
    import keyposes.plot

    seen = {}

    def plot_selections(*args, title, **kwargs):
        seen["title"] = title
        import matplotlib.figure

        return matplotlib.figure.Figure()

    monkeypatch.setattr(keyposes.plot, "plot_selections", plot_selections)
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "4", "--plot",
                             tmp_path / "s.png", "-q"], capsys)
    assert code == 0, err
    assert seen["title"].endswith("(translation, step 8; refined method (subsample step 6; C_k "
                                  "approximate))")


def test_auto_without_the_exact_methods_memory_runs_refined(sample_file, tmp_path, capsys,
                                                            monkeypatch):
    from keyposes import methods

    monkeypatch.setattr(methods, "available_memory", lambda: 2.0**20)
    monkeypatch.setattr(_defaults, "REFINE_FRAMES", 60)
    monkeypatch.setattr(_defaults, "REFINE_K", 8)
    out_json = tmp_path / "s.json"
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "3", "--json",
                             out_json], capsys)
    assert code == 0, err
    nbytes, _ = methods.exact_needs(344)
    assert (f"keyposes: method: refined (auto: 344 analysed frames <= "
            f"{_defaults.AUTO_EXACT_MAX}, but the exact method would need about "
            f"{nbytes / 2**30:.1f} GiB of memory and 0.0 GiB is available): k 2..3") in err
    used = json.loads(out_json.read_text())["method"]
    assert used["name"] == "refined" and used["reason"].startswith("auto: 344 analysed")


def test_exact_too_large_for_this_machine_is_refused_up_front(sample_file, capsys,
                                                               monkeypatch):
    from keyposes import methods

    monkeypatch.setattr(methods, "available_memory", lambda: 2.0**20)

    def never(*args, **kwargs):
        raise AssertionError("the analysis ran")

    monkeypatch.setattr(keyposes, "analyze", never)
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "4", "--method",
                             "exact"], capsys)
    nbytes, _ = methods.exact_needs(344, 4)
    assert code == 1 and err.count("\n") == 1
    assert (f"--method exact on 344 analysed frames needs about {nbytes / 2**30:.1f} GiB of "
            "memory and about ") in err
    assert "this machine has 0.0 GiB available. Use --method refined" in err


def test_exact_needs_grows_with_the_take():
    from keyposes import methods

    b1, s1 = methods.exact_needs(10_000)
    b2, s2 = methods.exact_needs(20_000)
    assert b1 >= 8 * 10_000**2 and 3.5 < b2 / b1 < 4.5 and s2 > 2 * s1
    assert methods.cost("exact", 20_000) == pytest.approx(s2 / methods.SECONDS_PER_EVALUATION)
    assert np.isfinite(methods.available_memory() or 0.0)


@pytest.mark.parametrize("method, option", [("exact", ["--window", "30"]),
                                            ("exact", ["--uncertified"]),
                                            ("segmented", ["--band", "20"]),
                                            ("banded", ["--threshold", "0.3"]),
                                            ("segmented", ["--refine-k", "3"]),
                                            ("banded", ["--certify"])])
def test_an_option_the_method_does_not_use_is_a_usage_error(sample_file, capsys, method,
                                                            option):
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "4", "--method",
                             method, *option], capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert f"{option[0]} is an option of the " in err
    assert f"--method {method} does not use it" in err


def test_refine_k_and_certify_from_the_command_line(long_take, sample_file, tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "3", "40",
                             "--window", "60", "--refine-k", "3", "--certify", "--band", "30",
                             "--json", out_json], capsys)
    assert code == 0, err
    data = json.loads(out_json.read_text())
    p = data["method"]["parameters"]
    assert p["refined_k"] == [2, 3] and p["subsample_k"][0] == 4
    assert p.get("band", 30) == 30 and "is ignored" not in err  # --band goes to --certify
    assert data["settings"]["refine_k"] == 3 and data["settings"]["certify"] is True
    assert "k 4.." in err and "by that DP alone" in err
    X = keyposes.curve_from_animation(keyposes.load_bvh(sample_file), step=8).positions
    for s in data["selections"]:
        rows = [kf["frame"] // 8 for kf in s["keyframes"]]
        assert s["error"] == pytest.approx(naive.curve_set_cost(X, rows), rel=1e-9)
        if s["status"] == "certified":
            assert s["by"] == "banded"


def test_refine_k_must_be_a_whole_number(sample_file, capsys):
    code, _, err = run_main(["select", sample_file, "--refine-k", "-1", "-k", "3"], capsys)
    assert code == 2 and "--refine-k must be a whole number >= 0, got '-1'" in err


def test_band_without_certify_is_said_in_options(long_take, sample_file, capsys):
    code, _, err = run_main(["select", sample_file, "--step", "8", "-k", "3", "40",
                             "--window", "60", "--band", "30"], capsys)
    assert code == 0, err
    assert ("keyposes: warning: --band 30 is a setting of the refined method's certificate "
            "(--certify); it is ignored") in err
