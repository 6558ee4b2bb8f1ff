"""Batch runs on Dask: equal to a sequential run, failures isolated, resumable after a kill.

A two-worker LocalCluster on loopback serves the whole module; the takes are tiny synthetic
BVH files written into a temporary folder.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import importlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("CI"):  # CI installs .[test], which has dask and pyarrow: never skip there
    import distributed
    import pyarrow
else:
    distributed = pytest.importorskip("distributed")
    pyarrow = pytest.importorskip("pyarrow")

import pyarrow.dataset as pads  # noqa: E402

import keyposes  # noqa: E402
from keyposes.analysis import analyze  # noqa: E402
from keyposes.curve import curve_from_animation  # noqa: E402
from keyposes.io.bvh import load_bvh  # noqa: E402

# The package (``keyposes.batch`` is the function; the package is reached through sys.modules).
kb = importlib.import_module("keyposes.batch")
from keyposes.batch import inputs, runner, worker  # noqa: E402
from keyposes.batch import settings as batch_settings  # noqa: E402
from keyposes.cli import batch as cli_batch  # noqa: E402

SETTINGS = {"mode": "both", "sigma": 3.0}
N_GOOD = 18

HEADER = """\
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 10 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 5 0
      }
    }
  }
}
MOTION
Frames: %d
Frame Time: %.8f
"""


def bvh_text(n_frames: int, seed: int, fps: float = 30.0) -> str:
    """A smooth random 3-joint take: each channel a sum of three sines, the root walking."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / fps
    freq = rng.uniform(0.2, 1.5, (12, 3, 1))
    phase = rng.uniform(0, 2 * np.pi, (12, 3, 1))
    amp = rng.uniform(1, 20, (12, 3, 1))
    motion = (amp * np.sin(2 * np.pi * freq * t + phase)).sum(axis=1).T
    motion[:, 0] += 30 * t
    rows = "\n".join(" ".join(f"{v:.4f}" for v in row) for row in motion)
    return HEADER % (n_frames, 1 / fps) + rows + "\n"


