"""Running a batch: the local or remote Dask cluster, the takes in flight, the summary."""

from __future__ import annotations

import contextlib
import logging
import os
import time
import uuid
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from keyposes._defaults import MAX_BVH_BYTES
from keyposes._progress import ProgressLine
from keyposes._validation import check_int
from keyposes.batch.inputs import expand, sha256, sha256_file, take_key
from keyposes.batch.results import BatchSummary
from keyposes.batch.settings import check_settings, complete_settings, dump_settings
from keyposes.batch.store import DASK_HINT, Store, import_pyarrow
from keyposes.batch.worker import analyze_take, error_dict, without_path
from keyposes.exceptions import BVHSizeError

_SCATTER_BYTES = 1 << 20  # send bigger files to the cluster with scatter, not inside the task
_SEQUENTIAL = "sequential"


def import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(f"{DASK_HINT} (dask.distributed is missing: {exc})") from exc
    return distributed


class _Progress:
    """The run's progress line over takes (a line per 10% when stderr is not a terminal)."""

    def __init__(self, total: int, quiet: bool):
        self.total = total
        self.start = time.perf_counter()
        self.line = ProgressLine("keyposes batch", enabled=not quiet and total > 0,
                                 piped_lines=True)
        self.line.__enter__()

    def update(self, counts: _Counts) -> None:
        n = counts.done + counts.failed + counts.skipped
        rate = counts.done / max(1e-9, time.perf_counter() - self.start)
        self.line.update(n / max(1, self.total), f"{n}/{self.total} takes: {counts.done} done, "
                         f"{counts.failed} failed, {counts.skipped} skipped, "
                         f"{rate:.2f} takes/s")

    def message(self, text: str) -> None:
        self.line.message(text)

    def close(self) -> None:
        self.line.close(done=False)


@dataclass
class _Counts:
    done: int = 0
    failed: int = 0
    skipped: int = 0


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _local_cluster(n_workers: int):
    """A loopback LocalCluster: n worker processes of one thread, Numba's threads split."""
    distributed = import_distributed()
    numba_threads = max(1, _cores() // n_workers)
    env = {"NUMBA_NUM_THREADS": str(numba_threads)}
    return distributed.LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",  # the HTTP server always starts: a free loopback port
        silence_logs=logging.ERROR,
        env=env,
    )


def _host_threads(client) -> dict[str, int]:
    hosts: dict[str, int] = {}
    for address, info in client.scheduler_info(n_workers=-1)["workers"].items():
        host = address.rsplit(":", 1)[0]
        hosts[host] = hosts.get(host, 0) + int(info.get("nthreads", 1))
    return hosts


@contextlib.contextmanager
def _client_for(scheduler, workers: int | None, n_todo: int) -> Iterator[Any]:
    distributed = import_distributed()
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    if scheduler is not None:
        with distributed.Client(scheduler, set_as_default=False) as client:
            yield client
        return
    n = workers if workers is not None else max(1, min(_cores(), n_todo))
    with _local_cluster(n) as cluster, distributed.Client(cluster, set_as_default=False) as client:
        yield client


