"""Argument checks shared by the public wrappers: one clear error per bad input."""

from __future__ import annotations

import numbers
import operator
import reprlib
import warnings
from collections.abc import Iterable

import numpy as np

from keyposes._defaults import WINDOW
from keyposes.exceptions import ParameterError

#: Rows of one sphere part may differ in norm by this much, relative to their mean norm,
#: before the part is refused (shared by :class:`~keyposes.Curve` and ``error_table``). Loose
#: enough for float32 data and accumulated rotation rounding, tight enough that the geodesic
#: error ``r * angle`` is well defined to about this relative accuracy.
SPHERE_RTOL = 1e-4


def as_float_array(x, name: str, ndim: int | None = None, *, shape_hint: str = "",
                   finite: bool = True) -> np.ndarray:
    """``x`` as a C-contiguous float64 array, finite (unless not ``finite``) and non-empty, of
    ``ndim`` dimensions (any when None).

    Integer and unsigned input is converted; bool, complex, object and string input is refused
    with a TypeError, everything else that is wrong with a ValueError naming ``name`` (a
    masked array with masked values too: its mask would otherwise be ignored).
    """
    hint = f" {shape_hint}" if shape_hint else ""
    if isinstance(x, np.ma.MaskedArray):
        if np.ma.getmaskarray(x).any():
            raise ValueError(f"{name} has masked values (a numpy masked array); masks are not "
                             f"ignored: fill them (x.filled(...)) or drop those rows first")
        x = x.data
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged sequences and the like
        raise ValueError(f"{name} must be an array{hint}; could not convert it: {exc}") from None
    if arr.dtype.kind not in "iuf":
        what = {"b": "bool", "c": "complex", "O": "object", "U": "string", "S": "bytes"}
        got = what.get(arr.dtype.kind, str(arr.dtype))
        raise TypeError(f"{name} must hold real numbers (float or integer dtype), got {got} "
                        f"dtype {arr.dtype}")
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array{hint}, got {arr.ndim}-D of shape "
                         f"{arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty (shape {arr.shape}); it needs at least one value")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if finite and not np.isfinite(arr).all():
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


def as_real(x, name: str) -> float:
    """``x`` (a real number: int, float or a NumPy scalar / 0-d array of one) as a float.

    Strings, bools, None and other objects raise a TypeError naming ``name``; range and
    finiteness are the caller's to check.
    """
    if isinstance(x, np.ndarray) and x.ndim == 0 and x.dtype.kind in "iuf":
        x = x[()]
    if isinstance(x, bool | np.bool_) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(x).__name__} {x!r}")
    return float(x)


def check_type(value, kind: type, name: str, what: str, *, part: str | None = None,
               hint: str = "") -> None:
    """TypeError naming ``name`` unless ``value`` is a ``kind`` (``what`` says what it is and
    where one comes from). A value whose attribute ``part`` is one (an Analysis holding
    Selections, a Reduction holding the rebuilt Animation) is told to pass that; ``hint``
    otherwise says what to do."""
    if isinstance(value, kind):
        return
    if part is not None and isinstance(getattr(value, part, None), kind):
        hint = f"pass its .{part}"
    extra = f"; {hint}" if hint else ""
    raise TypeError(f"{name} must be {what}, got {type(value).__name__}{extra}")


def check_tolerance(x, name: str = "max_error") -> float:
    """A finite, non-negative tolerance (an error bound) as a float."""
    value = as_real(x, name)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0 (an error bound), got {value!r}")
    return value


def check_k(k, n: int, name: str = "k", lo: int = 2) -> int:
    """An integer k with lo <= k <= n."""
    k = as_int(k, name)
    if not lo <= k <= n:
        raise ValueError(f"{name} must be between {lo} and the number of frames {n}, got {k}")
    return k