@pytest.fixture(scope="module")
def takes(tmp_path_factory) -> Path:
    """20 takes: 18 good ones of 60-200 frames, one corrupt, one empty."""
    folder = tmp_path_factory.mktemp("takes")
    rng = np.random.default_rng(7)
    for i in range(N_GOOD):
        n = int(rng.integers(60, 201))
        fps = 30.0 if i % 3 else 120.0
        (folder / f"take{i:02d}.bvh").write_text(bvh_text(n, seed=i, fps=fps))
    good = bvh_text(80, seed=99)
    (folder / "corrupt.bvh").write_text(good[: len(good) // 3])  # cut in the middle
    (folder / "empty.bvh").write_bytes(b"")
    return folder


def good_paths(folder: Path) -> list[str]:
    return sorted(str(p) for p in folder.glob("take*.bvh"))


def bad_paths(folder: Path) -> set[str]:
    return {str(folder / "corrupt.bvh"), str(folder / "empty.bvh")}


@pytest.fixture(scope="module")
def cluster():
    """A 2-worker LocalCluster on loopback, one thread per worker; yields its address."""
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",  # the HTTP server always starts: a free loopback port
        env={"NUMBA_NUM_THREADS": "1"},
    ) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def reference(takes, tmp_path_factory):
    """The sequential run (in-process, no Dask) of the same settings, loaded back."""
    store = tmp_path_factory.mktemp("seq") / "store"
    summary = kb.batch(takes, store, scheduler="sequential", quiet=True, **SETTINGS)
    assert (summary.done, summary.failed, summary.skipped) == (N_GOOD, 2, 0)
    return kb.load_batch(store)


def assert_same_take(a, b):
    assert a.path == b.path
    assert a.sha256 == b.sha256
    assert a.settings == b.settings
    assert (a.n_frames, a.fps, a.frame_time) == (b.n_frames, b.fps, b.frame_time)
    np.testing.assert_array_equal(a.keypose_frames, b.keypose_frames)
    np.testing.assert_allclose(a.keypose_times, b.keypose_times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.keypose_saliency, b.keypose_saliency, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(a.errors, b.errors, rtol=1e-10, atol=1e-10, equal_nan=True)
    np.testing.assert_array_equal(a.frames, b.frames)
    np.testing.assert_allclose(a.diagram.raw, b.diagram.raw, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(a.diagram.values, b.diagram.values, rtol=1e-10, atol=1e-15)
    np.testing.assert_array_equal(a.diagram.ks, b.diagram.ks)
    assert a.diagram.sigma == b.diagram.sigma


def assert_same_store(results, reference):
    assert sorted(results) == sorted(reference)
    for path in reference:
        assert_same_take(results[path], reference[path])
    errors = {path: f"{e.error_type}: {e.message}" for path, e in results.errors.items()}
    assert set(errors) == set(reference.errors), errors


# ---------------------------------------------------------------------------------------------


def test_cluster_run_equals_sequential_run(takes, cluster, reference, tmp_path):
    store = tmp_path / "store"
    summary = kb.batch(takes, store, scheduler=cluster, quiet=True, **SETTINGS)
    assert str(summary) == f"{N_GOOD} done, 2 failed, 0 skipped"
    assert summary.exit_status == 1
    results = kb.load_batch(store)
    assert sorted(results) == good_paths(takes)
    assert_same_store(results, reference)


def test_store_loads_back_into_the_analysis(takes, reference):
    """Every stored take holds what analyze() gives for the file, and its diagram is a working
    SaliencyDiagram whose key poses are the stored ones."""
    for path in good_paths(takes)[:6]:
        anim = load_bvh(path)
        curve = curve_from_animation(anim, mode=SETTINGS["mode"])
        res = analyze(curve, sigma=SETTINGS["sigma"])
        got = reference[path]
        assert got.sha256 == hashlib.sha256(Path(path).read_bytes()).hexdigest()
        assert got.n_frames == anim.positions.shape[0]
        assert got.fps == pytest.approx(anim.fps)
        np.testing.assert_array_equal(got.keyposes(), res.keyposes())
        np.testing.assert_array_equal(got.keyposes(3), res.keyposes(3))
        np.testing.assert_array_equal(got.frames, res.frames)
        np.testing.assert_allclose(got.errors, res.selections.errors, equal_nan=True)
        np.testing.assert_allclose(got.diagram.raw, res.diagram.raw)
        np.testing.assert_allclose(got.diagram.values, res.diagram.values)
        np.testing.assert_array_equal(got.frames[got.diagram.keyposes()], got.keyposes())
        np.testing.assert_allclose(got.keypose_times, res.keyposes() * anim.frame_time)
        idx = np.searchsorted(res.frames, res.keyposes())
        np.testing.assert_allclose(got.keypose_saliency, res.diagram.values[idx])
        assert got.method == res.method == "exact"
        assert got.settings["analysis"]["sigma"] == SETTINGS["sigma"]
        assert got.settings["curve"]["mode"] == SETTINGS["mode"]


def test_bad_takes_become_error_records(takes, reference):
    errors = reference.errors
    assert set(errors) == bad_paths(takes)
    for path, err in errors.items():
        assert err.path == path
        assert err.error_type == "BVHError"
        assert err.message and Path(path).name in err.message
        assert err.sha256 == hashlib.sha256(Path(path).read_bytes()).hexdigest()
    assert not set(errors) & set(reference)


def test_store_is_plain_parquet(takes, reference):
    """Other tools read the store: one row per take, documented columns."""
    table = pads.dataset(Path(reference.store) / "takes", format="parquet").to_table()
    assert table.num_rows == N_GOOD
    assert table.schema.names == [
        "path", "sha256", "settings", "n_frames", "fps", "frame_time", "keypose_frame",
        "keypose_time", "keypose_saliency", "ck", "frame", "raw", "saliency", "sigma", "ks",
        "method", "warnings", "keyposes_version", "written_at", "seconds",
    ]
    assert sorted(table.column("path").to_pylist()) == good_paths(takes)
    settings = json.loads(table.column("settings")[0].as_py())
    assert set(settings) == {"curve", "analysis"}
    errors = pads.dataset(Path(reference.store) / "errors", format="parquet").to_table()
    assert sorted(errors.column("path").to_pylist()) == sorted(bad_paths(takes))
    assert errors.schema.names[:5] == ["path", "sha256", "settings", "error_type", "message"]


KILL_SCRIPT = """
import os, signal, sys
import importlib
store_module = importlib.import_module("keyposes.batch.store")
kb = importlib.import_module("keyposes.batch")

takes, store, kill_at = sys.argv[1], sys.argv[2], int(sys.argv[3])
original = store_module.write_atomic
count = 0

def write_then_die(table, dest):
    # Store kill_at - 1 takes, then die by SIGKILL half-way through writing the next one:
    # its temporary file is complete but not yet renamed into place.
    global count
    if dest.parent.name == "takes":
        count += 1
        if count == kill_at:
            tmp = dest.with_name("." + dest.name + ".dying.tmp")
            tmp.write_bytes(b"PAR1 half a file")
            os.kill(os.getpid(), signal.SIGKILL)
    original(table, dest)

store_module.write_atomic = write_then_die
kb.batch(takes, store, scheduler="sequential", quiet=True, **{settings})
"""


def take_files(store: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in (store / "takes").glob("take-*.parquet")}


def test_resume_after_kill(takes, cluster, reference, tmp_path):
    store = tmp_path / "store"
    script = KILL_SCRIPT.replace("{settings}", repr(SETTINGS))
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script), str(takes), str(store), "6"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert len(list((store / "takes").glob(".*.tmp"))) == 1  # the half-written one, hidden

    # What the killed run finished is complete and correct; nothing half-written shows.
    partial = kb.load_batch(store)
    assert len(partial) == 5
    for path in partial:
        assert_same_take(partial[path], reference[path])
    assert pads.dataset(store / "takes", format="parquet").to_table().num_rows == 5
    before = take_files(store)

    # The rerun (on the cluster) does the rest and recomputes nothing that was finished.
    summary = kb.batch(takes, store, scheduler=cluster, quiet=True, **SETTINGS)
    assert (summary.done, summary.failed, summary.skipped) == (N_GOOD - 5, 2, 5)
    after = take_files(store)
    assert len(after) == N_GOOD, "every take stored exactly once"
    touched = sorted(name for name in before if after.get(name) != before[name])
    assert not touched, "the takes the killed run finished were rewritten"
    assert not list((store / "takes").glob(".*"))  # the dead run's temporary file is gone
    results = kb.load_batch(store)
    assert_same_store(results, reference)
    paths = pads.dataset(store / "takes", format="parquet").to_table().column("path")
    assert sorted(paths.to_pylist()) == good_paths(takes)

    # Nothing changed: everything is skipped, the failures are retried (and fail again).
    summary = kb.batch(takes, store, scheduler="sequential", quiet=True, **SETTINGS)
    assert str(summary) == f"0 done, 2 failed, {N_GOOD} skipped"
    assert take_files(store) == after, "a skipped take was rewritten"


def test_kill_a_cluster_run_then_resume(cluster, tmp_path):
    """SIGKILL ``keyposes batch`` (client, scheduler and workers) while it runs, then rerun."""
    folder = tmp_path / "takes"
    folder.mkdir()
    n_takes = 16
    for i in range(n_takes):
        (folder / f"long{i:02d}.bvh").write_text(bvh_text(250 + 10 * i, seed=100 + i))
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "keyposes", "batch", str(folder), "--out", str(store),
           "--workers", "2", "--mode", "translation", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while proc.poll() is None and time.monotonic() < deadline:
            if len(list((store / "takes").glob("take-*.parquet"))) >= 3:
                break
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
    stored = take_files(store)
    print(f"killed with {len(stored)} of {n_takes} takes stored")
    assert len(stored) >= 3, err.decode()
    partial = kb.load_batch(store)  # every record that shows is complete
    assert len(partial) == len(stored)

    run = kb.batch(folder, store, scheduler=cluster, quiet=True, mode="translation")
    assert (run.done, run.failed, run.skipped) == (n_takes - len(stored), 0, len(stored))
    after = take_files(store)
    assert len(after) == n_takes
    assert all(after[name] == mtime for name, mtime in stored.items())
    results = kb.load_batch(store)
    for path in sorted(results)[:: n_takes // 2]:
        res = analyze(curve_from_animation(load_bvh(path), mode="translation"))
        np.testing.assert_array_equal(results[path].keyposes(), res.keyposes())
        np.testing.assert_allclose(results[path].diagram.values, res.diagram.values)


def test_changed_content_or_settings_are_redone(takes, tmp_path):
    folder = tmp_path / "takes"
    folder.mkdir()
    for p in good_paths(takes)[:4]:
        (folder / Path(p).name).write_bytes(Path(p).read_bytes())
    store = tmp_path / "store"
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, **SETTINGS)
    assert (run.done, run.failed, run.skipped) == (4, 0, 0)
    assert run.exit_status == 0

    changed = folder / "take01.bvh"
    changed.write_text(bvh_text(90, seed=1234))
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, **SETTINGS)
    assert (run.done, run.failed, run.skipped) == (1, 0, 3)
    got = kb.load_batch(store)[str(changed)]
    assert got.sha256 == hashlib.sha256(changed.read_bytes()).hexdigest()
    assert got.n_frames == 90

    # Spelling a default out is the same settings; changing one is not.
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, k_range=None, **SETTINGS)
    assert (run.done, run.skipped) == (0, 4)
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, mode="both", sigma=1.5)
    assert (run.done, run.skipped) == (4, 0)
    assert all(t.diagram.sigma == 1.5 for t in kb.load_batch(store).values())

    # A take that turns bad replaces its result by an error record, and back.
    good_text = changed.read_text()
    changed.write_text("HIERARCHY\n")
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, mode="both", sigma=1.5)
    assert (run.done, run.failed, run.skipped) == (0, 1, 3)
    res = kb.load_batch(store)
    assert str(changed) in res.errors and str(changed) not in res
    changed.write_text(good_text)
    run = kb.batch(folder, store, scheduler="sequential", quiet=True, mode="both", sigma=1.5)
    assert (run.done, run.failed, run.skipped) == (1, 0, 3)
    res = kb.load_batch(store)
    assert str(changed) in res and not res.errors


