"""One message style: an argument that is refused says ``NAME must be ..., got ...``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from keyposes.cli import main

SRC = Path(__file__).resolve().parents[1] / "src" / "keyposes"

# "name: expected ..." (the second style); BVH parse errors ("file, line 20: expected a
# number, found ...") describe a file's content, not an argument, and keep their form.
OTHER_STYLE = re.compile(r"""Error\(\s*f?["'](?!\{source\}|\{where\})[^"']{1,40}: expected """)


def test_no_argument_message_in_the_other_style():
    found = [f"{p.relative_to(SRC)}:{t[:m.start()].count(chr(10)) + 1}"
             for p in sorted(SRC.rglob("*.py"))
             for t in [p.read_text()]
             for m in OTHER_STYLE.finditer(t)]
    assert found == []


@pytest.mark.parametrize(("argv", "message"), [
    (["diagram", "x.bvh", "--sigma", "-1"], "--sigma must be a positive number, got '-1'"),
    (["select", "x.bvh", "-k", "1"], "-k must be a whole number >= 2 (both ends), got '1'"),
    (["diagram", "x.bvh", "--max-read", "2X"], "--max-read must be a size such as 500M"),
    (["diagram", "x.bvh", "--frames", "9:3"], "--frames must be START:END with END after "
                                              "START, got '9:3'"),
])
def test_command_line_types_say_option_must_be(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "argument " not in err


# ---------------------------------------------------------------------------------------------
# issue 24, defect 7: the messages of a first contact

def _bvh_text(n=40, height=10, still=False):
    """A 3-joint take; ``height`` scales the skeleton (over 100 units: 1.7e308% is past the
    float range in file units)."""
    import numpy as np

    head = (f"HIERARCHY\nROOT Hips\n{{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition "
            f"Zposition Zrotation Xrotation Yrotation\n  JOINT Spine\n  {{\n    OFFSET 0 "
            f"{height} 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {{\n"
            f"      OFFSET 0 {height} 0\n    }}\n  }}\n}}\nMOTION\nFrames: {n}\n"
            "Frame Time: 0.0333333\n")
    rows = []
    for f in range(n):
        t = 0.0 if still else f / (n - 1)
        row = [30 * t, 20 + 3 * np.sin(4 * np.pi * t), 0, 0, 0, 10 * t,
               25 * np.sin(2 * np.pi * t), 0, 0]
        rows.append(" ".join(f"{v:.4f}" for v in row))
    return head + "\n".join(rows) + "\n"


@pytest.fixture
def take(tmp_path):
    path = tmp_path / "take.bvh"
    path.write_text(_bvh_text())
    return path


def _run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("value", ["-1%", "-1e3", "-.5%"])
def test_a_negative_tolerance_gets_the_value_message(take, tmp_path, value, capsys):
    code, _, err = _run(["reduce", take, "--max-error", value, "--out", tmp_path / "o.bvh"],
                        capsys)
    assert code == 2 and "expected one argument" not in err
    assert f"--max-error must be a finite number >= 0, got '{value}'" in err


def test_a_percentage_past_the_float_range_is_every_error(tmp_path, capsys):
    big = tmp_path / "big.bvh"
    big.write_text(_bvh_text(height=1000))
    code, out, err = _run(["select", big, "--max-error", "1.7e308%"], capsys)
    assert code == 0 and out.startswith("k=2 ") and "inf" not in out + err
    code, out, err = _run(["reduce", big, "-k", "5", "--breakdowns", "1.7e308%", "--out",
                           tmp_path / "o.bvh"], capsys)
    assert code == 0 and "breakdowns must" not in err and out.startswith("kept 5 of 40")


def test_reduce_writes_bvh_gz(take, tmp_path, capsys):
    from keyposes.io.bvh import load_bvh

    code, out, _ = _run(["reduce", take, "-k", "5", "--out", tmp_path / "o.bvh.gz"], capsys)
    assert code == 0 and out.rstrip().endswith("o.bvh.gz")
    assert _run(["reduce", take, "-k", "5", "--out", tmp_path / "o.bvh"], capsys)[0] == 0
    assert (tmp_path / "o.bvh.gz").read_bytes()[:2] == b"\x1f\x8b"
    a, b = load_bvh(tmp_path / "o.bvh.gz"), load_bvh(tmp_path / "o.bvh")
    assert (a.motion == b.motion).all() and a.names == b.names


def test_reduce_refuses_a_bool_for_a_frame():
    import keyposes

    anim = keyposes.sample("jumps")
    with pytest.raises(TypeError, match=r"keyframes must be integer frame numbers, got a bool "
                                        r"\(True\) among them"):
        keyposes.reduce(anim, [True, 454])
    with pytest.raises(TypeError, match="fixed must be integer frame indices, got a bool"):
        keyposes.salient_poses(keyposes.error_table(anim.positions[:9, 0]), fixed=[False])


def test_compare_names_the_still_take(take, tmp_path, capsys):
    still = tmp_path / "still.bvh"
    still.write_text(_bvh_text(still=True))
    code, _, err = _run(["compare", take, still], capsys)
    assert code == 0
    assert f"warning: take 2 ({still}): every C_k is 0" in err


@pytest.fixture
def one_take_store(take, tmp_path):
    import keyposes as kb

    store = tmp_path / "store"
    kb.batch([take], store, scheduler="sequential", quiet=True)
    return store


def test_nearest_in_a_store_of_one_take(one_take_store, capsys):
    code, out, err = _run(["compare", "--store", one_take_store, "--nearest", "take.bvh"],
                          capsys)
    assert code == 1 and out == ""
    assert "holds one take" in err and "no other take to compare it with" in err


def test_a_missing_store_suggests_the_command(tmp_path, capsys):
    code, _, err = _run(["compare", "--store", tmp_path / "none", "--nearest", "a"], capsys)
    assert code == 1
    assert f"create one with 'keyposes batch FILES --out {tmp_path / 'none'}'" in err
    assert "keyposes.batch(" not in err


def test_a_corrupt_store_description_names_the_file(one_take_store, capsys):
    from keyposes.batch import load_batch

    marker = one_take_store / "keyposes-store.json"
    marker.write_text('{"format": ')
    with pytest.raises(ValueError, match="keyposes-store.json is not readable JSON"):
        load_batch(one_take_store)
    code, _, err = _run(["compare", "--store", one_take_store, "--nearest", "take.bvh"],
                        capsys)
    assert code == 1 and str(marker) in err and "not readable JSON" in err
    marker.write_text("[]")  # JSON, not an object: not a store description
    with pytest.raises(ValueError, match="has format None"):
        load_batch(one_take_store)


def test_a_store_without_takes_folder_says_so(one_take_store, capsys):
    import shutil

    from keyposes.batch import load_batch

    shutil.rmtree(one_take_store / "takes")
    with pytest.raises(FileNotFoundError, match="has no takes/ folder"):
        load_batch(one_take_store)
    code, _, err = _run(["compare", "--store", one_take_store, "--nearest", "take.bvh"],
                        capsys)
    assert code == 1 and "has no takes/ folder" in err and "the takes are" not in err


def test_batch_refuses_a_take_too_short_to_analyse(tmp_path):
    import keyposes as kb

    short = tmp_path / "short.bvh"
    short.write_text(_bvh_text(n=2))
    store = tmp_path / "store"
    kb.batch([short], store, scheduler="sequential", quiet=True)
    res = kb.load_batch(store)
    assert len(res) == 0 and list(res.errors) == [str(short)]
    assert "must have at least 3 frames to analyse" in res.errors[str(short)].message


def test_nearest_takes_of_no_results():
    from keyposes.distance import nearest_takes

    with pytest.raises(ValueError, match="results must hold takes, got none"):
        nearest_takes({}, "a")


# ---------------------------------------------------------------------------------------------
# the library raises with its parameters as data; the command line words them as options


def test_a_parameter_error_keeps_its_parameters_as_data():
    import pickle

    from keyposes.cli.explain import cli_words
    from keyposes.exceptions import ParameterError

    e = ParameterError("{k_max} is too small with {band}; raise {or:k_max|band}, or pass "
                       "{uncertified:set}", kind="demo", k_max=5, band=300, uncertified=True)
    assert isinstance(e, ValueError)
    assert str(e) == ("k_max=5 is too small with band=300; raise k_max or band, or pass "
                      "uncertified=True")
    assert cli_words(e, k_option=True) == ("-k 5 is too small with --band 300; raise the "
                                           "largest -k or --band, or pass --uncertified")
    assert cli_words(e, k_option=False) == ("the largest k (5) is too small with --band 300; "
                                            "raise --band, or pass --uncertified")
    back = pickle.loads(pickle.dumps(e))
    assert (str(back), back.kind, back.values) == (str(e), "demo", e.values)
    # any wording: nothing in the command line reads it
    other = ParameterError("with {band} and {window} nothing fits", band=2, window=9)
    assert cli_words(other, k_option=False) == "with --band 2 and --window 9 nothing fits"


def test_the_library_says_parameters_the_command_line_says_options(tmp_path, capsys):
    import numpy as np

    import keyposes

    t = np.linspace(0, 6 * np.pi, 200)
    X = np.column_stack([t, np.sin(t), np.cos(3 * t)])
    with pytest.raises(ValueError, match=r"k_max=3 is too small: with band=20 .*raise k_max "
                                         r"or band$"):
        keyposes.analyze(X, method="banded", band=20, k_max=3)
    with pytest.warns(UserWarning, match=r"^window=600 >= the 200 frames of the take: running "
                                         r"the exact method instead$"):
        keyposes.analyze(X, method="segmented")
    take = tmp_path / "t.bvh"
    take.write_text(_bvh_text(n=200))
    code, _, err = _run(["select", take, "-k", "3", "--method", "banded", "--band", "20"],
                        capsys)
    assert code == 1 and "-k 3 is too small: with --band 20" in err
    assert "raise the largest -k or --band" in err and "k_max" not in err
    code, _, err = _run(["diagram", take, "--method", "segmented", "--window", "500"], capsys)
    assert code == 0 and "warning: --window 500 >= the 200 frames of the take" in err
