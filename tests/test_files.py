"""replace_atomically: a killed writer's temporary is removed by the next write into its
folder; a failed write names the file asked for, not the hidden temporary."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from keyposes import _files
from keyposes._files import STALE_SECONDS, replace_atomically, sweep_stale

WRITER = """
import sys
from keyposes._files import replace_atomically

def write(f):
    f.write("half of it")
    f.flush()
    print("writing", flush=True)
    sys.stdin.readline()  # until killed

replace_atomically(sys.argv[1], write)
"""

posix = pytest.mark.skipif(os.name != "posix", reason="the sweep is POSIX only")


def _age(path, seconds):
    t = time.time() - seconds
    os.utime(path, (t, t))


def _dead_pid():
    """A pid no process has (one that has exited and been reaped)."""
    p = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                       capture_output=True, text=True, check=True)
    return int(p.stdout)


@posix
def test_the_next_write_removes_what_a_kill_9_left(tmp_path):
    out = tmp_path / "take.glb"
    out.write_text("old")
    child = subprocess.Popen([sys.executable, "-c", WRITER, str(out)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline() == "writing\n"  # the temporary is there, half written
    finally:
        child.kill()  # SIGKILL: no cleanup runs
        child.wait()
    left = [p for p in tmp_path.iterdir() if p.name != "take.glb"]
    assert len(left) == 1 and left[0].name.startswith(f".take.glb.{child.pid}-")
    assert out.read_text() == "old"
    _age(left[0], STALE_SECONDS + 1)
    _files._swept.discard(os.path.realpath(tmp_path))  # as a new process would
    replace_atomically(tmp_path / "other.json", lambda f: f.write("{}"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.json", "take.glb"]


@posix
def test_only_stale_temporaries_of_the_pattern_go(tmp_path):
    dead, now = _dead_pid(), time.time()
    keep = {
        f".a.bvh.{os.getpid()}-0123abcd.tmp": STALE_SECONDS * 10,  # this process: writing
        f".a.bvh.{os.getppid()}-0123abcd.tmp": STALE_SECONDS * 10,  # a live process
        f".a.bvh.{dead}-0123abcd.tmp": 0,  # dead, but changed just now (another namespace?)
        f"a.bvh.{dead}-0123abcd.tmp": STALE_SECONDS * 10,  # not hidden: not ours
        f".a.bvh.{dead}-0123abc.tmp": STALE_SECONDS * 10,  # 7 hex digits: not ours
        ".a.bvh.tmp": STALE_SECONDS * 10,
    }
    gone = {f".a.bvh.{dead}-89abcdef.tmp", f".b.json.{dead}-00000000.tmp"}
    for name in [*keep, *gone]:
        (tmp_path / name).write_text("x")
        _age(tmp_path / name, keep.get(name, STALE_SECONDS * 10))
    (tmp_path / f".d.{dead}-00000000.tmp").mkdir()  # a folder of that name is left
    _age(tmp_path / f".d.{dead}-00000000.tmp", STALE_SECONDS * 10)
    removed = sweep_stale(tmp_path, now=now)
    assert sorted(p.name for p in removed) == sorted(gone)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [*keep, f".d.{dead}-00000000.tmp"])
    # once per process and folder: a second sweep does not list the folder again
    stale = tmp_path / f".c.{dead}-11111111.tmp"
    stale.write_text("x")
    _age(stale, STALE_SECONDS * 10)
    assert sweep_stale(tmp_path) == [] and stale.exists()


def test_a_missing_folder_is_named_not_the_temporary(tmp_path):
    target = tmp_path / "no" / "such" / "x.bvh"
    with pytest.raises(FileNotFoundError) as info:
        replace_atomically(target, lambda f: f.write("x"))
    assert info.value.filename == str(target)
    assert f"the folder {str(target.parent)!r} does not exist" in str(info.value)
    assert ".tmp" not in str(info.value)


def test_a_read_only_folder_is_named_not_the_temporary(tmp_path, monkeypatch):
    real_open = os.open

    def refuse(path, *args, **kw):  # as a read-only folder does (root may write anywhere)
        if str(path).endswith(".tmp"):
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(path, *args, **kw)

    monkeypatch.setattr(os, "open", refuse)
    with pytest.raises(PermissionError) as info:
        replace_atomically(tmp_path / "x.bvh", lambda f: f.write("x"))
    assert info.value.filename == str(tmp_path / "x.bvh")
    assert "no file can be created in the folder" in str(info.value)
    assert ".tmp" not in str(info.value)