def batch_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="keyposes")
    cli_batch.add_parser(parser.add_subparsers(dest="command"))
    return parser


def test_command_line_with_its_own_local_cluster(takes, reference, tmp_path, capsys):
    """``keyposes batch`` starts a 2-worker LocalCluster itself; summary line, exit status."""
    store = tmp_path / "store"
    argv = ["batch", str(takes), "--out", str(store), "--workers", "2", "-m", "both",
            "--sigma", "3", "--quiet"]
    args = batch_parser().parse_args(argv)
    assert args.run(args, None) == 1
    captured = capsys.readouterr()
    assert captured.out == f"{N_GOOD} done, 2 failed, 0 skipped\n"
    assert "failed" not in captured.err  # --quiet
    assert_same_store(kb.load_batch(store), reference)

    argv = ["batch", str(takes), "--out", str(store), "-m", "both", "--sigma", "3", "-q",
            "--scheduler", "sequential"]
    args = batch_parser().parse_args(argv)
    assert cli_batch.run(args) == 1
    assert capsys.readouterr().out == f"0 done, 2 failed, {N_GOOD} skipped\n"


def test_command_line_exit_status_and_progress(takes, tmp_path, capsys):
    folder = tmp_path / "takes"
    folder.mkdir()
    for p in good_paths(takes)[:3]:
        (folder / Path(p).name).write_bytes(Path(p).read_bytes())
    store = tmp_path / "store"
    args = batch_parser().parse_args(
        ["batch", str(folder / "*.bvh"), "--out", str(store), "--scheduler", "sequential"]
    )
    assert cli_batch.run(args) == 0
    captured = capsys.readouterr()
    assert captured.out == "3 done, 0 failed, 0 skipped\n"
    assert "3/3 takes" in captured.err  # the progress bar
    args = batch_parser().parse_args(
        ["batch", str(tmp_path / "nothing-here"), "--out", str(store), "--workers", "0"]
    )
    assert cli_batch.run(args) == 2
    assert "workers" in capsys.readouterr().err


