"""A batch run's settings: the user's values over the library defaults, checked once."""

from __future__ import annotations

import inspect
import json
import sys
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

# Parameters of curve_from_animation / analyze that a batch run cannot take as settings: the
# input itself, which the batch supplies per take, and analyze's progress hook (a batch run
# has its own progress bar over takes).
_INPUT_PARAMS = frozenset(
    {"anim", "animation", "positions", "positions_or_curve", "curve", "spheres"}
)
_NOT_SETTINGS = frozenset({"progress"})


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


def complete_settings(user: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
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


def check_settings(settings: Mapping[str, Mapping[str, Any]]) -> None:
    """Refuse malformed settings once, before any take runs, with the library's own checks.

    The settings that do not depend on the take are checked by a dry run of
    ``curve_from_animation`` and ``analyze`` on a tiny synthetic take, so the checks (and
    their messages) are exactly the analysis'. The rest is checked by the validators the
    analysis calls, with no upper limit: ``k_max``, ``fixed``, ``k_range``, ``start``,
    ``stop`` and ``step`` are whole numbers of the right sign. What only a take can tell
    (joint names, frames past its end, a k larger than it, one weight per part) is checked
    per take: such a take becomes an error record.
    """
    from keyposes._validation import as_int, check_frames, check_int, check_k
    from keyposes.analysis import analyze
    from keyposes.curve import curve_from_animation
    from keyposes.io.bvh import parse_bvh

    c, a = settings["curve"], settings["analysis"]
    for name, low in (("start", 0), ("stop", 1), ("step", 1)):
        if c.get(name) is not None:
            check_int(c[name], name, low)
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
                f"the settings {dump_settings({'analysis': free})} fail on a test take "
                f"({type(exc).__name__}: {exc})"
            ) from exc


def dump_settings(settings: Mapping[str, Any]) -> str:
    return json.dumps(settings, sort_keys=True, separators=(",", ":"), allow_nan=False)
