"""The result store: its folder layout, Parquet schemas, the run's lock and atomic records.

The layout and schema are documented in ``docs/batch.md``."""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from keyposes._files import replace_atomically
from keyposes.batch.inputs import take_key
from keyposes.exceptions import StoreBusyError

STORE_FORMAT = "keyposes-batch"
STORE_VERSION = 1
_MARKER = "keyposes-store.json"
# Held (flock) by the run writing the store: a second run would redo the same takes and
# delete the first run's temporary files as leftovers.
_LOCK = ".keyposes-store.lock"
_TAKES = "takes"
_ERRORS = "errors"
DASK_HINT = (
    'keyposes batch runs need Dask and pyarrow; install them with: pip install "keyposes[dask]"'
)


def import_pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise ImportError(f"{DASK_HINT} (pyarrow is missing: {exc})") from exc
    return pa, pq


def _now() -> _dt.datetime:
    return _dt.datetime.now(_dt.UTC)


def _list_array(pa, values: np.ndarray, type_):
    flat = pa.array(np.ascontiguousarray(values), type=type_)
    return pa.ListArray.from_arrays(pa.array([0, len(flat)], type=pa.int32()), flat)


def take_schema(pa):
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


def error_schema(pa):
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


def write_atomic(table, dest: Path) -> None:
    """Write ``table`` to ``dest`` so that ``dest`` is either absent, the old file or complete.

    The data goes to a hidden temporary file in the same folder (readers of the store and
    pyarrow datasets skip names starting with '.'), is flushed to disk, then renamed over
    ``dest`` in one step.
    """
    _, pq = import_pyarrow()
    replace_atomically(dest, lambda fh: pq.write_table(table, fh), binary=True, fsync=True)
    _fsync_dir(dest.parent)


class Store:
    """The folder of a result store (layout in docs/batch.md)."""

    def __init__(self, root: Path):
        self.root = root
        self.takes = root / _TAKES
        self.errors = root / _ERRORS

    @classmethod
    def open(cls, out, *, create: bool, name: str = "out") -> Store:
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
                    f"{name} must be a keyposes batch store (a folder with {_MARKER}), got "
                    f"{str(root)!r}, which is not a keyposes batch store; create one with "
                    f"keyposes.batch(paths, out={str(root)!r})"
                )
            if root.exists() and any(root.iterdir()):
                raise ValueError(
                    f"{name} must be a new or empty folder, or a keyposes batch store; got "
                    f"{str(root)!r}, a folder with other files in it and not a keyposes batch "
                    "store"
                )
        else:
            try:
                info = json.loads(marker.read_text(encoding="utf-8"))
            except (ValueError, UnicodeDecodeError) as e:  # JSONDecodeError is a ValueError
                raise ValueError(f"{name} must be a keyposes batch store, but its {marker} is "
                                 f"not readable JSON ({e}); restore the file, or run the "
                                 "batch into a new folder") from None
            if not isinstance(info, dict):
                info = {"format": None, "version": None}
            if info.get("format") != STORE_FORMAT or info.get("version", 0) > STORE_VERSION:
                raise ValueError(
                    f"store: {root} has format {info.get('format')!r} version "
                    f"{info.get('version')!r}; this keyposes reads {STORE_FORMAT!r} up to "
                    f"version {STORE_VERSION}"
                )
        store = cls(root)
        if not create:
            lost = [f.name for f in (store.takes, store.errors) if not f.is_dir()]
            if lost:
                raise FileNotFoundError(
                    f"{name} must be a whole keyposes batch store, but {root} has no "
                    f"{' and no '.join(f + '/' for f in lost)} folder (a store holds takes/ "
                    "and errors/); rerun the batch into it to redo its takes")
        if create:
            store.takes.mkdir(parents=True, exist_ok=True)
            store.errors.mkdir(parents=True, exist_ok=True)
            if not marker.is_file():
                info = {"format": STORE_FORMAT, "version": STORE_VERSION}
                tmp = root / f".{_MARKER}.{os.getpid()}.tmp"
                tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
                os.replace(tmp, marker)
        return store

    @staticmethod
    def holds_store(folder) -> bool:
        """Whether ``folder`` is a batch store (it has the store's description file)."""
        return (Path(os.fspath(folder)) / _MARKER).is_file()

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
        import_pyarrow()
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
        _, pq = import_pyarrow()
        dest = self.take_file(key)
        if not dest.is_file():
            return False
        try:
            row = pq.read_table(dest, columns=["path", "sha256", "settings"]).to_pylist()[0]
        except Exception:  # an unreadable record is redone (and overwritten)
            return False
        return row == {"path": path, "sha256": digest, "settings": settings_json}

    def write_take(self, path: str, digest: str, settings_json: str, out: Mapping) -> None:
        pa, _ = import_pyarrow()
        from keyposes._version import __version__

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
        schema = take_schema(pa)
        table = pa.Table.from_arrays([columns[f.name] for f in schema], schema=schema)
        key = take_key(path)
        write_atomic(table, self.take_file(key))
        with contextlib.suppress(FileNotFoundError):
            self.error_file(key).unlink()

    def write_error(self, path: str, digest, settings_json: str, error_type, message) -> None:
        pa, _ = import_pyarrow()
        from keyposes._version import __version__

        schema = error_schema(pa)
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
        key = take_key(path)
        write_atomic(table, self.error_file(key))
        # The path's old result (if any) described other content or settings: drop it, so each
        # path has one record, its latest attempt.
        with contextlib.suppress(FileNotFoundError):
            self.take_file(key).unlink()

    def drop_error(self, key: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.error_file(key).unlink()