def test_main_command_registers_batch(tmp_path, capsys):
    from keyposes import cli

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if "batch" not in sub.choices:
        pytest.skip("keyposes.cli does not register the batch subcommand yet")
    folder = tmp_path / "takes"
    folder.mkdir()
    (folder / "a.bvh").write_text(bvh_text(60, seed=3))
    (folder / "b.bvh").write_text("not a bvh file")
    status = cli.main(["batch", str(folder), "--out", str(tmp_path / "s"), "--scheduler",
                       "sequential", "-q"])
    assert status == 1
    assert capsys.readouterr().out == "1 done, 1 failed, 0 skipped\n"


def test_missing_paths_are_error_records_and_globs_expand(takes, tmp_path):
    nested = tmp_path / "lib" / "sub"
    nested.mkdir(parents=True)
    first = good_paths(takes)[0]
    (tmp_path / "lib" / "a.bvh").write_bytes(Path(first).read_bytes())
    (nested / "b.bvh").write_bytes(Path(first).read_bytes())
    (nested / "notes.txt").write_text("not a take")
    found, missing = inputs.expand([tmp_path / "lib"], recursive=False)
    assert found == [str(tmp_path / "lib" / "a.bvh")]
    found, _ = inputs.expand([tmp_path / "lib"], recursive=True)
    assert found == [str(tmp_path / "lib" / "a.bvh"), str(nested / "b.bvh")]
    found, _ = inputs.expand([str(tmp_path / "lib" / "**" / "*.bvh")], recursive=True)
    assert found == [str(tmp_path / "lib" / "a.bvh"), str(nested / "b.bvh")]
    found, missing = inputs.expand([nested / "b.bvh", tmp_path / "gone.bvh"], recursive=False)
    assert (found, missing) == ([str(nested / "b.bvh")], [str(tmp_path / "gone.bvh")])

    store = tmp_path / "store"
    run = kb.batch([nested / "b.bvh", tmp_path / "gone.bvh"], store, scheduler="sequential",
                   quiet=True)
    assert (run.done, run.failed, run.skipped) == (1, 1, 0)
    err = kb.load_batch(store).errors[str(tmp_path / "gone.bvh")]
    assert err.error_type == "FileNotFoundError" and err.sha256 is None