def check_frames(frames, n: int, name: str) -> np.ndarray:
    """Sorted unique int64 frame indices, each in 0..n-1; repeats are an error.

    Accepts a sequence or 1-D array of integers (floats only when integral), or a set of them
    (order does not matter: the result is sorted anyway).
    """
    if frames is None:
        frames = []
    elif isinstance(frames, set | frozenset):
        try:
            frames = sorted(frames)
        except TypeError:  # mixed types: the dtype check below names the problem
            frames = list(frames)
    refuse_bools(frames, name, "integer frame indices")
    try:
        arr = np.asarray(frames)
    except Exception:  # ragged sequences and the like
        raise TypeError(f"{name} must be a sequence of integer frame indices, got "
                        f"{reprlib.repr(frames)}") from None
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.dtype.kind not in "iuf":
        what = f"dtype {arr.dtype}" if arr.ndim else type(frames).__name__
        raise TypeError(f"{name} must be a sequence of integer frame indices, got {what}: "
                        f"{reprlib.repr(frames)}")
    if arr.ndim != 1:
        hint = f"; for one frame write [{frames!r}]" if arr.ndim == 0 else ""
        raise ValueError(f"{name} must be a flat sequence of frame indices, got shape "
                         f"{arr.shape}{hint}")
    if arr.dtype.kind == "f":
        frac = ~np.isfinite(arr) | (arr != np.round(arr))
        if frac.any():
            raise ValueError(f"{name} must be whole frame indices, got {arr[frac][0].item()!r}")
    # Range on the values as given: a cast of 1e20 or 2**63 to int64 would wrap around.
    bad = (arr < 0) | (arr > n - 1)
    if bad.any():
        raise ValueError(f"{name} must lie in 0..{n - 1} (the frames of the take), got "
                         f"{arr[bad][0].item()!r}")
    uniq, counts = np.unique(arr.astype(np.int64), return_counts=True)
    if (counts > 1).any():
        raise ValueError(f"{name} must not repeat a frame; frame {uniq[counts > 1][0]} is given "
                         f"{counts.max()} times")
    return uniq


def check_pins(k_max, fixed, n: int) -> tuple[int, np.ndarray, np.ndarray]:
    """(k_max, pins, anchors) of an all-k DP over n frames with pinned frames ``fixed``.

    ``k_max`` None means n; ``pins`` are the sorted unique pinned frames and ``anchors`` the
    pins with both ends, the bounds of the DP's segments. Several segments need at least one
    keyframe per anchor, so a smaller k_max is a ValueError.
    """
    k_max = n if k_max is None else check_k(k_max, n, "k_max")
    pins = check_frames(fixed, n, "fixed")
    anchors = np.union1d(pins, [0, n - 1])
    if anchors.size > 2 and k_max < anchors.size:
        raise ParameterError(f"{{k_max}} is less than the {anchors.size} keyframes the pins "
                             "and both ends need", kind="pins", k_max=k_max)
    return k_max, pins, anchors


def refuse_bools(values, name: str, what: str) -> None:
    """A bool in a list is refused: numpy turns [True, 454] into [1, 454] (frame 1)."""
    bools = [v for v in values if isinstance(v, bool | np.bool_)] \
        if isinstance(values, list | tuple) else []
    if bools:
        raise TypeError(f"{name} must be {what}, got a bool ({bools[0]!r}) among them: "
                        f"{reprlib.repr(values)}")


