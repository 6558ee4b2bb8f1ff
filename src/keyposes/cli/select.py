"""``keyposes select FILE -k K ...``: the optimal keyframe sets for given k, with their errors."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from keyposes.cli.errors import InputError
from keyposes.cli.explain import cli_words
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_input,
    add_keys_choice,
    add_output_options,
    wrap,
)
from keyposes.cli.output import (
    check_outputs,
    emit,
    errors_curve,
    save_figures,
    settings_json,
    title,
    write_csv,
    write_json,
)
from keyposes.cli.run import band_of, compute, load, prepare, settings_from

EPILOG = """\
examples:
  keyposes select walk.bvh -k 8
  keyposes select walk.bvh --max-error 2%
  keyposes select walk.bvh -k 5 10 20 --fixed 120 --json sets.json --plot sets.png
"""


def add_parser(sub):
    p = sub.add_parser(
        "select",
        help="Salient Poses keyframe sets for given numbers of keyframes",
        description=wrap("The optimal Salient Poses keyframe set for each k given: the k frames "
        "(both ends included) minimising the largest interpolation error C_k."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    add_input(p)
    add_keys_choice(p, many=True)
    add_curve_options(p)
    add_output_options(p, figures=False)
    p.set_defaults(run=run)
    return p


def run(args, console):
    check_outputs(args, [args.file])
    anim = load(args.file, args.max_read, console)
    settings = settings_from(args)
    result, ks, tol = analyze_for_keys(args, anim, settings, console)
    out = [_selection(result, k) for k in ks]
    if tol is not None:
        out[0]["max_error"] = tol
    if args.plot:
        _draw(args, result, ks, console)
    if args.json:
        settings_out = settings_json(result)
        settings_out.pop("sigma", None)
        obj = {
            "file": str(args.file),
            "frame_time": result.frame_time,
            "settings": settings_out,
            "method": result.method_used(),
            "selections": out,
            "errors": errors_curve(result.result.selections),
        }
        write_json(args.json, obj, console)
    if args.csv:
        rows = [
            (s["k"], "" if s["error"] is None else repr(s["error"]), kf["frame"], kf["time"])
            for s in out
            for kf in s["keyframes"]
        ]
        write_csv(args.csv, ["k", "error", "frame", "time"], rows, console)
    lines = [_report_line(s) for s in out]
    if tol is not None:
        lines[0] = lines[0].replace("  frames:", f" <= {_tolerance_text(args.max_error, tol)}"
                                    "  frames:", 1)
    emit("\n".join(lines))
    return 0


def tolerance_in_units(given, anim, option):
    """A (value, is_percent) tolerance in the file's length unit."""
    value, percent = given
    if not percent:
        return float(value)
    size = anim.size()
    if not size > 0:
        raise InputError(f"{option} {value:g}%: the skeleton has no height (all its offsets "
                         "are zero); give the tolerance in file units")
    # A percentage past the float range in file units (1.7e308% of a skeleton over 100
    # units tall) is every error there is: the largest float, not an infinity the
    # library's checks then refuse.
    return min(value / 100.0 * size, sys.float_info.max)


def _tolerance_text(given, tol):
    value, percent = given
    if percent:
        return f"{tol:.4g} file units ({value:g}% of the skeleton's height)"
    return f"{tol:.4g} file units"


def analyze_for_keys(args, anim, settings, console):
    """The analysis for -k K... or --max-error: (run, the ks, the tolerance in file units or
    None). --max-error runs the DP for every k and takes the smallest k with C_k <= it."""
    curve = prepare(anim, settings, console)
    n = len(curve.frames)
    after = f" (after --step {settings.step})" if settings.step > 1 else ""
    if args.max_error is None:
        ks = sorted(set(args.k if isinstance(args.k, list) else [args.k]))
        if ks[-1] > n:
            raise InputError(f"k={ks[-1]} is more than the {n} analysed frames{after}")
        # The DP stops at the largest -k (the library's k_max); the diagram is cheap.
        return compute(args.file, anim, settings, curve, console, k_max=ks[-1]), ks, None
    tol = tolerance_in_units(args.max_error, anim, "--max-error")
    result = compute(args.file, anim, settings, curve, console)
    sel = result.result.selections
    try:
        k = sel.k_for(tol)
    except ValueError:
        ks = sel.ks
        best = int(ks[np.nanargmin(sel.errors[ks])])
        raise InputError(
            f"--max-error {_tolerance_text(args.max_error, tol)}: no number of keyframes "
            f"the {result.result.method} method computed here (k = {ks[0]}..{ks[-1]} of {n} "
            f"analysed frames{after}) has C_k that small; the smallest is C_{best} = "
            f"{sel.errors[best]:.4g}") from None
    return result, [k], tol


def chosen_keyframes(args, anim, settings, console):
    """(run, k, the file frame numbers select prints for it, tolerance or None): the keys
    ``keyposes reduce`` keeps, by the very code path of ``keyposes select``."""
    result, ks, tol = analyze_for_keys(args, anim, settings, console)
    chosen = _selection(result, ks[0])
    return result, ks[0], np.array([kf["frame"] for kf in chosen["keyframes"]]), tol


def _selection(result, k):
    """The k-set of one run as a JSON-ready dict; InputError when the method cannot give it."""
    sel = result.result.selections
    available = np.asarray(sel.ks, dtype=np.int64)
    if k not in available:
        raise InputError(f"k={k} is out of reach of the {result.result.method} method here: "
                         f"{_out_of_reach(result, available)}")
    try:
        idx = np.asarray(sel.keyframes(k), dtype=np.int64)
        err = float(sel.error(k))
    except ValueError as e:
        raise InputError(cli_words(e, k_option=True)) from e
    source = sel.source
    return {
        "k": k,
        "error": err if math.isfinite(err) else None,
        "status": result.result.status(k),
        "by": str(source[k]) if source is not None else str(result.result.method),
        "keyframes": [
            {"frame": int(f), "time": round(float(result.time_of(f)), 6)}
            for f in result.frames[idx]
        ],
    }


def _out_of_reach(result, available):
    span = f"k from {available.min()} to {available.max()}"
    settings = result.settings
    if result.result.method == "banded":
        return (f"it proves optimal sets for {span} with --band {band_of(settings)}; "
                "raise --band for fewer keyframes"
                + ("" if settings.uncertified else
                   ", or pass --uncertified for the band's unproven optimum"))
    if result.result.method == "segmented":
        return (f"{span} (its cuts between windows are keyframes); --method refined or auto "
                "gives every k")
    return span


def _report_line(s):
    err = "nan" if s["error"] is None else f"{s['error']:.4g}"
    flag = "" if s["status"] == "exact" else f" ({s['status']})"
    return (f"k={s['k']}  C_k={err}{flag}  frames: "
            + " ".join(str(kf["frame"]) for kf in s["keyframes"]))


def _draw(args, result, ks, console):
    from keyposes import plot

    with console.phase("drawing the pictures", expected=1.5):
        fig = plot.plot_selections(
            result.result,
            ks,
            frame_time=result.frame_time,
            first_frame=result.first_frame,
            title=title(result, sigma=False),
        )
    save_figures([(fig, Path(args.plot))], console)