def test_bad_arguments(takes, tmp_path):
    store = tmp_path / "store"
    with pytest.raises(TypeError, match="sigmaa"):
        kb.batch(takes, store, scheduler="sequential", sigmaa=2.0)
    with pytest.raises(TypeError, match="progress"):
        kb.batch(takes, store, scheduler="sequential", progress=print)
    with pytest.raises(TypeError, match="joints"):
        kb.batch(takes, store, scheduler="sequential", joints=object())
    with pytest.raises(ValueError, match="workers"):
        kb.batch(takes, store, workers=0)
    with pytest.raises(TypeError, match="workers"):
        kb.batch(takes, store, workers=1.5)
    with pytest.raises(ValueError, match="workers"):
        kb.batch(takes, store, scheduler="tcp://127.0.0.1:1", workers=2)
    with pytest.raises(TypeError, match="scheduler"):
        kb.batch(takes, store, scheduler=3)
    with pytest.raises(ValueError, match="no BVH files"):
        kb.batch(tmp_path / "*.nothing", store, scheduler="sequential")
    other = tmp_path / "other"
    other.mkdir()
    (other / "precious.txt").write_text("keep me")
    with pytest.raises(ValueError, match="not a keyposes batch store"):
        kb.batch(takes, other, scheduler="sequential")
    assert (other / "precious.txt").read_text() == "keep me"
    with pytest.raises(FileNotFoundError, match="not a keyposes batch store"):
        kb.load_batch(other)


