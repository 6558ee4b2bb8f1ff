"""Batch analysis of whole motion libraries on Dask: resumable, with failures isolated.

``batch(paths, out)`` analyses every BVH take under ``paths`` on a Dask cluster and writes one
Parquet file per take into the result store ``out``; ``load_batch(out)`` reads the store back
into library objects. The schema and layout are documented in ``docs/batch.md``.

Dask and pyarrow are optional (``pip install "keyposes[dask]"``) and imported only inside the
functions that need them, so ``import keyposes`` never imports them.

The module is private (``keyposes._batch``) so that ``keyposes.batch`` is plainly the
function; the package re-exports ``batch`` and ``load_batch``.

Design, in one paragraph: the client expands the paths, hashes each file (sha256 of its bytes)
and skips takes whose stored record has the same hash and settings. For the others it reads the
bytes and sends them to a worker (so a remote cluster needs the keyposes package, not the
files), the worker parses and analyses them and returns small arrays, and the client writes the
record atomically (temporary name in the same folder, fsync, ``os.replace``). A take whose
analysis raises, or whose worker dies, becomes an error record; the other takes go on.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import glob
import hashlib
import inspect
import json
import logging
import os
import sys
import textwrap
import time
import uuid
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from keyposes._files import replace_atomically
from keyposes.exceptions import StoreBusyError

__all__ = [
    "BatchResults",
    "BatchSummary",
    "TakeError",
    "TakeResult",
    "add_batch_parser",
    "batch",
    "load_batch",
    "run_batch_cli",
]

STORE_FORMAT = "keyposes-batch"
STORE_VERSION = 1
_MARKER = "keyposes-store.json"
# Held (flock) by the run writing the store: a second run would redo the same takes and
# delete the first run's temporary files as leftovers.
_LOCK = ".keyposes-store.lock"
_TAKES = "takes"
_ERRORS = "errors"
_BVH_SUFFIXES = (".bvh", ".bvh.gz")
_DASK_HINT = (
    'keyposes batch runs need Dask and pyarrow; install them with: pip install "keyposes[dask]"'
)
_SCATTER_BYTES = 1 << 20  # send bigger files to the cluster with scatter, not inside the task
_SEQUENTIAL = "sequential"

# Parameters of curve_from_animation / analyze that a batch run cannot take as settings: the
# input itself, which the batch supplies per take, and analyze's progress hook (a batch run
# has its own progress bar over takes).
_INPUT_PARAMS = frozenset(
    {"anim", "animation", "positions", "positions_or_curve", "curve", "spheres"}
)
_NOT_SETTINGS = frozenset({"progress"})


# ---------------------------------------------------------------------------------------------
# optional dependencies


def _import_pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise ImportError(f"{_DASK_HINT} (pyarrow is missing: {exc})") from exc
    return pa, pq


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(f"{_DASK_HINT} (dask.distributed is missing: {exc})") from exc
    return distributed


# ---------------------------------------------------------------------------------------------
# settings


def _keyword_params(func) -> dict[str, Any]:
    """Name -> default of the settings ``func`` accepts (everything but its input)."""
    out = {}
    for i, (name, p) in enumerate(inspect.signature(func).parameters.items()):
        if i == 0 or name in _INPUT_PARAMS or name in _NOT_SETTINGS:
            continue
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY):
            continue
        out[name] = None if p.default is p.empty else p.default
    return out


def _jsonable(value, name: str):
    """``value`` as plain JSON types (tuples and arrays become lists), or a TypeError."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite to be stored as a batch setting, got {value}")
        return value
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple | range):
        return [_jsonable(v, name) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v, name) for k, v in value.items()}
    raise TypeError(
        f"{name} must be a number, string, bool, None or a list of those to be stored as a "
        f"batch setting, got {type(value).__name__} {value!r}"
    )