def check_keyframes(keyframes, n: int, name: str = "keyframes", *, first: int = 0) -> np.ndarray:
    """Keyframes as int64 row indices: at least 2, whole numbers, strictly increasing, each a
    frame of the take (numbered ``first .. first + n - 1``); returned as ``frame - first``.

    Unlike :func:`check_frames` nothing is sorted for the caller: keys out of order or
    repeated are an error that names the first offending pair.
    """
    refuse_bools(keyframes, name, "integer frame numbers")
    try:
        arr = np.asarray(keyframes)
    except Exception:  # ragged sequences and the like
        raise TypeError(f"{name} must be a sequence of integer frame numbers, got "
                        f"{reprlib.repr(keyframes)}") from None
    if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
        raise TypeError(f"{name} must be a sequence of integer frame numbers, got dtype "
                        f"{arr.dtype}: {reprlib.repr(keyframes)}")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a flat sequence of frame numbers, got shape "
                         f"{arr.shape}")
    if arr.size < 2:
        raise ValueError(f"{name} needs at least 2 frames (the first and last key), got "
                         f"{arr.size}")
    if arr.dtype.kind == "f":
        frac = ~np.isfinite(arr) | (arr != np.round(arr))
        if frac.any():
            raise ValueError(f"{name} must be whole frame numbers, got {arr[frac][0].item()!r}")
    bad = (arr < first) | (arr > first + n - 1)
    if bad.any():
        raise ValueError(f"{name} must be frames of the take, {first}..{first + n - 1}; got "
                         f"{arr[bad][0].item()!r}")
    arr = arr.astype(np.int64) - first
    step = np.diff(arr)
    if (step <= 0).any():
        i = int(np.argmax(step <= 0))
        what = "repeated" if step[i] == 0 else "out of order"
        raise ValueError(f"{name} must be strictly increasing; {what} at positions {i} and "
                         f"{i + 1}: {arr[i] + first}, {arr[i + 1] + first}")
    return arr


def sphere_part(u: np.ndarray, name: str) -> tuple[np.ndarray, float, int]:
    """Unit rows of a sphere part and its radius ``r * 2**e``, without overflow or underflow.

    ``u`` is a finite float64 (N, 3) array. Norms are taken after scaling ``u`` by a power of
    two so its largest component is in [0.5, 1): exact, and neither the squares of 1e200 nor
    those of 1e-200 leave the float range. Returns ``(P, r, e)`` with ``P`` the rows divided
    by their norms, ``r`` in [0.5, 1.8) the mean scaled norm and ``e`` the exponent. Raises a
    ValueError naming ``name`` for a zero row or a norm that varies by more than
    :data:`SPHERE_RTOL` (relative to the mean).
    """
    big = np.abs(u).max(axis=1)
    zero = np.flatnonzero(big == 0.0)
    if zero.size:
        raise ValueError(f"{name} must have rows of one constant norm r > 0 (a sphere part), "
                         f"got a zero row (radius 0) at frame {int(zero[0])}")
    e = int(np.frexp(big.max())[1])
    us = np.ldexp(u, -e)
    norms = np.sqrt(np.einsum("ij,ij->i", us, us))
    r = float(norms.mean())
    spread = float(norms.max() - norms.min()) / r
    if spread > SPHERE_RTOL:
        with np.errstate(over="ignore", under="ignore"):
            lo, hi = (float(np.ldexp(v, e)) for v in (norms.min(), norms.max()))
        raise ValueError(f"{name} must have rows of one constant norm r > 0 (a sphere part), "
                         f"got norms from {lo:.6g} to {hi:.6g}, a relative variation of "
                         f"{spread:.2g} > {SPHERE_RTOL:g}; pass such data as a position part "
                         "instead")
    return us / norms[:, None], r, e


