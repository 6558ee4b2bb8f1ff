"""The reader's limits (issue 26 part 2): memory estimated before allocating, bytes read in
chunks (no up-front reservation of max_bytes), write -> load round trips of deep chains,
clipped quotes of huge counts, one rule for Python-only number spellings ("1_0").

The memory cases run in a child process under an address-space limit (RLIMIT_AS) set
relative to the child's own size after its imports, so they do not depend on the machine.
"""

import gzip
import json
import subprocess
import sys
import textwrap

import pytest

import keyposes
from keyposes._sample import sample_path
from keyposes.io.bvh import BVHError, load_bvh, parse_bvh
from keyposes.io.bvh_write import format_bvh

resource = pytest.importorskip("resource")
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="address-space limits as Linux reports them")

HEADER = "HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n  CHANNELS 1 Xposition\n}\nMOTION\n"


def _in_child(code: str, room_mib: int) -> dict:
    """Run ``code`` (which sets ``out``) in a fresh interpreter whose address space may grow
    by ``room_mib`` MiB beyond what it has after importing keyposes' reader; its ``out``."""
    script = textwrap.dedent("""
        import json, resource, sys
        import keyposes
        from keyposes.io.bvh import load_bvh, parse_bvh

        def vmsize():
            for line in open("/proc/self/status"):
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024

        limit = vmsize() + ROOM * 2**20
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))
        out = {}
        def attempt(name, f):
            try:
                out[name] = ["ok", repr(f())]
            except BaseException as exc:
                out[name] = [type(exc).__name__, str(exc)]
    """).replace("ROOM", str(room_mib)) + textwrap.dedent(code) + "\nprint(json.dumps(out))\n"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_gzip_bomb_is_refused_before_its_arrays_exist(tmp_path):
    # 12 million one-value rows in ~25 KB of gzip (24 MB inflated, well under max_bytes):
    # loading them takes ~2.3 GiB; under a 1.5 GiB allowance main's reader ended in a numpy
    # MemoryError deep inside; now a BVHError up front naming the frames and the memory
    path = tmp_path / "bomb.bvh.gz"
    path.write_bytes(gzip.compress(
        (HEADER + "Frames: 12000000\nFrame Time: 0.01\n").encode() + b"0\n" * 12_000_000, 6))
    assert path.stat().st_size < 100_000
    out = _in_child(f"""
        attempt("bomb", lambda: load_bvh({str(path)!r}).positions.shape)
        attempt("clip", lambda: load_bvh({str(sample_path())!r}).positions.shape)
    """, room_mib=1536)
    kind, message = out["bomb"]
    assert kind == "BVHError", out
    assert "12,000,001 frames x 1 channels" in message and "GiB of memory" in message
    assert "is available" in message
    assert out["clip"] == ["ok", "(2752, 31, 3)"]  # an ordinary take still fits


def test_a_small_file_reserves_no_max_bytes_of_memory(tmp_path):
    # every load read(max_bytes + 1), and Python allocates a read's whole size up front: a
    # GiB of address space for a 2 MB file, a MemoryError with an empty message under a small
    # container's limit; now the file's own size, in chunks where it is not known
    plain = tmp_path / "jumps.bvh"
    plain.write_bytes(gzip.decompress(sample_path().read_bytes()))
    out = _in_child(f"""
        attempt("plain", lambda: load_bvh({str(plain)!r}).positions.shape)
        attempt("gzip", lambda: load_bvh({str(sample_path())!r}).positions.shape)
        attempt("object", lambda: load_bvh(open({str(plain)!r}, "rb")).positions.shape)
        attempt("bytes", lambda: parse_bvh(open({str(sample_path())!r}, "rb").read()).fps)
    """, room_mib=400)
    assert out["plain"] == out["gzip"] == out["object"] == ["ok", "(2752, 31, 3)"], out
    assert out["bytes"][0] == "ok", out


