"""Argument checks of the skeleton error and the batch entry (beside ``_validation``, which
holds the rest): quaternions, skeletons and stacks of windows, each error naming the window,
frame or joint at fault."""

from __future__ import annotations

import numpy as np

from keyposes._validation import as_float_array, as_int


def as_real_array(x, name: str, *, shape_hint: str = "") -> np.ndarray:
    """``x`` (anything ``np.asarray`` takes: lists, arrays, objects with ``__array__`` such as
    torch tensors) as :func:`~keyposes._validation.as_float_array` gives it, NaN and inf left
    for the caller (the batch entry reports them per window)."""
    return as_float_array(x, name, shape_hint=shape_hint, finite=False)


def check_parents(parents, n_joints: int, names=None) -> np.ndarray:
    """``parents`` as int64 (J,): joint 0 the root (-1), every other joint's parent an earlier
    joint, so that the joints form one tree listed parents first (as BVH files list them).
    The error names the first joint at fault (by name when ``names`` are given)."""
    arr = np.asarray(parents)
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and arr.size and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"parents must be integer joint indices, got dtype {arr.dtype}")
    arr = arr.astype(np.int64).reshape(-1) if arr.ndim <= 1 else arr
    if arr.ndim != 1 or arr.shape[0] != n_joints:
        raise ValueError(f"parents must hold one parent index per joint ({n_joints}), got "
                         f"shape {np.shape(parents)}")

    def joint(b: int) -> str:
        return f"joint {b}" + (f" ({names[b]!r})" if names is not None else "")

    if arr[0] != -1:
        raise ValueError(f"parents must form a tree rooted at joint 0 (parents[0] = -1), got "
                         f"parents[0] = {arr[0]}")
    for b in range(1, n_joints):
        p = int(arr[b])
        if p == -1:
            raise ValueError(f"parents must form one tree: {joint(b)} is a second root "
                             f"(parent -1); only joint 0 may be the root")
        if not 0 <= p < b:
            why = ("its own parent" if p == b else "a later joint" if b < p < n_joints
                   else "not a joint")
            raise ValueError(f"parents must form a tree listed parents first: {joint(b)}'s "
                             f"parent is {p}, {why} (every joint's parent must be an earlier "
                             f"joint, 0..{b - 1})")
    return arr


def unit_quaternions(q: np.ndarray, name: str, window: int | None = None, names=None,
                     scalar_first: bool = False) -> np.ndarray:
    """Quaternions (..., T, J, 4) scaled to unit length (scalar-last after the reorder); a
    ValueError naming the window, frame and joint of the first of zero length."""
    if scalar_first:
        q = q[..., [1, 2, 3, 0]]
    norm = np.sqrt(np.einsum("...i,...i->...", q, q))
    if not (norm > 0).all():
        where = tuple(int(v) for v in np.argwhere(~(norm > 0))[0])
        *lead, f, b = where
        if lead:
            window = lead[0]
        joint = f"joint {b}" + (f" ({names[b]!r})" if names is not None else "")
        at = f"window {window}, " if window is not None else ""
        raise ValueError(f"{name} must be quaternions of non-zero length; {at}frame {f}, "
                         f"{joint} has length 0")
    return np.ascontiguousarray(q / norm[..., None])


def check_offsets(offsets, n_joints: int) -> np.ndarray:
    """Joint offsets (J, 3), finite, float64."""
    arr = as_real_array(offsets, "offsets", shape_hint="of shape (J, 3)")
    if arr.shape != (n_joints, 3):
        raise ValueError(f"offsets must have shape (J, 3) = ({n_joints}, 3), one offset per "
                         f"joint, got {arr.shape}")
    if not np.isfinite(arr).all():
        b = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"offsets must be finite; joint {b}'s offset is {arr[b].tolist()}")
    return arr


def check_ks(ks, top: int, name: str = "ks") -> np.ndarray:
    """Numbers of keyframes asked for (int64, sorted, unique), each in 2..top (the largest
    k computed)."""
    if ks is None:
        return np.zeros(0, dtype=np.int64)
    if isinstance(ks, int | np.integer):
        ks = [ks]
    out = sorted({as_int(k, name) for k in ks})
    for k in out:
        if not 2 <= k <= top:
            raise ValueError(f"{name} must hold numbers of keyframes between 2 and the "
                             f"largest k computed, {top} (k_max, or the longest window), "
                             f"got {k}")
    return np.asarray(out, dtype=np.int64)