def check_frame_numbers(frames, n: int, name: str = "frames") -> np.ndarray:
    """``frames`` as an int64 array of shape (n,): one whole file frame number per row.

    Integer dtypes, and floats whose values are all whole numbers (0.0, 1.0, ...), are
    accepted; fractions and NaN are refused rather than truncated (ValueError), bool and other
    dtypes too (TypeError), naming ``name``; so are negative numbers and numbers that do not
    increase from row to row (ValueError). Used by :class:`~keyposes.Curve` and for Curve-like
    objects in :func:`~keyposes.analyze`.
    """
    arr = np.asarray(frames)
    if arr.shape != (n,):
        raise ValueError(f"{name} must be {n} frame numbers, got shape {arr.shape}")
    limit = float(np.iinfo(np.int64).max)
    if arr.dtype.kind == "f":
        if n and not (np.isfinite(arr).all() and (arr == np.round(arr)).all()
                      and np.abs(arr).max() < limit):
            bad = arr[~(np.isfinite(arr) & (arr == np.round(arr)))]
            shown = bad[0] if bad.size else arr[np.argmax(np.abs(arr))]
            raise ValueError(f"{name} must be whole frame numbers, got {shown}")
    elif arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must be whole frame numbers, got dtype {arr.dtype}")
    elif arr.dtype.kind == "u" and n and arr.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name} must be frame numbers that fit in int64, got {arr.max()}")
    out = arr.astype(np.int64)
    if n and out.min() < 0:
        raise ValueError(f"{name} must be the file's frame numbers, 0 or more, got "
                         f"{out.min()}")
    back = np.flatnonzero(np.diff(out) <= 0)
    if back.size:  # results would name frames out of time order, or one frame twice
        i = int(back[0])
        raise ValueError(f"{name} must be frame numbers that increase from row to row (the rows "
                         f"in time order), got {out[i]} then {out[i + 1]} at rows {i} and {i + 1}")
    return out


def check_int(value, name: str, low: int | None = None) -> int:
    """``value`` as an int (TypeError for non-integers, bools included), >= ``low`` if given
    (ValueError otherwise)."""
    value = as_int(value, name)
    if low is not None and value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value}")
    return value


def check_real(value, name: str, *, low: float = 0.0, strict: bool = False) -> float:
    """``value`` as a finite float >= ``low`` (> ``low`` when ``strict``).

    TypeError for anything that is not a real number (strings, None, bools); ValueError for
    NaN, inf or a value out of range.
    """
    value = as_real(value, name)
    ok = value > low if strict else value >= low
    if not (np.isfinite(value) and ok):
        raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} {low:g}, "
                         f"got {value}")
    return value


def check_bool(value, name: str) -> bool:
    """``value`` as a bool; anything but True/False (numpy bools included) is a TypeError."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_choice(value, name: str, choices) -> str:
    """One of ``choices`` (strings); a ValueError listing them otherwise."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {tuple(choices)}, got {value!r}")
    return value


def check_sigma(sigma) -> float:
    """The diagram's blur: a finite number of frames >= 0."""
    return check_real(sigma, "sigma")


def check_window(window) -> int:
    """The segmented variant's window: an integer number of frames >= 3."""
    return _frames_at_least(window, "window", 3, "", f"; windows of {WINDOW} frames (the "
                            "default) suit motion capture")


def check_threshold(threshold) -> float:
    """The segmented variant's cut threshold: a number in (0, 1]."""
    threshold = as_real(threshold, "threshold")
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1] (a fraction of the highest spike in "
                         f"the window's later half), got {threshold}")
    return threshold


def check_band(band) -> int:
    """The banded DP's longest interval: an integer number of frames >= 2."""
    return _frames_at_least(band, "band", 2, " (the longest interval computed)", "")


def _frames_at_least(value, name: str, low: int, what: str, hint: str) -> int:
    value = as_int(value, name)
    if value < low:
        raise ValueError(f"{name} must be at least {low} frames{what}, got {value}{hint}")
    return value


def check_progress(progress):
    """A progress hook: a callable(done, total) or None."""
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be a callable(done, total) or None, got "
                        f"{type(progress).__name__}")
    return progress


def check_k_range(k_range, computed: np.ndarray) -> np.ndarray:
    """The k values of ``k_range`` (sorted, unique int64), each one of ``computed``.

    A ``range`` is checked arithmetically (``range(2, 10**12)`` costs O(len(computed)), not a
    list of every k); other iterables are read element by element. TypeError for a
    non-iterable or a non-integer k; ValueError for an empty range or a k not computed.
    """
    if isinstance(k_range, str | bytes) or not isinstance(k_range, Iterable):
        raise TypeError(f"k_range must be an iterable of ints (e.g. range(2, 20) or "
                        f"[{k_range!r}]), got {type(k_range).__name__} {k_range!r}")
    if isinstance(k_range, range):
        ks = _range_inside(k_range if k_range.step > 0 else k_range[::-1], computed)
    else:
        ks = np.unique(np.asarray([as_int(k, "k_range") for k in k_range], dtype=np.int64))
    if ks.size == 0:
        raise ValueError("k_range is empty; give at least one k")
    missing = np.setdiff1d(ks, computed)
    if missing.size:
        raise ValueError(f"k_range holds k={missing[0]}, which was not computed (computed:"
                         f" {computed[0]}..{computed[-1]})")
    return ks


