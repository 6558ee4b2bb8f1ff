"""The worker side of a batch run: one take analysed, never raising for a bad take."""

from __future__ import annotations

import json
import os
import time
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from keyposes._defaults import MAX_BVH_BYTES, MIN_FRAMES


def limit_numba_threads(host_threads: Mapping[str, int] | None) -> None:
    """Give this worker's Numba its share of the host's cores (at least one thread).

    ``host_threads`` maps a host to the number of Dask worker threads on it; a worker thread
    gets ``cores // host_threads`` Numba threads, so all workers on a host together use about
    as many threads as the host has cores. Numba's thread count is per calling thread, so this
    is called inside every task.
    """
    if host_threads is None:
        return
    import numba

    try:
        from distributed import get_worker

        worker = get_worker()
        host = worker.address.rsplit(":", 1)[0]
        busy = host_threads.get(host) or worker.state.nthreads
    except (ImportError, ValueError, AttributeError):
        busy = 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    numba.set_num_threads(max(1, min(numba.config.NUMBA_NUM_THREADS, cores // max(1, busy))))


def analyze_bytes(name: str, data: bytes, settings: Mapping[str, Any],
                  max_bytes: int = MAX_BVH_BYTES) -> dict[str, Any]:
    """Analyse one take; the arrays a record needs. Raises whatever the library raises."""
    from keyposes.analysis import analyze
    from keyposes.curve import curve_from_animation
    from keyposes.io.bvh import parse_bvh

    anim = parse_bvh(data, source=name, max_bytes=max_bytes)
    curve = curve_from_animation(anim, **settings["curve"])
    if len(curve.frames) < MIN_FRAMES:  # as every command refuses it, not stored
        step = "" if len(curve.frames) == anim.n_frames else \
            f", {len(curve.frames)} of them analysed (the settings' start, stop and step)"
        raise ValueError(f"the take must have at least {MIN_FRAMES} frames to analyse (both "
                         f"ends and one between), got {anim.n_frames}{step}")
    res = analyze(curve, **settings["analysis"])
    frames = np.asarray(res.frames, dtype=np.int64)
    return {
        "status": "ok",
        "n_frames": int(np.asarray(anim.positions).shape[0]),
        "fps": float(anim.fps),
        "frame_time": float(anim.frame_time),
        "frames": frames,
        "raw": np.asarray(res.diagram.raw, dtype=np.float64),
        "values": np.asarray(res.diagram.values, dtype=np.float64),
        "sigma": float(res.diagram.sigma),
        "ks": np.asarray(res.diagram.ks, dtype=np.int64),
        "ck": np.asarray(res.selections.errors, dtype=np.float64),
        "keyposes": np.asarray(res.keyposes(), dtype=np.int64),
        "method": str(res.method),
    }


def analyze_take(name: str, data: bytes, settings_json: str, host_threads=None,
                 max_bytes: int = MAX_BVH_BYTES) -> dict:
    """The task run on a worker (or in-process): never raises for a bad take."""
    start = time.perf_counter()
    # catch_warnings is process-wide: with several threads per worker a warning may be kept
    # with a neighbouring take (one thread per worker, the default, has no such mix-up).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            limit_numba_threads(host_threads)
            out = analyze_bytes(name, data, json.loads(settings_json), max_bytes)
        except Exception as exc:  # isolated: the take becomes an error record
            out = error_dict(exc)
    messages = []
    for w in caught:  # e.g. a BVHWarning about the header's frame count, kept with the take
        text = f"{w.category.__name__}: {w.message}"
        if text not in messages:
            messages.append(text)
    out["warnings"] = messages
    out["seconds"] = time.perf_counter() - start
    return out


def without_path(message: str, path: str) -> str:
    """``message`` without a leading ``path`` (the BVH reader starts with the file's name),
    so that a failure line names the path once, in front."""
    if message.startswith(path):
        rest = message[len(path):].lstrip(",:").lstrip()
        if rest:
            return rest
    return message


def error_dict(exc: BaseException) -> dict[str, Any]:
    return {
        "status": "error",
        "error_type": type(exc).__name__,
        "message": str(exc) or repr(exc),
    }