def _settings(user: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The complete settings of a run: the user's values over the library defaults.

    Returns ``{"curve": {...}, "analysis": {...}}``: keyword arguments of
    ``curve_from_animation`` and ``analyze``. Filling in the defaults makes the stored settings
    say exactly what was run and makes equal runs compare equal however they were spelled.
    """
    from keyposes.analysis import analyze
    from keyposes.curve import curve_from_animation

    curve = _keyword_params(curve_from_animation)
    analysis = {k: v for k, v in _keyword_params(analyze).items() if k not in curve}
    refused = sorted(set(user) & _NOT_SETTINGS)
    if refused:
        raise TypeError(
            f"batch() does not take {', '.join(refused)}: a batch run shows its own progress "
            f"over takes (quiet=False)"
        )
    unknown = sorted(set(user) - set(curve) - set(analysis))
    if unknown:
        known = ", ".join(sorted(set(curve) | set(analysis)))
        raise TypeError(
            f"batch() got unknown analysis setting(s) {', '.join(unknown)}; "
            f"the settings are the keyword arguments of curve_from_animation() and analyze(): "
            f"{known}"
        )
    for name, value in user.items():
        (curve if name in curve else analysis)[name] = value
    return {
        "curve": {k: _jsonable(v, k) for k, v in curve.items()},
        "analysis": {k: _jsonable(v, k) for k, v in analysis.items()},
    }


# A tiny take for the dry run of the settings: a root that moves and a joint that turns.
_DRY_BVH = (
    "HIERARCHY\nROOT Root\n{\n OFFSET 0 0 0\n"
    " CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Arm\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 8\n"
    "Frame Time: 0.03333333\n"
    + "".join(
        f"{f} {(f * f) % 5} 0 {10 * f} 0 0 {(37 * f) % 90} {(11 * f * f) % 45} 0\n"
        for f in range(8)
    )
)


def _check_settings(settings: Mapping[str, Mapping[str, Any]]) -> None:
    """Refuse malformed settings once, before any take runs, with the library's own checks.

    The settings that do not depend on the take are checked by a dry run of
    ``curve_from_animation`` and ``analyze`` on a tiny synthetic take, so the checks (and
    their messages) are exactly the analysis'. The rest is checked by the validators the
    analysis calls, with no upper limit: ``k_max``, ``fixed``, ``k_range``, ``start``,
    ``stop`` and ``step`` are whole numbers of the right sign. What only a take can tell
    (joint names, frames past its end, a k larger than it, one weight per part) is checked
    per take: such a take becomes an error record.
    """
    from keyposes._validation import as_int, check_frames, check_k
    from keyposes.analysis import analyze
    from keyposes.curve import _check_int, curve_from_animation
    from keyposes.io.bvh import parse_bvh

    c, a = settings["curve"], settings["analysis"]
    for name, low in (("start", 0), ("stop", 1), ("step", 1)):
        if c.get(name) is not None:
            _check_int(c[name], name, low)
    huge = sys.maxsize  # no take is longer: only the take-free part of the checks can fail
    try:
        if a.get("k_max") is not None:
            check_k(a["k_max"], huge, "k_max")
        check_frames(a.get("fixed"), huge, "fixed")
    except ValueError as exc:
        raise ValueError(
            str(exc).replace(f"0..{huge - 1} (the frames of the take)", "0..N-1 (N: the "
                             "analysed frames of each take)")
            .replace(f"the number of frames {huge}", "the analysed frames of each take")
        ) from None
    if a.get("k_range") is not None:
        try:
            ks = [as_int(k, "k_range") for k in a["k_range"]]
        except TypeError:
            if isinstance(a["k_range"], list):
                raise
            raise TypeError(f"k_range must be a sequence of whole numbers, got "
                            f"{a['k_range']!r}") from None
        if not ks:
            raise ValueError("k_range is empty; give at least one k")
    dry = parse_bvh(_DRY_BVH.encode(), source="<batch settings check>")
    take_free = {k: v for k, v in c.items()
                 if k not in ("joints", "rotation_joints", "start", "stop", "step")}
    if c.get("rotation_joints") is not None:
        take_free["rotation_joints"] = [0]  # the joints are the take's; the mode check is not
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # e.g. "window longer than the take": about the dummy
        curve = curve_from_animation(dry, **take_free)
        free = {k: v for k, v in a.items() if k not in ("k_max", "fixed", "k_range", "weights")}
        try:
            analyze(curve, **free)
        except ArithmeticError as exc:
            raise ValueError(
                f"the settings {_settings_json({'analysis': free})} fail on a test take "
                f"({type(exc).__name__}: {exc})"
            ) from exc


def _settings_json(settings: Mapping[str, Any]) -> str:
    return json.dumps(settings, sort_keys=True, separators=(",", ":"), allow_nan=False)


# ---------------------------------------------------------------------------------------------
# inputs


def _is_bvh(name: str) -> bool:
    return name.lower().endswith(_BVH_SUFFIXES)


def _folder_takes(folder: Path, recursive: bool) -> list[Path]:
    found = folder.rglob("*") if recursive else folder.glob("*")
    return [p for p in found if _is_bvh(p.name) and p.is_file()]


def _expand(paths, recursive: bool) -> tuple[list[str], list[str]]:
    """Absolute paths of the takes to analyse (sorted, unique) and the given paths not found.

    Files are taken as given; folders contribute their ``.bvh``/``.bvh.gz`` files (recursively
    on request); anything else is a glob pattern (``**`` matches folders when recursive).
    """
    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    try:
        items = [os.fspath(p) for p in paths]
    except TypeError:
        raise TypeError(
            f"paths must be a path or an iterable of paths (str or os.PathLike), got {paths!r}"
        ) from None
    if not items:
        raise ValueError("paths is empty; give at least one BVH file, folder or glob pattern")
    found: set[str] = set()
    missing: list[str] = []
    for item in items:
        p = Path(item)
        if p.is_file():
            found.add(os.path.abspath(p))
        elif p.is_dir():
            found.update(os.path.abspath(q) for q in _folder_takes(p, recursive))
        elif glob.has_magic(item):
            for match in glob.glob(item, recursive=recursive):
                q = Path(match)
                if q.is_dir():
                    found.update(os.path.abspath(r) for r in _folder_takes(q, recursive))
                elif q.is_file() and _is_bvh(q.name):
                    found.add(os.path.abspath(q))
        else:
            missing.append(os.path.abspath(p))
    if not found and not missing:
        raise ValueError(
            f"paths: no BVH files ({', '.join(_BVH_SUFFIXES)}) found in {', '.join(items)}"
            + ("" if recursive else "; pass recursive=True (--recursive) to search sub-folders")
        )
    return sorted(found), sorted(set(missing))


def _take_key(path: str) -> str:
    return hashlib.sha256(path.encode("utf-8", "surrogateescape")).hexdigest()[:32]


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# the worker side


def _limit_numba_threads(host_threads: Mapping[str, int] | None) -> None:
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


def _analyze_bytes(name: str, data: bytes, settings: Mapping[str, Any]) -> dict[str, Any]:
    """Analyse one take; the arrays a record needs. Raises whatever the library raises."""
    from keyposes.analysis import analyze
    from keyposes.curve import curve_from_animation
    from keyposes.io.bvh import parse_bvh

    anim = parse_bvh(data, source=name)
    curve = curve_from_animation(anim, **settings["curve"])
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
        "method": str(getattr(res, "method", "exact")),
    }


def _analyze_take(name: str, data: bytes, settings_json: str, host_threads=None) -> dict:
    """The task run on a worker (or in-process): never raises for a bad take."""
    start = time.perf_counter()
    # catch_warnings is process-wide: with several threads per worker a warning may be kept
    # with a neighbouring take (one thread per worker, the default, has no such mix-up).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _limit_numba_threads(host_threads)
            out = _analyze_bytes(name, data, json.loads(settings_json))
        except Exception as exc:  # isolated: the take becomes an error record
            out = _error_dict(exc)
    messages = []
    for w in caught:  # e.g. a BVHWarning about the header's frame count, kept with the take
        text = f"{w.category.__name__}: {w.message}"
        if text not in messages:
            messages.append(text)
    out["warnings"] = messages
    out["seconds"] = time.perf_counter() - start
    return out


def _without_path(message: str, path: str) -> str:
    """``message`` without a leading ``path`` (the BVH reader starts with the file's name),
    so that a failure line names the path once, in front."""
    if message.startswith(path):
        rest = message[len(path):].lstrip(",:").lstrip()
        if rest:
            return rest
    return message


def _error_dict(exc: BaseException) -> dict[str, Any]:
    return {
        "status": "error",
        "error_type": type(exc).__name__,
        "message": str(exc) or repr(exc),
    }


# ---------------------------------------------------------------------------------------------
# the store


def _now() -> _dt.datetime:
    return _dt.datetime.now(_dt.UTC)


def _list_array(pa, values: np.ndarray, type_):
    flat = pa.array(np.ascontiguousarray(values), type=type_)
    return pa.ListArray.from_arrays(pa.array([0, len(flat)], type=pa.int32()), flat)


def _take_schema(pa):
    f64, i64, lst = pa.float64(), pa.int64(), pa.list_
    return pa.schema(
        [
            ("path", pa.string()),
            ("sha256", pa.string()),
            ("settings", pa.string()),
            ("n_frames", i64),
            ("fps", f64),
            ("frame_time", f64),
            ("keypose_frame", lst(i64)),
            ("keypose_time", lst(f64)),
            ("keypose_saliency", lst(f64)),
            ("ck", lst(f64)),
            ("frame", lst(i64)),
            ("raw", lst(f64)),
            ("saliency", lst(f64)),
            ("sigma", f64),
            ("ks", lst(i64)),
            ("method", pa.string()),
            ("warnings", lst(pa.string())),
            ("keyposes_version", pa.string()),
            ("written_at", pa.timestamp("us", tz="UTC")),
            ("seconds", f64),
        ],
        metadata={b"keyposes": json.dumps({"format": STORE_FORMAT, "version": STORE_VERSION})},
    )


def _error_schema(pa):
    return pa.schema(
        [
            ("path", pa.string()),
            ("sha256", pa.string()),
            ("settings", pa.string()),
            ("error_type", pa.string()),
            ("message", pa.string()),
            ("keyposes_version", pa.string()),
            ("written_at", pa.timestamp("us", tz="UTC")),
        ],
        metadata={b"keyposes": json.dumps({"format": STORE_FORMAT, "version": STORE_VERSION})},
    )


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not possible on every platform (e.g. Windows)
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_atomic(table, dest: Path) -> None:
    """Write ``table`` to ``dest`` so that ``dest`` is either absent, the old file or complete.

    The data goes to a hidden temporary file in the same folder (readers of the store and
    pyarrow datasets skip names starting with '.'), is flushed to disk, then renamed over
    ``dest`` in one step.
    """
    _, pq = _import_pyarrow()
    replace_atomically(dest, lambda fh: pq.write_table(table, fh), binary=True, fsync=True)
    _fsync_dir(dest.parent)


class _Store:
    """The folder of a result store (layout in docs/batch.md)."""

    def __init__(self, root: Path):
        self.root = root
        self.takes = root / _TAKES
        self.errors = root / _ERRORS

    @classmethod
    def open(cls, out, *, create: bool, name: str = "out") -> _Store:
        """The store in folder ``out``; ``name`` is the caller's parameter, for messages."""
        try:
            root = Path(os.fspath(out))
        except TypeError:
            raise TypeError(
                f"{name} must be a folder path (str or os.PathLike), got {out!r}"
            ) from None
        marker = root / _MARKER
        if root.exists() and not root.is_dir():
            what = "for the result store" if create else "holding a batch store"
            raise ValueError(f"{name} must be a folder {what}, but {root} is a file")
        if not marker.is_file():
            if not create:
                raise FileNotFoundError(
                    f"store: {root} is not a keyposes batch store (no {_MARKER} in it); "
                    f"create one with keyposes.batch(paths, out={str(root)!r})"
                )
            if root.exists() and any(root.iterdir()):
                raise ValueError(
                    f"{name}: {root} is a folder with other files in it and not a keyposes batch "
                    f"store; give a new or empty folder"
                )
        else:
            info = json.loads(marker.read_text(encoding="utf-8"))
            if info.get("format") != STORE_FORMAT or info.get("version", 0) > STORE_VERSION:
                raise ValueError(
                    f"store: {root} has format {info.get('format')!r} version "
                    f"{info.get('version')!r}; this keyposes reads {STORE_FORMAT!r} up to "
                    f"version {STORE_VERSION}"
                )
        store = cls(root)
        if create:
            store.takes.mkdir(parents=True, exist_ok=True)
            store.errors.mkdir(parents=True, exist_ok=True)
            if not marker.is_file():
                info = {"format": STORE_FORMAT, "version": STORE_VERSION}
                tmp = root / f".{_MARKER}.{os.getpid()}.tmp"
                tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
                os.replace(tmp, marker)
        return store

    def take_file(self, key: str) -> Path:
        return self.takes / f"take-{key}.parquet"

    def error_file(self, key: str) -> Path:
        return self.errors / f"take-{key}.parquet"

    @contextlib.contextmanager
    def lock(self):
        """Hold the store for one run (an advisory lock, released when the run ends or its
        process dies); :class:`StoreBusyError` if another run holds it. Where the platform
        has no ``fcntl`` (Windows) runs are not guarded."""
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX
            yield
            return
        fd = os.open(self.root / _LOCK, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
                who = f" (process {holder})" if holder.isdigit() else ""
                raise StoreBusyError(
                    f"store: another keyposes batch run{who} is writing to {self.root}; "
                    "wait for it to finish, or use another store"
                ) from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
            yield
        finally:
            os.close(fd)

    def clean_temporaries(self) -> None:
        """Remove temporary files a killed run left behind (never a finished record)."""
        for folder in (self.takes, self.errors):
            for tmp in folder.glob(".*.tmp"):
                with contextlib.suppress(OSError):
                    tmp.unlink()

    def done_index(self) -> dict[str, tuple[str, str]] | None:
        """path -> (sha256, settings) of every stored take, read in one scan; None if some
        record cannot be read (then :meth:`is_done` checks take by take)."""
        _import_pyarrow()
        import pyarrow.dataset as ds

        files = [str(p) for p in self.takes.glob("take-*.parquet")]
        if not files:
            return {}
        try:
            table = ds.dataset(files, format="parquet").to_table(
                columns=["path", "sha256", "settings"]
            )
        except Exception:
            return None
        cols = [table.column(name).to_pylist() for name in ("path", "sha256", "settings")]
        return {path: (digest, settings) for path, digest, settings in zip(*cols, strict=True)}

    def is_done(self, key: str, path: str, digest: str, settings_json: str) -> bool:
        _, pq = _import_pyarrow()
        dest = self.take_file(key)
        if not dest.is_file():
            return False
        try:
            row = pq.read_table(dest, columns=["path", "sha256", "settings"]).to_pylist()[0]
        except Exception:  # an unreadable record is redone (and overwritten)
            return False
        return row == {"path": path, "sha256": digest, "settings": settings_json}

    def write_take(self, path: str, digest: str, settings_json: str, out: Mapping) -> None:
        pa, _ = _import_pyarrow()
        from keyposes import __version__

        frames, values = out["frames"], out["values"]
        kp = out["keyposes"]
        idx = np.searchsorted(frames, kp)
        columns = {
            "path": pa.array([path]),
            "sha256": pa.array([digest]),
            "settings": pa.array([settings_json]),
            "n_frames": pa.array([out["n_frames"]], pa.int64()),
            "fps": pa.array([out["fps"]], pa.float64()),
            "frame_time": pa.array([out["frame_time"]], pa.float64()),
            "keypose_frame": _list_array(pa, kp, pa.int64()),
            "keypose_time": _list_array(pa, kp * out["frame_time"], pa.float64()),
            "keypose_saliency": _list_array(pa, values[idx], pa.float64()),
            "ck": _list_array(pa, out["ck"], pa.float64()),
            "frame": _list_array(pa, frames, pa.int64()),
            "raw": _list_array(pa, out["raw"], pa.float64()),
            "saliency": _list_array(pa, values, pa.float64()),
            "sigma": pa.array([out["sigma"]], pa.float64()),
            "ks": _list_array(pa, out["ks"], pa.int64()),
            "method": pa.array([out.get("method", "exact")], pa.string()),
            "warnings": pa.array([list(out.get("warnings", []))], pa.list_(pa.string())),
            "keyposes_version": pa.array([__version__]),
            "written_at": pa.array([_now()], pa.timestamp("us", tz="UTC")),
            "seconds": pa.array([out.get("seconds", float("nan"))], pa.float64()),
        }
        schema = _take_schema(pa)
        table = pa.Table.from_arrays([columns[f.name] for f in schema], schema=schema)
        key = _take_key(path)
        _write_atomic(table, self.take_file(key))
        with contextlib.suppress(FileNotFoundError):
            self.error_file(key).unlink()

    def write_error(self, path: str, digest, settings_json: str, error_type, message) -> None:
        pa, _ = _import_pyarrow()
        from keyposes import __version__

        schema = _error_schema(pa)
        row = {
            "path": path,
            "sha256": digest,
            "settings": settings_json,
            "error_type": error_type,
            "message": message,
            "keyposes_version": __version__,
            "written_at": _now(),
        }
        table = pa.Table.from_pylist([row], schema=schema)
        key = _take_key(path)
        _write_atomic(table, self.error_file(key))
        # The path's old result (if any) described other content or settings: drop it, so each
        # path has one record, its latest attempt.
        with contextlib.suppress(FileNotFoundError):
            self.take_file(key).unlink()

    def drop_error(self, key: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.error_file(key).unlink()


# ---------------------------------------------------------------------------------------------
# progress and summary


class _Progress:
    """A one-line progress bar over takes on stderr (a line per 10% when not a terminal)."""

    def __init__(self, total: int, quiet: bool, stream=None):
        self.total = total
        self.stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and total > 0
        self.tty = self.enabled and getattr(self.stream, "isatty", lambda: False)()
        self.start = time.perf_counter()
        self.last_draw = 0.0
        self.last_decile = -1
        self.line = ""

    def _text(self, done: int, failed: int, skipped: int) -> str:
        n = done + failed + skipped
        width = 24
        fill = width * n // max(1, self.total)
        rate = done / max(1e-9, time.perf_counter() - self.start)
        return (
            f"keyposes batch [{'#' * fill}{'.' * (width - fill)}] {n}/{self.total} takes: "
            f"{done} done, {failed} failed, {skipped} skipped, {rate:.2f} takes/s"
        )

    def update(self, done: int, failed: int, skipped: int, *, force: bool = False) -> None:
        if not self.enabled:
            return
        n = done + failed + skipped
        now = time.perf_counter()
        if self.tty:
            if force or n == self.total or now - self.last_draw > 0.1:
                self.line = self._text(done, failed, skipped)
                self.stream.write("\r" + self.line + "\x1b[K")
                self.stream.flush()
                self.last_draw = now
        else:
            decile = 10 * n // max(1, self.total)
            if decile > self.last_decile:
                self.last_decile = decile
                self.stream.write(self._text(done, failed, skipped) + "\n")
                self.stream.flush()

    def message(self, text: str) -> None:
        if not self.enabled:
            return
        if self.tty:  # the bar is drawn again, with fresh counts, by the next update
            self.stream.write("\r\x1b[K" + text + "\n")
            self.last_draw = 0.0
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty and self.line:
            self.stream.write("\n")
            self.stream.flush()


@dataclass(frozen=True)
class BatchSummary:
    """What a :func:`batch` run did. ``str(summary)`` is the one-line summary.

    Attributes
    ----------
    done, failed, skipped : int
        Takes analysed and stored by this run; takes that became error records; takes skipped
        because the store already held them with the same content hash and settings.
    store : str
        The result store's folder.
    seconds : float
        Wall time of the run.
    """

    done: int
    failed: int
    skipped: int
    store: str
    seconds: float

    def __str__(self) -> str:
        return f"{self.done} done, {self.failed} failed, {self.skipped} skipped"

    @property
    def exit_status(self) -> int:
        """0 when nothing failed, else 1 (the command line's exit status)."""
        return 0 if self.failed == 0 else 1


# ---------------------------------------------------------------------------------------------
# running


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
    distributed = _import_distributed()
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
    distributed = _import_distributed()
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


def _read_bytes(path: str) -> bytes:
    with open(path, "rb") as fh:
        return fh.read()


def _run_sequential(jobs, settings_json, handle) -> None:
    for path in jobs:
        try:
            data = _read_bytes(path)
        except OSError as exc:
            handle(path, None, _error_dict(exc))
            continue
        handle(path, _sha256(data), _analyze_take(path, data, settings_json))


def _run_dask(client, jobs, settings_json, handle) -> None:
    """Run the takes on the cluster, a bounded number in flight, results handled as they come.

    Takes never raise inside the task, so a failed future means its worker died (or the task
    was lost). A dying worker also fails the other tasks it held, so those takes are first
    put aside and then rerun one at a time: only a take that kills its worker on its own
    becomes an error record.
    """
    host_threads = _host_threads(client)
    window = max(2, 2 * sum(host_threads.values()))
    suspects = _run_window(client, jobs, settings_json, host_threads, window, handle, None)
    _run_window(client, suspects, settings_json, host_threads, 1, handle, handle)


def _run_window(client, jobs, settings_json, host_threads, window, handle, on_lost) -> list:
    distributed = _import_distributed()
    pending: dict[Any, tuple[str, str]] = {}
    completed = distributed.as_completed(loop=client.loop)
    queue = iter(jobs)
    lost: list[str] = []

    def submit_next() -> bool:
        for path in queue:
            try:
                data = _read_bytes(path)
            except OSError as exc:
                handle(path, None, _error_dict(exc))
                continue
            digest = _sha256(data)
            arg = client.scatter(data, hash=False) if len(data) > _SCATTER_BYTES else data
            future = client.submit(
                _analyze_take,
                path,
                arg,
                settings_json,
                host_threads,
                key=f"keyposes-take-{_take_key(path)}-{uuid.uuid4().hex[:8]}",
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
                on_lost(path, digest, _error_dict(exc))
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
    _import_pyarrow()
    workers = _check_workers(workers)
    sequential = isinstance(scheduler, str) and scheduler == _SEQUENTIAL
    if scheduler is not None and not sequential:
        if workers is not None:
            raise ValueError(
                "workers sizes the local cluster and cannot be combined with scheduler; "
                "size an existing cluster where it is started"
            )
        if not isinstance(scheduler, str):
            distributed = _import_distributed()
            if not isinstance(scheduler, distributed.Client):
                raise TypeError(
                    f"scheduler must be None, a scheduler address (str), a distributed.Client "
                    f"or 'sequential', got {type(scheduler).__name__}"
                )
    elif not sequential:
        _import_distributed()
    complete = _settings(settings)
    _check_settings(complete)
    settings_json = _settings_json(complete)
    files, missing = _expand(paths, recursive)
    store = _Store.open(out, create=True)
    with store.lock():
        return _run_batch(store, files, missing, settings_json, sequential, scheduler,
                          workers, quiet, start)


def _run_batch(store, files, missing, settings_json, sequential, scheduler, workers, quiet,
               start) -> BatchSummary:
    """The run itself, with the store held (see :func:`batch`)."""
    store.clean_temporaries()
    counts = _Counts()
    progress = _Progress(len(files) + len(missing), quiet)

    def fail(path: str, digest, error_type: str, message: str) -> None:
        store.write_error(path, digest, settings_json, error_type, message)
        counts.failed += 1
        progress.message(
            f"keyposes batch: failed: {path}: {error_type}: {_without_path(message, path)}"
        )

    def handle(path: str, digest, result: Mapping) -> None:
        if result["status"] == "ok":
            store.write_take(path, digest, settings_json, result)
            counts.done += 1
        else:
            fail(path, digest, result["error_type"], result["message"])
        progress.update(counts.done, counts.failed, counts.skipped)

    try:
        for path in missing:
            fail(path, None, "FileNotFoundError", "no such file, folder or glob match")
        todo = []
        index = store.done_index()
        for path in files:
            try:
                digest = _sha256_file(path)
            except OSError as exc:
                handle(path, None, _error_dict(exc))
                continue
            if index is not None:
                done = index.get(path) == (digest, settings_json)
            else:
                done = store.is_done(_take_key(path), path, digest, settings_json)
            if done:
                store.drop_error(_take_key(path))
                counts.skipped += 1
                progress.update(counts.done, counts.failed, counts.skipped)
            else:
                todo.append(path)
        progress.update(counts.done, counts.failed, counts.skipped, force=True)
        if todo:
            if sequential:
                _run_sequential(todo, settings_json, handle)
            else:
                with _client_for(scheduler, workers, len(todo)) as client:
                    _run_dask(client, todo, settings_json, handle)
    finally:
        progress.close()
    return BatchSummary(
        counts.done, counts.failed, counts.skipped, str(store.root), time.perf_counter() - start
    )


# ---------------------------------------------------------------------------------------------
# reading the store back


@dataclass(frozen=True, eq=False)
class TakeResult:
    """One take's stored analysis.

    Attributes
    ----------
    path, sha256 : str
        The file (absolute path) and the sha256 of its bytes when it was analysed.
    settings : dict
        The complete settings used: ``{"curve": {...}, "analysis": {...}}``.
    n_frames : int
        Frames in the file.
    fps, frame_time : float
        Frame rate and frame time (seconds) of the file.
    keypose_frames : ndarray of int64
        File frame numbers of the key poses, most salient first.
    keypose_times : ndarray of float64
        Their times in seconds (frame number times frame time).
    keypose_saliency : ndarray of float64
        Their heights in the blurred diagram.
    errors : ndarray of float64
        The C_k curve indexed by k, NaN where not computed (``Selections.errors``).
    frames : ndarray of int64, shape (N,)
        File frame number of each analysed frame (``Analysis.frames``).
    diagram : SaliencyDiagram
        The per-frame raw and blurred diagram (``Analysis.diagram``); its ``keyposes()``
        are indices into ``frames``.
    method : str
        The method that ran (``Analysis.method``): ``"exact"``, ``"banded"`` or
        ``"segmented"``; the long-take methods' C_k may be approximate.
    warnings : tuple of str
        Warnings the analysis gave (e.g. a ``BVHWarning`` about the header's frame count).
    keyposes_version, written_at, seconds
        The library version that wrote the record, when (UTC), and the analysis time.
    """

    path: str
    sha256: str
    settings: dict
    n_frames: int
    fps: float
    frame_time: float
    keypose_frames: np.ndarray
    keypose_times: np.ndarray
    keypose_saliency: np.ndarray
    errors: np.ndarray
    frames: np.ndarray
    diagram: Any
    method: str = "exact"
    warnings: tuple[str, ...] = ()
    keyposes_version: str = ""
    written_at: _dt.datetime | None = None
    seconds: float = float("nan")

    def keyposes(self, n: int | None = None) -> np.ndarray:
        """File frame numbers of the ``n`` most salient key poses (all by default), most
        salient first, as ``Analysis.keyposes(n)`` returned them."""
        return self.keypose_frames if n is None else self.keypose_frames[:n]

    def __repr__(self) -> str:
        return (
            f"TakeResult({self.path!r}, n_frames={self.n_frames}, fps={self.fps:g}, "
            f"keyposes={self.keypose_frames[:5].tolist()}"
            f"{'...' if len(self.keypose_frames) > 5 else ''})"
        )


@dataclass(frozen=True)
class TakeError:
    """A take that failed: its path, the sha256 of its bytes (None if unreadable), the
    exception's type name and message."""

    path: str
    sha256: str | None
    error_type: str
    message: str
    settings: dict = field(default_factory=dict)
    written_at: _dt.datetime | None = None


class BatchResults(Mapping):
    """The contents of a batch store: a mapping path -> :class:`TakeResult`, plus ``errors``,
    a dict path -> :class:`TakeError` for the takes that failed."""

    def __init__(self, store: str, takes: dict[str, TakeResult], errors: dict[str, TakeError]):
        self.store = store
        self._takes = takes
        self.errors = errors

    def __getitem__(self, path) -> TakeResult:
        key = os.fspath(path)
        if key not in self._takes and os.path.abspath(key) in self._takes:
            key = os.path.abspath(key)
        return self._takes[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._takes)

    def __len__(self) -> int:
        return len(self._takes)

    def __repr__(self) -> str:
        return f"BatchResults({self.store!r}: {len(self)} takes, {len(self.errors)} errors)"


def _read_folder(folder: Path, schema):
    """All records of one store folder as one table (hidden temporary files ignored)."""
    _, pq = _import_pyarrow()
    files = sorted(p for p in folder.glob("take-*.parquet"))
    if not files:
        return schema.empty_table()
    import pyarrow as pa

    tables = []
    for p in files:
        try:
            tables.append(pq.read_table(p, schema=schema))
        except Exception as exc:
            raise ValueError(
                f"store: {p} is not a readable record ({exc}); rerun the batch to redo its take"
            ) from exc
    return pa.concat_tables(tables)


def _split_list(column) -> list[np.ndarray]:
    arr = column.combine_chunks()
    offsets = arr.offsets.to_numpy()
    flat = arr.flatten().to_numpy(zero_copy_only=False)
    return [flat[offsets[i] : offsets[i + 1]].copy() for i in range(len(arr))]


def load_batch(store) -> BatchResults:
    """Read a result store written by :func:`batch`.

    Parameters
    ----------
    store : path
        The store's folder.

    Returns
    -------
    BatchResults
        A mapping from each take's absolute path to its :class:`TakeResult` (key poses, C_k
        curve, diagram), with ``.errors``: path -> :class:`TakeError` for failed takes.

    Raises
    ------
    FileNotFoundError
        If ``store`` is not a batch store.
    ImportError
        If pyarrow is missing (``pip install "keyposes[dask]"``).

    Examples
    --------
    >>> results = keyposes.load_batch("cmu-store")  # doctest: +SKIP
    >>> results["/data/cmu/01_01.bvh"].keyposes(5)  # doctest: +SKIP
    array([ 412,  120,  873,  655,  990])
    """
    pa, _ = _import_pyarrow()
    from keyposes.diagram import SaliencyDiagram

    st = _Store.open(store, create=False, name="store")
    t = _read_folder(st.takes, _take_schema(pa))
    e = _read_folder(st.errors, _error_schema(pa))

    lists = {
        name: _split_list(t.column(name))
        for name in (
            "keypose_frame", "keypose_time", "keypose_saliency", "ck", "frame", "raw",
            "saliency", "ks",
        )
    }
    cols = {name: t.column(name).to_pylist() for name in (
        "path", "sha256", "settings", "n_frames", "fps", "frame_time", "sigma", "method",
        "warnings",
        "keyposes_version", "written_at", "seconds",
    )}
    takes: dict[str, TakeResult] = {}
    for i, path in enumerate(cols["path"]):
        diagram = SaliencyDiagram(
            lists["raw"][i], lists["saliency"][i], cols["sigma"][i], lists["ks"][i]
        )
        takes[path] = TakeResult(
            path=path,
            sha256=cols["sha256"][i],
            settings=json.loads(cols["settings"][i]),
            n_frames=cols["n_frames"][i],
            fps=cols["fps"][i],
            frame_time=cols["frame_time"][i],
            keypose_frames=lists["keypose_frame"][i],
            keypose_times=lists["keypose_time"][i],
            keypose_saliency=lists["keypose_saliency"][i],
            errors=lists["ck"][i],
            frames=lists["frame"][i],
            diagram=diagram,
            method=cols["method"][i],
            warnings=tuple(cols["warnings"][i] or ()),
            keyposes_version=cols["keyposes_version"][i],
            written_at=cols["written_at"][i],
            seconds=cols["seconds"][i],
        )
    errors: dict[str, TakeError] = {}
    for row in e.to_pylist():
        err = TakeError(
            path=row["path"],
            sha256=row["sha256"],
            error_type=row["error_type"],
            message=row["message"],
            settings=json.loads(row["settings"]),
            written_at=row["written_at"],
        )
        # A run killed between writing one kind of record and removing the other leaves both;
        # the later one is the take's latest attempt.
        done = takes.get(err.path)
        if done is not None and done.written_at is not None and err.written_at is not None:
            if done.written_at >= err.written_at:
                continue
            del takes[err.path]
        errors[err.path] = err
    return BatchResults(str(st.root), takes, errors)


# ---------------------------------------------------------------------------------------------
# command line


def add_batch_parser(subparsers):
    """Add the ``batch`` subcommand to the ``keyposes`` command's subparsers; returns it.

    Registering it is one call, ``add_batch_parser(sub)``; the parser's defaults
    ``run(args, console)`` (the convention of ``keyposes.cli``) and ``func(args)`` both run
    :func:`run_batch_cli`. Nothing here imports Dask.
    """
    import argparse  # the command line's machinery, kept out of `import keyposes`

    p = subparsers.add_parser(
        "batch",
        help="analyse many BVH takes on Dask into one resumable result store",
        description=textwrap.fill(
            "Analyse BVH takes (files, folders, glob patterns) on a Dask cluster and store "
            "each take's key poses, C_k curve and saliency diagram in a Parquet result store. "
            "A rerun skips takes already stored with the same content and settings and retries "
            "failed ones. Prints 'N done, N failed, N skipped'; the exit status is 0 when no "
            "take failed, 1 when some did, 2 when the run could not start. "
            'Needs: pip install "keyposes[dask]".',
            width=79,
        ),
        epilog=(
            "examples:\n"
            "  keyposes batch cmu/ --recursive --out cmu-store\n"
            "  keyposes batch 'takes/*.bvh.gz' --out store --workers 4 -m both\n"
            "  keyposes batch cmu/ -r --out cmu-store --scheduler tcp://10.0.0.5:8786\n"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("paths", nargs="+", metavar="PATH", help="BVH files, folders or glob patterns")
    p.add_argument("--out", required=True, metavar="STORE", help="result store folder")
    p.add_argument("-r", "--recursive", action="store_true", help="search folders recursively")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (default: start a local cluster); "
        "'sequential' runs in this process without Dask",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    p.add_argument(
        "-q", "--quiet", action="store_true",
        help="no progress bar and no per-failure lines on stderr",
    )
    # The analysis options and their argument types are the other commands' (one definition,
    # one set of checks); --step defaults to 1, the library's, not to an automatic step.
    from keyposes.cli import _add_curve_options, _int_at_least, _positive_float

    g = _add_curve_options(p, batch=True)
    g.add_argument(
        "--k-max", type=_int_at_least(2), dest="k_max", metavar="K",
        help="largest k computed (default: every k the method reaches)",
    )
    g.add_argument(
        "--sigma", type=_positive_float,
        help="Gaussian blur of the diagram, in analysed frames (default: 2)",
    )
    p.set_defaults(run=_run_from_cli, func=run_batch_cli)
    return p


_CLI_SETTINGS = (
    "joints", "rotation_joints", "mode", "error", "step", "k_max", "sigma", "method", "window",
    "threshold", "band", "uncertified",
)


def _run_from_cli(args, console=None) -> int:
    return run_batch_cli(args)


def run_batch_cli(args) -> int:
    """Run the ``batch`` subcommand from parsed arguments; returns the exit status.

    Prints the summary line ``N done, N failed, N skipped`` on stdout. Exit status: 0 when no
    take failed, 1 when some did, 2 when the run could not start (bad arguments, no BVH files
    found, Dask or pyarrow missing); the reason is printed on stderr.
    """
    settings = {}
    for name in _CLI_SETTINGS:
        value = getattr(args, name, None)
        if value is not None:
            settings[name] = value
    try:
        from keyposes.cli import UsageError, _check_locator_joints

        try:
            _check_locator_joints(settings.get("rotation_joints"), [settings.get("mode")])
        except UsageError as exc:
            raise ValueError(str(exc)) from None
        summary = batch(
            args.paths,
            args.out,
            recursive=args.recursive,
            scheduler=args.scheduler,
            workers=args.workers,
            quiet=args.quiet,
            **settings,
        )
    except (ImportError, TypeError, ValueError, OSError) as exc:
        print(f"keyposes: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(summary, flush=True)
    return summary.exit_status