def check_computed_ks(ks, computed: np.ndarray, name: str = "ks") -> np.ndarray:
    """The k values ``ks`` as a 1-D int64 array (order and repeats kept; a range may come
    back ascending), each one of the sorted ``computed``.

    TypeError for a non-iterable or a non-integer k, ValueError for a k without a result
    (a kernel indexing by it would read outside its arrays).
    """
    if isinstance(ks, str | bytes) or not isinstance(ks, Iterable | np.ndarray):
        raise TypeError(f"{name} must be an iterable of ints (e.g. range(2, 20) or [5]), got "
                        f"{type(ks).__name__} {ks!r}")
    if isinstance(ks, range):  # checked by its ends: range(2, 10**12) lists nothing
        ks = _range_inside(ks if ks.step > 0 else ks[::-1], computed)
    arr = np.asarray(ks) if isinstance(ks, np.ndarray) else None
    if arr is None or arr.dtype.kind not in "iu":
        if arr is not None and arr.ndim != 1:
            raise ValueError(f"{name} must be a flat sequence of k values, got shape "
                             f"{arr.shape}")
        arr = np.asarray([as_int(k, name) for k in ks], dtype=np.int64)
    elif arr.ndim != 1:
        raise ValueError(f"{name} must be a flat sequence of k values, got shape {arr.shape}")
    arr = arr.astype(np.int64, copy=False)
    pos = np.minimum(np.searchsorted(computed, arr), max(computed.size - 1, 0))
    bad = np.flatnonzero(computed[pos] != arr) if computed.size else np.arange(arr.size)
    if bad.size:
        span = f"computed: {computed[0]}..{computed[-1]}" if computed.size else "none computed"
        raise ValueError(f"{name} holds k={arr[bad[0]]}, which has no result ({span})")
    return arr


def _range_inside(r: range, computed: np.ndarray) -> np.ndarray:
    """The values of an ascending range, as an array, if all lie within computed's span;
    otherwise its first value outside (alone, so that the caller names it)."""
    if len(r) == 0 or computed.size == 0:
        return np.asarray(r[:1], dtype=np.int64)
    lo, hi = int(computed[0]), int(computed[-1])
    if r[0] < lo:
        return np.asarray([r[0]], dtype=np.int64)
    if r[-1] > hi:  # the first value above hi: inside values come first in the error
        inside = r[: -(-(hi + 1 - r.start) // r.step)]
        first_out = r[len(inside)]
        vals = np.asarray(inside, dtype=np.int64)
        bad = np.setdiff1d(vals, computed)
        return np.asarray([bad[0] if bad.size else first_out], dtype=np.int64)
    return np.asarray(r, dtype=np.int64)


def as_positions(x, name: str = "positions", guess: bool = True) -> np.ndarray:
    """A position part (N, D) as float64: a 1-D signal (N,) is one column (N, 1).

    ``guess``: warn (UserWarning) when it looks transposed, D > 10 N as a (3, 300) array.
    """
    arr = as_float_array(x, name, shape_hint="of shape (N, D)")
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array of shape (N, D) (or 1-D of shape (N,)), "
                         f"got {arr.ndim}-D of shape {arr.shape}")
    n, d = arr.shape
    if guess and d > 10 * n:
        warnings.warn(f"{name} has {n} rows and {d} columns: rows are frames, so this is a "
                      f"take of {n} frames; if the frames are the columns, pass {name}.T",
                      UserWarning, stacklevel=4)
    return arr