def test_numba_threads_share_the_cores(cluster):
    """Each worker gets its share of the host's cores for Numba, at least one thread."""

    def threads(host_threads):
        import numba

        worker.limit_numba_threads(host_threads)
        return numba.get_num_threads()

    with distributed.Client(cluster, set_as_default=False) as client:
        hosts = runner._host_threads(client)
        assert hosts == {"tcp://127.0.0.1": 2}
        got = client.submit(threads, hosts, pure=False).result()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert got == max(1, min(1, cores // 2))  # NUMBA_NUM_THREADS=1 in the fixture caps it


def test_a_take_that_kills_its_worker_is_an_error_record(takes, tmp_path):
    """A worker process that dies (segfault, out of memory) fails its take, not the run."""

    class CrashOnName(distributed.WorkerPlugin):
        # Defined here so that cloudpickle ships it by value; also set up on restarted workers.
        def setup(self, worker):
            import importlib

            batch_module = importlib.import_module("keyposes.batch.worker")

            original = batch_module.analyze_bytes

            def analyze_or_die(name, data, settings, *limit):
                if name.endswith("crash.bvh"):
                    os._exit(3)
                return original(name, data, settings, *limit)

            batch_module.analyze_bytes = analyze_or_die

    folder = tmp_path / "takes"
    folder.mkdir()
    for p in good_paths(takes)[:3]:
        (folder / Path(p).name).write_bytes(Path(p).read_bytes())
    (folder / "crash.bvh").write_bytes(Path(good_paths(takes)[3]).read_bytes())
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            scheduler_kwargs={"allowed_failures": 0},  # a worker death fails its tasks at once
        ) as crashing,
        distributed.Client(crashing, set_as_default=False) as client,
    ):
        client.register_plugin(CrashOnName(), name="crash-on-name")
        run = kb.batch(folder, tmp_path / "store", scheduler=client, quiet=True)
    assert (run.done, run.failed, run.skipped) == (3, 1, 0)
    res = kb.load_batch(tmp_path / "store")
    assert sorted(res) == sorted(str(folder / Path(p).name) for p in good_paths(takes)[:3])
    err = res.errors[str(folder / "crash.bvh")]
    assert err.error_type == "KilledWorker"


def test_public_names():
    assert keyposes.batch is kb.batch and keyposes.load_batch is kb.load_batch
    assert {"batch", "load_batch"} <= set(keyposes.__all__)


def test_import_keyposes_does_not_import_dask():
    code = "import keyposes, keyposes.batch.runner, keyposes.cli.batch, sys; " \
           "assert 'dask' not in sys.modules; " \
           "assert 'distributed' not in sys.modules; assert 'pyarrow' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_warnings_are_kept_with_the_take(tmp_path):
    text = bvh_text(70, seed=5).replace("Frames: 70", "Frames: 75")
    (tmp_path / "short.bvh").write_text(text)
    store = tmp_path / "store"
    run = kb.batch(tmp_path / "short.bvh", store, scheduler="sequential", quiet=True)
    assert (run.done, run.failed) == (1, 0)
    take = kb.load_batch(store)[tmp_path / "short.bvh"]
    assert take.n_frames == 70
    assert len(take.warnings) == 1 and take.warnings[0].startswith("BVHWarning: ")
    assert "75 frames" in take.warnings[0]


def test_long_take_methods_pass_through(takes, tmp_path):
    path = max(good_paths(takes), key=lambda p: load_bvh(p).n_frames)
    store = tmp_path / "store"
    args = batch_parser().parse_args(
        ["batch", path, "--out", str(store), "--scheduler", "sequential", "-q",
         "--method", "segmented", "--window", "40"]
    )
    assert cli_batch.run(args) == 0
    got = kb.load_batch(store)[path]
    assert got.method == "segmented"
    assert got.settings["analysis"]["method"] == "segmented"
    assert got.settings["analysis"]["window"] == 40
    res = analyze(curve_from_animation(load_bvh(path), mode="translation"), method="segmented",
                  window=40)
    np.testing.assert_array_equal(got.keyposes(), res.keyposes())
    np.testing.assert_allclose(got.errors, res.selections.errors, equal_nan=True)


