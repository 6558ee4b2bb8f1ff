"""Reading a store back: :func:`load_batch` and the public result types."""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from keyposes.batch.store import Store, error_schema, import_pyarrow, take_schema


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
    _, pq = import_pyarrow()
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
    pa, _ = import_pyarrow()
    from keyposes.diagram import SaliencyDiagram

    st = Store.open(store, create=False, name="store")
    t = _read_folder(st.takes, take_schema(pa))
    e = _read_folder(st.errors, error_schema(pa))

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
