"""Output paths checked before any work; JSON, CSV, tables and pictures written."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np

from keyposes._files import replace_atomically
from keyposes.cli.errors import InputError, UsageError, one_line

PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def picture_paths(args):
    """(panel name or None, path) of every picture the command writes: the --plot file, or
    with --separate one file per panel, named PLOT's stem + '-panel' + its suffix."""
    path = getattr(args, "plot", None)
    if path is None:
        return []
    if not getattr(args, "separate", False):
        return [(None, Path(path))]
    p = Path(path)
    return [(name, p.with_name(f"{p.stem}-{name}{p.suffix}")) for name in args.panels]


def _same_file(a, b):
    """True when paths ``a`` and ``b`` name one file (links and spellings included)."""
    ra, rb = Path(a).expanduser().resolve(), Path(b).expanduser().resolve()
    if ra == rb:
        return True
    try:
        return ra.exists() and rb.exists() and os.path.samefile(ra, rb)
    except OSError:
        return False


def check_outputs(args, inputs):
    """Usage checks on output paths, before any work: suffixes, no output that is an input
    file, no two outputs on one file."""
    plot = getattr(args, "plot", None)
    if plot is not None and Path(plot).suffix.lower() not in PLOT_SUFFIXES:
        raise UsageError(
            f"--plot must be a .png, .svg or .pdf file name (the extension picks "
            f"the format), got {str(plot)!r}"
        )
    if getattr(args, "panels", None):
        args.panels = list(dict.fromkeys(args.panels))  # a panel named twice is drawn once
    outs = []  # (what the user gave, path)
    for name, path in picture_paths(args):
        given = f"--plot {plot}" if name is None else f"--separate picture {path} (from --plot)"
        outs.append((given, path))
    for opt in ("json", "csv", "out", "keys"):
        path = getattr(args, opt, None)
        if path is not None:
            outs.append((f"--{opt} {path}", Path(path)))
    for i, (given, path) in enumerate(outs):
        if str(path) == "-":  # the Unix 'stdout' would otherwise be a file named '-'
            raise UsageError(f"{given}: outputs are files ('-' is not standard output here); "
                             "give a file name, or /dev/stdout")
        if Path(path).expanduser().is_dir():
            raise UsageError(f"{given} is a folder; give a file name")
        for inp in inputs:
            if _same_file(path, inp):
                raise UsageError(f"{given} is the input file; refusing to overwrite it")
        for other_given, other in outs[:i]:
            if _same_file(path, other):
                raise UsageError(
                    f"{given} and {other_given} name the same file; give different names"
                )
    if plot is None:
        for opt, given in (("--separate", getattr(args, "separate", False)),
                           ("--trail-joint", getattr(args, "trail_joint", None))):
            if given:
                raise UsageError(f"{opt} is about the picture; give --plot PATH too")
    else:
        _require_matplotlib()


def has_matplotlib() -> bool:
    """Whether matplotlib is installed: looked up, not imported (a fifth of a second; the
    drawing imports it)."""
    import importlib.util

    try:
        return importlib.util.find_spec("matplotlib") is not None
    except (ImportError, ValueError):
        return False


def _require_matplotlib():
    if not has_matplotlib():
        raise InputError(
            'pictures need matplotlib: pip install "keyposes[plot]" (or drop --plot)'
        )


def write_failed(path, e):
    return InputError(f"cannot write {path}: {e.strerror or one_line(e)}")


def write_atomically(path, write, *, binary=False):
    """Write a file through ``write(f)`` so that ``path`` is either complete or untouched.

    The data goes to a hidden temporary file in the same folder, which is renamed over
    ``path`` once written; on any failure the temporary file is removed and ``path`` keeps
    what it held. A destination that exists and is not a regular file (a device such as
    /dev/stdout, a pipe) is written directly. The folder is created. Raises
    :class:`InputError` for an ``OSError`` (disk full, no permission, ...).
    """
    p = Path(path).expanduser()
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        replace_atomically(p, write, binary=binary)
    except OSError as e:
        raise write_failed(path, e) from e


def json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj


def csv_number(value):
    """A float for CSV: its repr, or empty when it is not finite."""
    return repr(float(value)) if math.isfinite(value) else ""


def _finite_or_none(values):
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(values, float)]


def errors_curve(sel):
    ks = np.asarray(sel.ks, dtype=np.int64)
    errs = np.asarray(sel.errors, dtype=float)
    return {"k": [int(k) for k in ks], "error": _finite_or_none(errs[ks])}


def settings_json(run):
    s = dataclasses.asdict(run.settings)
    s["frames"] = [int(run.frames[0]), int(run.frames[-1])]
    s["fixed"] = [int(f) for f in s["fixed"]]
    s["n_frames"] = int(run.frames.size)
    s["method"] = str(run.result.method)
    s["joints"] = s["joints"] if s["joints"] is not None else list(run.anim.names)
    s["min_distance"] = run.min_distance()  # analysed frames; None: the library's default
    return s


def run_json(run, n):
    diag = run.result.diagram
    return {
        "settings": settings_json(run),
        "method": run.method_used(),
        "keyposes": run.keypose_rows(n),
        "frame": [int(f) for f in run.frames],
        "time": [round(float(t), 6) for t in run.time_of(run.frames)],
        "raw": [float(v) for v in diag.raw],
        "saliency": [float(v) for v in diag.values],
        "errors": errors_curve(run.result.selections),
        "seconds": round(run.elapsed, 3),
    }


def write_json(path, obj, console):
    text = json.dumps(json_safe(obj), indent=1, allow_nan=False) + "\n"
    write_atomically(path, lambda f: f.write(text))
    console.note(f"wrote {path}")


def write_csv(path, header, rows, console):
    import csv

    def write(f):
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)

    write_atomically(path, write)
    console.note(f"wrote {path}")


def table(header, rows, fmts):
    """A right-aligned text table (header + rows) as one string."""
    widths = [
        max(len(h), *(len(fmt.format(r[i])) for r in rows)) if rows else len(h)
        for i, (h, fmt) in enumerate(zip(header, fmts, strict=True))
    ]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True))]
    for r in rows:
        lines.append("  ".join(fmt.format(v).rjust(w) for v, fmt, w in
                               zip(r, fmts, widths, strict=True)))
    return "\n".join(lines)


def emit(text):
    """The result on stdout, once the files are written (a closed pipe loses nothing)."""
    print(text, flush=True)


def save_figures(figs, console):
    from keyposes.plot import save_figure

    for fig, p in figs:
        try:
            save_figure(fig, p)
        except OSError as e:
            raise write_failed(p, e) from e
        console.note(f"wrote {p}")


def title(run, *, sigma=True):
    """A picture's title: the file, the settings and, when not the exact method, the method
    that ran (the refined method's subsample step and what its C_k are)."""
    from keyposes.cli.explain import method_title

    label = run.settings.label(sigma=sigma)
    how = method_title(run)
    if how and run.settings.method == run.result.method:
        label = label.replace(f", {run.result.method} method", "")
    return f"{run.source}  ({label}{'; ' + how if how else ''})"