def test_an_unreadable_record_is_redone(takes, tmp_path):
    folder = tmp_path / "takes"
    folder.mkdir()
    for p in good_paths(takes)[:3]:
        (folder / Path(p).name).write_bytes(Path(p).read_bytes())
    store = tmp_path / "store"
    kb.batch(folder, store, scheduler="sequential", quiet=True)
    record = sorted((store / "takes").glob("take-*.parquet"))[1]
    record.write_bytes(b"not parquet")  # e.g. a disk error; batch itself never leaves this
    with pytest.raises(ValueError, match="not a readable record"):
        kb.load_batch(store)
    run = kb.batch(folder, store, scheduler="sequential", quiet=True)
    assert (run.done, run.failed, run.skipped) == (1, 0, 2)
    assert len(kb.load_batch(store)) == 3


# ---------------------------------------------------------------------------------------------
# settings refused up front, messages


BAD_SETTINGS = [
    ({"step": 0}, ValueError, "step"),
    ({"step": 1.5}, TypeError, "step"),
    ({"start": -1}, ValueError, "start"),
    ({"window": 2}, ValueError, "window"),
    ({"band": 1}, ValueError, "band"),
    ({"threshold": 2.0}, ValueError, "threshold"),
    ({"method": "fast"}, ValueError, "method"),
    ({"sigma": "abc"}, TypeError, "sigma"),
    ({"sigma": -1.0}, ValueError, "sigma"),
    ({"error": "chord"}, ValueError, "error"),
    ({"error": "line", "mode": "both"}, ValueError, "line"),
    ({"time_weight": 1.0}, ValueError, "time_weight"),
    ({"mode": "sideways"}, ValueError, "mode"),
    ({"mode": "translation", "rotation_joints": ["Head"]}, ValueError, "rotation_joints"),
    ({"locators": "weird", "mode": "both"}, ValueError, "locators"),
    ({"seed": 3}, ValueError, "seed"),
    ({"k_max": 1}, ValueError, "k_max"),
    ({"k_max": 2.5}, TypeError, "k_max"),
    ({"fixed": [-1]}, ValueError, "fixed"),
    ({"k_range": []}, ValueError, "k_range"),
]


@pytest.mark.parametrize(("settings", "error", "word"), BAD_SETTINGS)
def test_malformed_settings_are_refused_before_any_take_runs(settings, error, word, takes,
                                                             tmp_path, monkeypatch):
    def no_take(*args, **kwargs):
        raise AssertionError("a take ran")

    monkeypatch.setattr(runner, "analyze_take", no_take)
    store = tmp_path / "store"
    with pytest.raises(error, match=word) as info:
        kb.batch(takes, store, scheduler="sequential", quiet=True, **settings)
    assert str(sys.maxsize) not in str(info.value)
    assert not store.exists()  # nothing created either


def test_good_settings_pass_the_check(takes, tmp_path):
    """The dry run accepts what a take accepts, whatever the take's length or skeleton."""
    for given in ({"k_max": 40, "fixed": [30], "step": 2, "start": 5, "stop": 59},
                  {"mode": "rotation", "rotation_joints": ["Head"], "method": "banded",
                   "band": 1000, "window": 4000},
                  {"error": "line", "mode": "translation", "time_weight": 0.5, "sigma": 0.0},
                  {"locators": "random", "seed": 1, "radius": 3.0, "k_range": [2, 3, 4]}):
        batch_settings.check_settings(batch_settings.complete_settings(given))


@pytest.mark.parametrize(
    ("options", "word"),
    [
        (["--step", "0"], "--step"),
        (["--step", "auto"], "--step"),
        (["--sigma", "abc"], "--sigma"),
        (["--sigma", "inf"], "--sigma"),
        (["--window", "2"], "--window"),
        (["--band", "1"], "--band"),
        (["--k-max", "1"], "--k-max"),
        (["--method", "fast"], "--method"),
        (["--threshold", "0"], "--threshold"),
        (["--rotation-joints", "Head"], "--rotation-joints"),
    ],
)
def test_command_line_settings_are_usage_errors(options, word, tmp_path, capsys):
    from keyposes import cli

    folder = tmp_path / "takes"
    folder.mkdir()
    (folder / "a.bvh").write_text(bvh_text(60, seed=3))
    store = tmp_path / "s"
    status = cli.main(["batch", str(folder), "--out", str(store), "--scheduler", "sequential",
                       *options])
    captured = capsys.readouterr()
    assert status == 2, captured.err
    assert captured.err.startswith("keyposes: error: ") and captured.err.count("\n") == 1
    assert word in captured.err and captured.out == ""
    assert not store.exists()