def test_reading_in_chunks_keeps_the_byte_limit(tmp_path):
    path = tmp_path / "t.bvh"
    text = (HEADER + "Frames: 3\nFrame Time: 0.5\n1\n2\n3\n").encode()
    path.write_bytes(text)
    assert load_bvh(path, max_bytes=len(text)).motion.ravel().tolist() == [1, 2, 3]
    with pytest.raises(BVHError, match="larger than max_bytes"):
        load_bvh(path, max_bytes=len(text) - 1)
    with open(path, "rb") as fh, pytest.raises(BVHError, match="larger than max_bytes"):
        load_bvh(fh, max_bytes=len(text) - 1)
    with pytest.raises(BVHError, match="inflates to more than max_bytes"):
        parse_bvh(gzip.compress(text), max_bytes=len(text) - 1)
    assert parse_bvh(gzip.compress(text), max_bytes=len(text)).n_frames == 3


def _chain(depth: int) -> str:
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition "
             "Zposition"]
    for j in range(1, depth):
        lines += [f"JOINT j{j}", "{", "OFFSET 0 1 0", "CHANNELS 1 Zrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * depth
    row = " ".join(["0.5"] * (depth + 2))
    return "\n".join(lines + ["MOTION", "Frames: 2", "Frame Time: 0.1", row, row]) + "\n"


def test_a_deep_chain_is_written_in_space_linear_in_its_depth():
    # two spaces a level: 3,000 joints wrote 45 MB of indentation
    anim = parse_bvh(_chain(3000).encode())
    text = format_bvh(anim)
    assert len(text) < 1000 * 3000  # (at most MAX_INDENT levels of indentation a line)
    again = parse_bvh(text.encode())
    assert again.parents.tolist() == anim.parents.tolist()
    assert (again.motion == anim.motion).all()


def test_whatever_loads_round_trips_a_20000_deep_chain(tmp_path):
    # a 2-frame, 20,000-deep chain loads in about a second; writing it needed a string of
    # gigabytes (a MemoryError under the child's allowance), or 1.28 GB at 16,000 that the
    # loader then refused. (The child: main's code fails fast there instead of filling
    # the machine.)
    src = tmp_path / "deep.bvh"
    src.write_text(_chain(20_000))
    dst = tmp_path / "again.bvh"
    out = _in_child(f"""
        from keyposes.io.bvh_write import write_bvh
        anim = load_bvh({str(src)!r})
        attempt("write", lambda: write_bvh(anim, {str(dst)!r}).stat().st_size)
        again = load_bvh({str(dst)!r})
        out["same"] = bool((again.parents == anim.parents).all()
                           and (again.motion == anim.motion).all()
                           and (again.positions == anim.positions).all())
    """, room_mib=1024)
    assert out["write"][0] == "ok" and int(out["write"][1]) < 1000 * 20_000, out
    assert out["same"] is True


def test_a_huge_channel_count_is_quoted_clipped():
    # a 4,000-digit count (below int()'s 4,300-digit limit) was quoted in full
    for digits in (4000, 5000):
        text = HEADER.replace("CHANNELS 1", f"CHANNELS 1{'0' * digits}").replace(
            "Xposition", "Xposition 7") + "Frames: 1\nFrame Time: 1\n0\n"
        with pytest.raises(BVHError) as err:
            parse_bvh(text.encode())
        assert len(str(err.value)) < 300, len(str(err.value))
        assert "channel" in str(err.value)


@pytest.mark.parametrize(("where", "old", "new"), [
    ("OFFSET", "OFFSET 0 0 0", "OFFSET 1_0 0 0"),
    ("CHANNELS", "CHANNELS 1 Xposition", "CHANNELS 0_1 Xposition"),
    ("Frames", "Frames: 1", "Frames: 0_1"),
    ("Frame Time", "Frame Time: 1", "Frame Time: 1_0"),
    ("motion row", "\n0\n", "\n1_0\n"),
])
def test_python_only_digit_grouping_is_refused_everywhere(where, old, new):
    # Python's int() and float() read "1_0" as 10: the header took it, motion rows did not
    text = HEADER + "Frames: 1\nFrame Time: 1\n0\n"
    assert parse_bvh(text.encode()).n_frames == 1
    bad = text.replace(old, new, 1)
    assert bad != text
    with pytest.raises(BVHError, match=r"line \d+: expected .*found '[01]_[01]'"):
        parse_bvh(bad.encode())


def test_the_reader_still_loads_the_sample():
    assert keyposes.sample().positions.shape == (2752, 31, 3)
    assert load_bvh(sample_path()).n_frames == 2752
