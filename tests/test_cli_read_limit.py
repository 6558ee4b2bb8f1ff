"""--max-read SIZE: the CLI's read limit for BVH files (load_bvh's max_bytes)."""

import argparse
import gzip

import numpy as np
import pytest

import keyposes
from keyposes._defaults import MAX_BVH_BYTES
from keyposes.cli import main
from keyposes.cli.options import byte_size


def tiny_bvh_text(n=40):
    """Two joints: a root that moves forward and bobs, and a swinging child."""
    head = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0",
            "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
            "  JOINT Leg", "  {", "    OFFSET 0 -10 0", "    CHANNELS 3 Zrotation Xrotation "
            "Yrotation", "    End Site", "    {", "      OFFSET 0 -10 0", "    }", "  }", "}",
            "MOTION", f"Frames: {n}", "Frame Time: 0.0333333"]
    t = np.linspace(0, 1, n)
    rows = [f"{30 * x:.4f} {3 * np.sin(4 * np.pi * x):.4f} 0 0 0 0 {40 * np.sin(6 * x):.4f} 0 0"
            for x in t]
    return "\n".join(head + rows) + "\n"


def run_main(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("text", "size"), [
    ("1000", 1000), ("2G", 2 * 2**30), ("500M", 500 * 2**20), ("500m", 500 * 2**20),
    ("1.5K", 1536), ("64KiB", 64 * 2**10), ("3MB", 3 * 2**20), ("1T", 2**40),
])
def test_sizes(text, size):
    assert byte_size(text) == size


@pytest.mark.parametrize("text", ["", "G", "2X", "-1M", "0", "0.5", "1.0001K", "nan", "inf",
                                  "2 GG"])
def test_bad_sizes_are_refused(text):
    with pytest.raises(argparse.ArgumentTypeError, match="must be"):
        byte_size(text)


@pytest.mark.parametrize("command", ["diagram", "select", "compare", "reduce", "batch"])
def test_every_command_that_reads_bvh_has_it(command, capsys):
    code, out, _ = run_main([command, "--help"], capsys)
    assert code == 0 and "--max-read SIZE" in out and "default: 1G" in out


@pytest.fixture
def take(tmp_path):
    path = tmp_path / "tiny.bvh"
    path.write_text(tiny_bvh_text())
    return path


def test_a_file_over_the_limit_is_one_clear_line(take, capsys):
    size = take.stat().st_size
    code, out, err = run_main(["diagram", take, "--max-read", str(size - 1)], capsys)
    assert code == 1 and out == ""
    assert f"larger than --max-read {size - 1:,} bytes" in err
    assert "give a larger --max-read" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    code, out, _ = run_main(["select", take, "-k", "3", "--max-read", str(size)], capsys)
    assert code == 0 and "k=3" in out


def test_gzip_inflating_past_the_limit(take, tmp_path, capsys):
    gz = tmp_path / "tiny.bvh.gz"
    gz.write_bytes(gzip.compress(take.read_bytes()))
    code, _, err = run_main(["select", gz, "-k", "3", "--max-read", "1K"], capsys)
    assert code == 1 and "larger than --max-read 1K (or inflates past it)" in err
    assert run_main(["select", gz, "-k", "3", "--max-read", "1M"], capsys)[0] == 0


def test_a_bad_size_is_a_usage_error(take, capsys):
    code, _, err = run_main(["diagram", take, "--max-read", "lots"], capsys)
    assert code == 2 and "--max-read" in err and "500M or 2G" in err


def test_batch_records_a_take_over_the_limit(take, tmp_path, capsys):
    pytest.importorskip("pyarrow")
    store = tmp_path / "store"
    code, out, _ = run_main(["batch", take, "--out", store, "--scheduler", "sequential", "-q",
                             "--max-read", "100"], capsys)
    assert code == 1 and "0 done, 1 failed" in out
    failed = keyposes.load_batch(store).errors
    assert "BVHSizeError" in str(failed) and "max_bytes=100" in str(failed)
    code, out, _ = run_main(["batch", take, "--out", store, "--scheduler", "sequential", "-q"],
                            capsys)
    assert code == 0 and "1 done" in out


def test_default_is_the_library_default():
    assert byte_size("1G") == MAX_BVH_BYTES
    assert main  # the entry point imports