def test_batch_shares_the_analysis_options_of_the_other_commands():
    from keyposes import cli

    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))

    def analysis_options(parser):
        group = next(g for g in parser._action_groups
                     if g.title in ("what to analyse", "analysis settings (the same for every "
                                    "take)"))
        return {s for a in group._group_actions for s in a.option_strings}

    shared = analysis_options(sub.choices["diagram"]) - {"-r", "--frames", "--fixed"}
    assert shared <= analysis_options(sub.choices["batch"])
    args = sub.choices["batch"].parse_args(["x", "--out", "s", "--threshold", "0.3",
                                            "--rotation-joints", "Head", "-m", "both"])
    assert (args.threshold, args.rotation_joints, args.step) == (0.3, ["Head"], None)
    assert "default: 1" in sub.choices["batch"].format_help()
    assert sub.choices["batch"].parse_args(["x", "--out", "s", "-r"]).recursive


def test_failure_lines_name_the_path_first(takes, tmp_path, capsys):
    missing = tmp_path / "gone.bvh"
    corrupt = takes / "corrupt.bvh"
    kb.batch([corrupt, takes / "empty.bvh", missing], tmp_path / "store",
             scheduler="sequential")
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "failed:" in ln]
    assert len(lines) == 3
    for line in lines:
        path = line.split("failed: ", 1)[1].split(": ", 1)[0]
        assert path in (str(corrupt), str(takes / "empty.bvh"), str(missing))
        assert line.count(path) == 1
    assert any(f"failed: {corrupt}: BVHError: line " in ln for ln in lines)
    assert any(f"failed: {missing}: FileNotFoundError: " in ln for ln in lines)
    # The stored message keeps the reader's full text.
    assert kb.load_batch(tmp_path / "store").errors[str(corrupt)].message.startswith(
        str(corrupt))


def test_load_batch_names_its_parameter(tmp_path):
    take = tmp_path / "file.bvh"
    take.write_text(bvh_text(60, seed=1))
    with pytest.raises(ValueError, match=r"^store must be a folder") as info:
        kb.load_batch(take)
    assert "out" not in str(info.value).split(",")[0]
    with pytest.raises(TypeError, match=r"^store must be a folder path"):
        kb.load_batch(3)
    with pytest.raises(ValueError, match=r"^out must be a folder"):
        kb.batch(take, take, scheduler="sequential")


def test_a_second_run_on_a_busy_store_is_refused(takes, tmp_path, capsys):
    """While one run holds the store, another (here: a process holding its lock) is refused
    before it touches anything: it would redo the same takes and delete the first run's
    temporary files as leftovers. Once the holder is gone the store is free again."""
    from keyposes import cli

    store = tmp_path / "store"
    one = [good_paths(takes)[0]]
    kb.batch(one, store, scheduler="sequential", quiet=True)
    tmp = store / "takes" / ".take-x.parquet.1-abcd.tmp"  # a running run's temporary file
    tmp.write_bytes(b"half")
    holder = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(f"""
            import sys, time
            from keyposes.batch.store import Store
            with Store.open({str(store)!r}, create=False).lock():
                print("held", flush=True)
                time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(keyposes.StoreBusyError, match=rf"process {holder.pid}\) is writing"):
            kb.batch(one, store, scheduler="sequential", quiet=True)
        status = cli.main(["batch", *one, "--out", str(store), "--scheduler", "sequential",
                           "-q"])
        err = capsys.readouterr().err
        assert status == 2 and err.startswith("keyposes: error: store: another keyposes "
                                              "batch run") and err.count("\n") == 1
        assert tmp.exists()  # the busy run's files were left alone
    finally:
        holder.kill()
        holder.wait()
    summary = kb.batch(one, store, scheduler="sequential", quiet=True)
    assert summary.skipped == 1 and not tmp.exists()