def _read_bytes(path: str, handle, max_bytes: int) -> bytes | None:
    """The file's bytes, or None once an unreadable file, or one of more than ``max_bytes``,
    is handled as an error record."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        handle(path, None, error_dict(exc))
        return None
    if len(data) > max_bytes:
        handle(path, None, error_dict(BVHSizeError(
            f"{path}: larger than max_bytes={max_bytes:,} bytes; give batch a larger "
            "max_bytes (--max-read) to read it", max_bytes)))
        return None
    return data


def _run_sequential(jobs, settings_json, handle, max_bytes) -> None:
    for path in jobs:
        data = _read_bytes(path, handle, max_bytes)
        if data is not None:
            handle(path, sha256(data), analyze_take(path, data, settings_json,
                                                    max_bytes=max_bytes))


def _run_dask(client, jobs, settings_json, handle, max_bytes) -> None:
    """Run the takes on the cluster, a bounded number in flight, results handled as they come.

    Takes never raise inside the task, so a failed future means its worker died (or the task
    was lost). A dying worker also fails the other tasks it held, so those takes are first
    put aside and then rerun one at a time: only a take that kills its worker on its own
    becomes an error record.
    """
    host_threads = _host_threads(client)
    window = max(2, 2 * sum(host_threads.values()))
    suspects = _run_window(client, jobs, settings_json, host_threads, window, handle, None,
                           max_bytes)
    _run_window(client, suspects, settings_json, host_threads, 1, handle, handle, max_bytes)


def _run_window(client, jobs, settings_json, host_threads, window, handle, on_lost,
                max_bytes) -> list:
    distributed = import_distributed()
    pending: dict[Any, tuple[str, str]] = {}
    completed = distributed.as_completed(loop=client.loop)
    queue = iter(jobs)
    lost: list[str] = []

    def submit_next() -> bool:
        for path in queue:
            data = _read_bytes(path, handle, max_bytes)
            if data is None:
                continue
            digest = sha256(data)
            arg = client.scatter(data, hash=False) if len(data) > _SCATTER_BYTES else data
            future = client.submit(
                analyze_take,
                path,
                arg,
                settings_json,
                host_threads,
                max_bytes,
                key=f"keyposes-take-{take_key(path)}-{uuid.uuid4().hex[:8]}",
                pure=False,
            )
            pending[future] = (path, digest)
            completed.add(future)
            return True
        return False

    for _ in range(window):
        if not submit_next():
            break
    for future in completed:
        path, digest = pending.pop(future)
        try:
            out = future.result()
        except Exception as exc:  # the worker died (KilledWorker) or the task was lost
            if on_lost is None:
                lost.append(path)
            else:
                on_lost(path, digest, error_dict(exc))
        else:
            handle(path, digest, out)
        future.release()
        submit_next()
    return lost


def _check_workers(workers) -> int | None:
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int | np.integer):
        raise TypeError(f"workers must be a positive integer or None, got {workers!r}")
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    return int(workers)


def batch(
    paths,
    out,
    *,
    recursive: bool = False,
    scheduler=None,
    workers: int | None = None,
    quiet: bool = False,
    max_bytes: int = MAX_BVH_BYTES,
    **settings,
) -> BatchSummary:
    """Analyse many BVH takes on a Dask cluster into one resumable result store.

    Every take is loaded with :func:`keyposes.load_bvh`, turned into a curve with
    :func:`keyposes.curve_from_animation` and analysed with :func:`keyposes.analyze`, with the
    same ``settings`` for all. Each result is one Parquet file in ``out`` (schema in
    ``docs/batch.md``), written atomically; read the store back with :func:`load_batch`.

    Parameters
    ----------
    paths : path or iterable of paths
        BVH files (``.bvh``, ``.bvh.gz``), folders of them, or glob patterns.
    out : path
        The result store, a folder; created if needed. A rerun into the same store skips takes
        already stored with the same content hash (sha256 of the file's bytes) and settings, and
        retries takes that failed.
    recursive : bool
        Search folders (and ``**`` in glob patterns) recursively.
    scheduler : None, str or distributed.Client
        ``None``: start a loopback ``LocalCluster`` with one single-threaded worker process per
        core (or ``workers``) and the cores split between the workers' Numba threads. A string:
        the address of an existing Dask scheduler (e.g. ``"tcp://10.0.0.5:8786"``); its workers
        need keyposes installed, not the files. A ``Client``: use it (it is not closed).
        ``"sequential"``: no Dask, one take after the other in this process.
    workers : int, optional
        Number of worker processes of the local cluster (default: the number of cores, at most
        the number of takes to analyse). Only with ``scheduler=None``.
    quiet : bool
        No progress bar (it goes to stderr) and no per-failure messages.
    max_bytes : int, default 1 GiB
        The most bytes read from a take, and the most a ``.bvh.gz`` may inflate to (as
        :func:`keyposes.load_bvh`); a larger take becomes an error record.
    **settings
        Keyword arguments of ``curve_from_animation`` (e.g. ``joints``, ``mode``) and of
        ``analyze`` (e.g. ``sigma``, ``k_max``, ``error``). Unset ones take the library
        defaults; the complete settings are stored with every take.

    Returns
    -------
    BatchSummary
        Counts of takes done, failed and skipped; ``str()`` of it is the summary line
        ``"N done, N failed, N skipped"``.

    Raises
    ------
    ImportError
        If Dask or pyarrow is missing (``pip install "keyposes[dask]"``).
    TypeError, ValueError
        For unknown or malformed settings, bad ``workers``/``scheduler``, no BVH files in
        ``paths``, or an ``out`` folder that holds other files. Problems with single takes
        never raise: they become error records.
    StoreBusyError
        (an ``OSError``) If another batch run is writing to ``out``.

    Examples
    --------
    >>> summary = keyposes.batch("cmu/", "cmu-store", recursive=True, sigma=3.0)  # doctest: +SKIP
    >>> print(summary)  # doctest: +SKIP
    2548 done, 3 failed, 0 skipped
    >>> results = keyposes.load_batch("cmu-store")  # doctest: +SKIP
    """
    start = time.perf_counter()
    import_pyarrow()
    workers = _check_workers(workers)
    sequential = isinstance(scheduler, str) and scheduler == _SEQUENTIAL
    if scheduler is not None and not sequential:
        if workers is not None:
            raise ValueError(
                "workers sizes the local cluster and cannot be combined with scheduler; "
                "size an existing cluster where it is started"
            )
        if not isinstance(scheduler, str):
            distributed = import_distributed()
            if not isinstance(scheduler, distributed.Client):
                raise TypeError(
                    f"scheduler must be None, a scheduler address (str), a distributed.Client "
                    f"or 'sequential', got {type(scheduler).__name__}"
                )
    elif not sequential:
        import_distributed()
    max_bytes = check_int(max_bytes, "max_bytes", 1)
    complete = complete_settings(settings)
    check_settings(complete)
    settings_json = dump_settings(complete)
    files, missing = expand(paths, recursive)
    store = Store.open(out, create=True)
    with store.lock():
        return _run_batch(store, files, missing, settings_json, sequential, scheduler,
                          workers, quiet, start, max_bytes)


def _run_batch(store, files, missing, settings_json, sequential, scheduler, workers, quiet,
               start, max_bytes) -> BatchSummary:
    """The run itself, with the store held (see :func:`batch`)."""
    store.clean_temporaries()
    counts = _Counts()
    progress = _Progress(len(files) + len(missing), quiet)

    def fail(path: str, digest, error_type: str, message: str) -> None:
        store.write_error(path, digest, settings_json, error_type, message)
        counts.failed += 1
        progress.message(
            f"keyposes batch: failed: {path}: {error_type}: {without_path(message, path)}"
        )

    def handle(path: str, digest, result: Mapping) -> None:
        if result["status"] == "ok":
            store.write_take(path, digest, settings_json, result)
            counts.done += 1
        else:
            fail(path, digest, result["error_type"], result["message"])
        progress.update(counts)

    try:
        for path in missing:
            fail(path, None, "FileNotFoundError", "no such file, folder or glob match")
        todo = []
        index = store.done_index()
        for path in files:
            try:
                digest = sha256_file(path)
            except OSError as exc:
                handle(path, None, error_dict(exc))
                continue
            if index is not None:
                done = index.get(path) == (digest, settings_json)
            else:
                done = store.is_done(take_key(path), path, digest, settings_json)
            if done:
                store.drop_error(take_key(path))
                counts.skipped += 1
                progress.update(counts)
            else:
                todo.append(path)
        progress.update(counts)
        if todo:
            if sequential:
                _run_sequential(todo, settings_json, handle, max_bytes)
            else:
                with _client_for(scheduler, workers, len(todo)) as client:
                    _run_dask(client, todo, settings_json, handle, max_bytes)
    finally:
        progress.close()
    return BatchSummary(
        counts.done, counts.failed, counts.skipped, str(store.root), time.perf_counter() - start
    )
