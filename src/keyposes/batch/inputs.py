"""The takes of a run: paths, folders and glob patterns expanded; keys and content hashes."""

from __future__ import annotations

import glob
import hashlib
import os
from pathlib import Path

_BVH_SUFFIXES = (".bvh", ".bvh.gz")


def _is_bvh(name: str) -> bool:
    return name.lower().endswith(_BVH_SUFFIXES)


def _folder_takes(folder: Path, recursive: bool) -> list[Path]:
    found = folder.rglob("*") if recursive else folder.glob("*")
    return [p for p in found if _is_bvh(p.name) and p.is_file()]


def expand(paths, recursive: bool) -> tuple[list[str], list[str]]:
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


def take_key(path: str) -> str:
    return hashlib.sha256(path.encode("utf-8", "surrogateescape")).hexdigest()[:32]


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
