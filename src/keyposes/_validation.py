"""Argument checks shared by the public wrappers: one clear error per bad input."""

from __future__ import annotations

import operator

import numpy as np


def as_float_array(x, name: str, ndim: int | None = None, *, shape_hint: str = "") -> np.ndarray:
    """``x`` as a C-contiguous float64 array, finite and non-empty, of ``ndim`` dimensions
    (any when None).

    Integer and unsigned input is converted; bool, complex, object and string input is refused
    with a TypeError, everything else that is wrong with a ValueError naming ``name``.
    """
    hint = f" {shape_hint}" if shape_hint else ""
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged sequences and the like
        raise ValueError(f"{name} must be an array{hint}; could not convert it: {exc}") from None
    if arr.dtype.kind not in "iuf":
        what = {"b": "bool", "c": "complex", "O": "object", "U": "string", "S": "bytes"}
        got = what.get(arr.dtype.kind, str(arr.dtype))
        raise TypeError(
            f"{name} must hold real numbers (float or integer dtype), got {got} dtype {arr.dtype}"
        )
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array{hint}, got {arr.ndim}-D of shape "
                         f"{arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape}); it needs at least one value")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name} must be finite; found {arr[tuple(bad)]} at index "
                         f"{tuple(int(b) for b in bad)}")
    return arr


def as_int(x, name: str) -> int:
    """``x`` as a Python int; bools, floats and other non-integers raise a TypeError."""
    if not isinstance(x, bool | np.bool_):
        try:
            return operator.index(x)
        except TypeError:
            pass
    raise TypeError(f"{name} must be an integer, got {type(x).__name__} {x!r}")


def check_k(k, n: int, name: str = "k", lo: int = 2) -> int:
    """An integer k with lo <= k <= n."""
    k = as_int(k, name)
    if not lo <= k <= n:
        raise ValueError(f"{name} must be between {lo} and the number of frames {n}, got {k}")
    return k


def check_frames(frames, n: int, name: str) -> np.ndarray:
    """Sorted unique int64 frame indices, each in 0..n-1; repeats are an error."""
    arr = np.asarray(frames if frames is not None else [])
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"{name} must be integer frame indices, got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a flat sequence of frame indices, got shape "
                         f"{arr.shape}")
    arr = arr.astype(np.int64)
    out = arr[(arr < 0) | (arr >= n)]
    if out.size:
        raise ValueError(f"{name} must lie in 0..{n - 1} (the frames of the take), got {out[0]}")
    uniq, counts = np.unique(arr, return_counts=True)
    if (counts > 1).any():
        raise ValueError(f"{name} must not repeat a frame; frame {uniq[counts > 1][0]} is given "
                         f"{counts.max()} times")
    return uniq
