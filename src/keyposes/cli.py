"""The ``keyposes`` command line: from a BVH file to a saliency diagram and its key poses.

Subcommands::

    keyposes diagram FILE      saliency diagram, key-pose table, picture, JSON, CSV
    keyposes select FILE -k K  the Salient Poses keyframe sets for given k, with their errors
    keyposes compare FILE      several diagrams of one take, stacked on one time axis
    keyposes demo              the diagram of the bundled CMU clip, written to this folder

Exit status: 0 on success, 2 for a usage error, 1 for bad input (a missing or malformed file, an
unknown joint, a k out of range). Errors are one line on stderr, never a traceback (set
``KEYPOSES_DEBUG=1`` to see one). Outputs never overwrite the input file; their folders are
created.

Frame numbers printed or written are the file's own frame numbers; times are in seconds from
the file's frame time.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import itertools
import json
import math
import os
import shutil
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from keyposes._files import replace_atomically

PROG = "keyposes"
PLOT_SUFFIXES = (".png", ".svg", ".pdf")
DEMO_PLOT = "keyposes-demo.png"
# --step auto keeps the estimated error-table work below this many units: one unit is one
# (interval, in-between frame) triple of the position part (N^3 / 6 in all), and each sphere
# part costs SPHERE_COST units per triple (slerp trigonometry is dearer than a Gram update,
# whose rows run as vector lanes). Measured on a 2-core machine: 1e9 units is about 0.7 s
# (2752 frames, positions only: ~2.5 s, so the demo analyses every frame).
AUTO_BUDGET = 4.0e9
SPHERE_COST = 20.0
SECONDS_PER_UNIT = 0.7e-9
# The fewest frames an analysis takes (both ends and one frame between them).
MIN_FRAMES = 3
# Progress is drawn for steps expected to take at least this long (or that report progress).
PROGRESS_MIN_SECONDS = 1.0


class UsageError(Exception):
    """Bad command line: exit status 2."""


class InputError(Exception):
    """Bad input (file, joint, frame, k): exit status 1."""


# ---------------------------------------------------------------------------------------------
# argument parsing


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and raise instead of exiting."""

    def error(self, message):  # noqa: D401 - argparse API
        raise UsageError(f"{message} (see '{self.prog} --help')")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Examples kept as written; a default shown where it says something."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (
            "default" in text
            or not action.option_strings
            or action.default in (None, False, (), [], argparse.SUPPRESS)
        ):
            return text
        return text + " (default: %(default)s)"


def _wrap(text):
    import textwrap

    width = min(shutil.get_terminal_size((80, 24)).columns, 100) - 2
    return textwrap.fill(" ".join(text.split()), width=max(width, 40))


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _int_at_least(low):
    """An argparse type: a whole number >= ``low``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {text!r}")
        return value

    return parse


_positive_int = _int_at_least(1)
_min2_int = _int_at_least(2)
_min3_int = _int_at_least(3)


def _fraction(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}") from None
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}")
    return value


def _k_value(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"k must be at least 2 (both ends), got {text!r}")
    return value


def _step(text):
    if text == "auto":
        return None
    return _positive_int(text)


def _frame_range(text):
    """'A:B', 'A:' or ':B' (file frame numbers, B included) -> (A or None, B or None)."""
    if ":" not in text:
        raise argparse.ArgumentTypeError(f"expected START:END (e.g. 100:400), got {text!r}")
    a, b = text.split(":", 1)
    try:
        start = int(a) if a.strip() else None
        end = int(b) if b.strip() else None
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected whole frame numbers START:END, got {text!r}"
        ) from None
    if start is not None and end is not None and end <= start:
        raise argparse.ArgumentTypeError(f"END must be after START, got {text!r}")
    return start, end


def _add_input(p):
    p.add_argument("file", metavar="FILE", help="motion file: .bvh or .bvh.gz")


def _add_curve_options(p, *, modes=True, batch=False):
    """The analysis options ("what to analyse"), shared by every command.

    ``batch``: the variant of ``keyposes batch``, whose settings are the same for every take:
    no --frames and --fixed (file frame numbers of one take), --step is a number (default 1,
    the library's), and --rotation-joints has no -r (there it is --recursive).
    """
    g = p.add_argument_group(
        "analysis settings (the same for every take)" if batch else "what to analyse"
    )
    g.add_argument(
        "-j",
        "--joints",
        nargs="+",
        metavar="NAME",
        help="joints to use (default: all joints)",
    )
    g.add_argument(
        *(() if batch else ("-r",)),
        "--rotation-joints",
        nargs="+",
        metavar="NAME",
        help="joints that carry rotation locators, if not the same as --joints (locators "
        "are costly: a few joints keep rotation modes quick)",
    )
    if modes:
        g.add_argument(
            "-m",
            "--mode",
            choices=("translation", "rotation", "both"),
            default="translation",
            help="joint positions, joint rotations (rotation locators), or both "
            "(default: translation)",
        )
        g.add_argument(
            "--error",
            choices=("interp", "line"),
            default="interp",
            help="value function: distance to the time-matched interpolation, or to the "
            "straight line through the two keyframes (translation only; default: interp)",
        )
    if not batch:
        g.add_argument(
            "--frames",
            type=_frame_range,
            metavar="START:END",
            help="analyse only these file frame numbers (END included; either side may be "
            "empty)",
        )
    if batch:
        g.add_argument(
            "--step",
            type=_positive_int,
            default=None,
            metavar="N",
            help="analyse every N-th frame of each take (default: 1, every frame; there is "
            "no automatic step in batch runs)",
        )
    else:
        g.add_argument(
            "--step",
            type=_step,
            default=None,
            metavar="N|auto",
            help="analyse every N-th frame; 'auto' picks the smallest step that keeps the run "
            "to a few seconds (default: auto)",
        )
    g.add_argument(
        "--method",
        choices=("auto", "exact", "segmented", "banded"),
        default="auto",
        help="exact: the whole error table (time cubic in the frames); segmented, banded: "
        "the long-take methods (linear); auto (default): exact up to 5000 analysed frames",
    )
    g.add_argument(
        "--window",
        type=_min3_int,
        metavar="W",
        help="segmented method: window length in analysed frames (library default 600)",
    )
    g.add_argument(
        "--threshold",
        type=_fraction,
        metavar="T",
        help="segmented method: cut at the latest spike of the window's later half at least T "
        "times as high as the highest there (library default 0.5)",
    )
    g.add_argument(
        "--band",
        type=_min2_int,
        metavar="L",
        help="banded method: longest keyframe interval in analysed frames (library default 300)",
    )
    g.add_argument(
        "--uncertified",
        action="store_true",
        default=None,  # None when absent: batch stores only the settings given
        help="banded method: also give the band's optimum, unproven (status "
        "'approximate'), for the k its certificate cannot prove",
    )
    if not batch:
        g.add_argument(
            "--fixed",
            nargs="+",
            type=int,
            default=(),
            metavar="FRAME",
            help="frame numbers that must be keyframes (pinned)",
        )
    return g


def _add_diagram_options(p, *, sigma=True):
    g = p.add_argument_group("diagram")
    if sigma:
        g.add_argument(
            "--sigma",
            type=_positive_float,
            default=2.0,
            help="Gaussian blur of the diagram, in analysed frames",
        )
    g.add_argument(
        "-n",
        "--keyposes",
        type=_positive_int,
        default=10,
        metavar="N",
        help="number of key poses to report",
    )


def _add_output_options(p, *, plot_default=None, figures=True):
    g = p.add_argument_group("output")
    g.add_argument(
        "--plot",
        metavar="PATH",
        default=plot_default,
        help="write the picture here (.png, .svg or .pdf)",
    )
    g.add_argument("--json", metavar="PATH", help="write everything as JSON here")
    g.add_argument("--csv", metavar="PATH", help="write the table as CSV here")
    if figures:
        g.add_argument(
            "--panels",
            nargs="+",
            choices=("diagram", "errors", "poses", "trail"),
            default=["diagram", "errors", "poses", "trail"],
            metavar="NAME",
            help="which pictures to draw: diagram, errors (the C_k curve), poses (stick "
            "figures), trail (default: all four)",
        )
        g.add_argument(
            "--separate",
            action="store_true",
            help="write each picture to its own file, PATH's name + '-diagram', '-errors', ...",
        )
        g.add_argument(
            "--poses",
            type=_positive_int,
            default=8,
            metavar="N",
            help="number of key poses drawn as stick figures",
        )
        g.add_argument(
            "--trail-joint",
            metavar="NAME",
            help="joint whose path is drawn as the motion trail (default: the root)",
        )
    g.add_argument(
        "-q", "--quiet", action="store_true", help="print nothing on stderr (no progress, notes)"
    )


DIAGRAM_EPILOG = """\
examples:
  keyposes diagram walk.bvh --plot walk.png
  keyposes diagram walk.bvh -m both -j Hips LeftFoot RightFoot Head --step 2 -n 5 --json out.json
  keyposes diagram walk.bvh --frames 100:800 --sigma 3 --csv keyposes.csv
"""
SELECT_EPILOG = """\
examples:
  keyposes select walk.bvh -k 8
  keyposes select walk.bvh -k 5 10 20 --fixed 120 --json sets.json --plot sets.png
"""
COMPARE_EPILOG = """\
examples:
  keyposes compare walk.bvh --modes translation rotation --plot compare.png
  keyposes compare walk.bvh --sigmas 1 2 4 --json compare.json
  keyposes compare walk.bvh --joint-sets Hips,Head LeftHand,RightHand
"""
DEMO_EPILOG = f"""\
examples:
  keyposes demo                   writes {DEMO_PLOT} into the current folder
  keyposes demo --plot demo.svg --json demo.json
"""


def build_parser():
    """The argument parser of the ``keyposes`` command (subcommands included)."""
    parser = _Parser(
        prog=PROG,
        description=_wrap("Find the poses that matter in a motion: saliency diagrams and exact "
        "Salient Poses keyframes from BVH files."),
        epilog="examples:\n  keyposes demo\n  keyposes diagram walk.bvh --plot walk.png\n"
        "  keyposes select walk.bvh -k 8\n"
        "  keyposes compare walk.bvh --modes translation rotation\n"
        "  keyposes batch takes/ --out store\n\n"
        "'keyposes COMMAND --help' tells more.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from keyposes import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser(
        "diagram",
        help="saliency diagram and key poses of a motion file",
        description=_wrap("Saliency diagram of a motion: its spikes are the key poses, ranked by "
        "height. Prints the key poses (rank, frame, time, saliency); --plot, --json and --csv "
        "write the picture and data."),
        epilog=DIAGRAM_EPILOG,
        formatter_class=_Formatter,
    )
    _add_input(p)
    _add_curve_options(p)
    _add_diagram_options(p)
    _add_output_options(p)
    p.set_defaults(run=_cmd_diagram)

    p = sub.add_parser(
        "select",
        help="Salient Poses keyframe sets for given numbers of keyframes",
        description=_wrap("The optimal Salient Poses keyframe set for each k given: the k frames "
        "(both ends included) minimising the largest interpolation error C_k."),
        epilog=SELECT_EPILOG,
        formatter_class=_Formatter,
    )
    _add_input(p)
    p.add_argument(
        "-k",
        nargs="+",
        type=_k_value,
        required=True,
        metavar="K",
        help="numbers of keyframes (each >= 2)",
    )
    _add_curve_options(p)
    _add_output_options(p, figures=False)
    p.set_defaults(run=_cmd_select)

    p = sub.add_parser(
        "compare",
        help="several diagrams of one take stacked on one time axis",
        description=_wrap("Diagrams of the same take under two or more settings, one above the "
        "other on one time axis with their spikes marked. Every combination of the lists "
        "given is run; the other options are shared."),
        epilog=COMPARE_EPILOG,
        formatter_class=_Formatter,
    )
    _add_input(p)
    g = p.add_argument_group("settings to compare (at least two runs in all)")
    g.add_argument(
        "--modes", nargs="+", choices=("translation", "rotation", "both"), metavar="MODE"
    )
    g.add_argument("--errors", nargs="+", choices=("interp", "line"), metavar="ERROR")
    g.add_argument("--sigmas", nargs="+", type=_positive_float, metavar="SIGMA")
    g.add_argument(
        "--joint-sets",
        nargs="+",
        metavar="A,B,...",
        help="comma-separated joint lists, one per run",
    )
    _add_curve_options(p)
    _add_diagram_options(p)
    _add_output_options(p, figures=False)
    # None when not given, so that -m with --modes (and the like) can be refused.
    p.set_defaults(run=_cmd_compare, mode=None, error=None, sigma=None)

    p = sub.add_parser(
        "demo",
        help=f"diagram of the bundled CMU clip, written to ./{DEMO_PLOT}",
        description=_wrap("Runs 'keyposes diagram' on the bundled CMU motion-capture clip (jumps) "
        f"and writes the picture to {DEMO_PLOT} in the current folder."),
        epilog=DEMO_EPILOG,
        formatter_class=_Formatter,
    )
    _add_curve_options(p)
    _add_diagram_options(p)
    _add_output_options(p, plot_default=DEMO_PLOT)
    p.set_defaults(run=_cmd_demo)

    # keyposes batch: many takes on Dask (its parser lives with it; Dask is imported only
    # when it runs).
    try:
        from keyposes._batch import add_batch_parser
    except ImportError:  # pragma: no cover - a core without batch.py
        pass
    else:
        add_batch_parser(sub)
    return parser


# ---------------------------------------------------------------------------------------------
# messages and progress


class _Console:
    """Notes and progress on stderr: notes unless --quiet, progress only on a terminal."""

    def __init__(self, quiet):
        self.quiet = quiet
        stream = sys.stderr
        self.tty = (not quiet) and hasattr(stream, "isatty") and stream.isatty()

    def note(self, message):
        if not self.quiet:
            print(f"{PROG}: {message}", file=sys.stderr, flush=True)

    def phase(self, label, expected=None):
        """A progress line for one step; ``expected`` is its estimated time in seconds."""
        return _Phase(self, label, expected)


class _Phase:
    """One step of the work, drawn as a line with a bar on a terminal.

    The exact method's Numba kernels hold the GIL, so its bar can only be drawn when the step
    starts and when it ends; the long-take methods report their progress (``update``) and
    the bar fills as they go.
    """

    WIDTH = 24

    def __init__(self, console, label, expected=None):
        self.console = console
        self.label = label
        self.last = 0.0
        # Quick steps draw nothing: shown from the start when expected to take a while, or
        # as soon as progress reports come in.
        self.shown = expected is None or expected >= PROGRESS_MIN_SECONDS

    def _draw(self, fraction, end=""):
        if not (self.console.tty and self.shown):
            return
        filled = int(round(self.WIDTH * min(max(fraction, 0.0), 1.0)))
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        elapsed = time.perf_counter() - self.start
        line = f"{PROG}: {self.label} [{bar}] {elapsed:.1f} s"
        width = shutil.get_terminal_size((80, 24)).columns
        sys.stderr.write(f"\r\x1b[K{line[: max(width - 1, 10)]}{end}")
        sys.stderr.flush()

    def __enter__(self):
        self.start = time.perf_counter()
        self._draw(0.0)
        return self

    def update(self, done, total):
        """Progress hook ``(done, total)`` for the library's long-take methods."""
        now = time.perf_counter()
        if not self.shown and now - self.start >= PROGRESS_MIN_SECONDS:
            self.shown = True
        if now - self.last >= 0.1 and total:
            self.last = now
            self._draw(done / total)

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self._draw(1.0, "\n")
        elif self.console.tty and self.shown:
            sys.stderr.write("\n")
        return False


# ---------------------------------------------------------------------------------------------
# input


def _load(path):
    from keyposes.io.bvh import BVHError, load_bvh

    p = Path(path)
    if not p.exists():
        raise InputError(f"no such file: {path}")
    if p.is_dir():
        raise InputError(f"{path} is a folder, expected a .bvh or .bvh.gz file")
    try:
        return load_bvh(p)
    except BVHError as e:
        text = _one_line(e)  # the reader names the file and the line
        where = "" if str(path) in text else f"{path}: "
        raise InputError(f"not a readable BVH file: {where}{text}") from e
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read: {_one_line(e)}") from e


def _check_joint(anim, name, what="joint"):
    names = list(anim.names)
    if name in names:
        return names.index(name)
    lower = {n.lower(): n for n in names}
    if name.lower() in lower:
        return names.index(lower[name.lower()])
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    if not close:
        close = [n for n in names if name.lower() in n.lower()][:3]
    hint = (
        f"; did you mean {', '.join(close)}?"
        if close
        else f"; the file has {len(names)} joints: {', '.join(names[:6])}"
        + (", ..." if len(names) > 6 else "")
    )
    raise InputError(f"unknown {what} {name!r}{hint}")


def _joint_names(anim, joints):
    if not joints:
        return None
    return [anim.names[_check_joint(anim, j)] for j in joints]


@dataclasses.dataclass
class Settings:
    """Everything that decides one run (what the JSON's "settings" records)."""

    mode: str = "translation"
    error: str = "interp"
    joints: list | None = None
    rotation_joints: list | None = None
    sigma: float = 2.0
    step: int = 1
    frames: tuple = (None, None)
    fixed: tuple = ()
    method: str = "auto"
    window: int | None = None
    band: int | None = None
    threshold: float | None = None
    uncertified: bool = False

    def label(self, *, sigma=True):
        parts = [self.mode]
        if self.error != "interp":
            parts.append(f"{self.error} error")
        if self.joints:
            shown = ", ".join(self.joints[:4]) + (", ..." if len(self.joints) > 4 else "")
            parts.append(f"joints {shown}")
        if self.rotation_joints and self.mode != "translation":
            shown = ", ".join(self.rotation_joints[:4])
            shown += ", ..." if len(self.rotation_joints) > 4 else ""
            parts.append(f"locators on {shown}")
        if sigma:
            parts.append(f"sigma {self.sigma:g}")
        if self.step != 1:
            parts.append(f"step {self.step}")
        if self.method not in ("auto", "exact"):
            parts.append(f"{self.method} method")
        return ", ".join(parts)


def _full_curve(anim, settings):
    from keyposes.curve import curve_from_animation

    rotation_joints = settings.rotation_joints if settings.mode != "translation" else None
    try:
        return curve_from_animation(
            anim, joints=settings.joints, mode=settings.mode, rotation_joints=rotation_joints
        )
    except (ValueError, TypeError) as e:
        raise InputError(_one_line(e)) from e


def _frame_indices(all_frames, settings, n_parts, console):
    """Indices into the file's frames: the range, every step-th frame, plus pinned frames."""
    all_frames = np.asarray(all_frames)
    lo = all_frames[0] if settings.frames[0] is None else settings.frames[0]
    hi = all_frames[-1] if settings.frames[1] is None else settings.frames[1]
    inside = np.flatnonzero((all_frames >= lo) & (all_frames <= hi))
    if inside.size < MIN_FRAMES:
        given = ":".join("" if f is None else str(f) for f in settings.frames)
        raise InputError(
            f"--frames {given} selects {inside.size} of the file's frames "
            f"{all_frames[0]}..{all_frames[-1]}; need at least {MIN_FRAMES} frames"
        )
    for f in settings.fixed:
        if not (all_frames[inside[0]] <= f <= all_frames[inside[-1]]):
            raise InputError(
                f"pinned frame {f} is outside the analysed frames "
                f"{all_frames[inside[0]]}..{all_frames[inside[-1]]}"
            )
    auto = settings.step is None
    if auto:
        settings.step = _auto_step(inside.size, n_parts, settings)
    # As curve_from_animation(start=, stop=, step=): range(first, last + 1, step).
    idx = inside[:: settings.step]
    if settings.fixed:
        pins = np.searchsorted(all_frames, np.asarray(settings.fixed))
        bad = [f for f, p in zip(settings.fixed, pins, strict=True)
               if p >= all_frames.size or all_frames[p] != f]
        if bad:
            raise InputError(f"pinned frame {bad[0]} is not a frame of the file")
        idx = np.union1d(idx, pins)
    if idx.size < MIN_FRAMES:
        raise InputError(
            f"--step {settings.step} leaves {idx.size} of the {inside.size} frames; need at "
            f"least {MIN_FRAMES} frames (give a smaller --step)"
        )
    if auto and settings.step > 1:
        console.note(
            f"analysing every {_ordinal(settings.step)} frame ({idx.size} of {inside.size}) "
            "to stay quick; --step 1 analyses all"
        )
    return idx


def _band(settings):
    if settings.band is not None:
        return settings.band
    from keyposes._defaults import BAND

    return BAND


def _ordinal(n):
    if n % 100 in (11, 12, 13):
        return f"{n}th"
    return f"{n}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th') }"


def _work(m, n_parts, settings):
    """Estimated work of analysing m frames, in units of AUTO_BUDGET (see there)."""
    from keyposes._defaults import AUTO_EXACT_MAX
    from keyposes._defaults import BAND as DEFAULT_BAND
    from keyposes._defaults import WINDOW as DEFAULT_WINDOW

    n_pos, n_sph = n_parts
    per_triple = max((1.0 if n_pos else 0.0) + SPHERE_COST * n_sph, 1.0)
    method = settings.method
    if method == "auto":
        method = "exact" if m <= AUTO_EXACT_MAX else "segmented"
    if method == "segmented":
        w = min(settings.window or DEFAULT_WINDOW, m)
        triples = m * w * w / 3.0  # windows advance by about half their length
    elif method == "banded":
        band = min(settings.band or DEFAULT_BAND, m)
        triples = m * band * band / 2.0
    else:
        triples = m**3 / 6.0
    return triples * per_triple


def _auto_step(n, n_parts, settings):
    """Smallest step whose estimated work stays under AUTO_BUDGET."""
    step = 1
    while _work(n / step, n_parts, settings) > AUTO_BUDGET and n / step > 3:
        step += 1
    return step


def _take(curve, idx):
    """The curve restricted to the frames at ``idx``."""
    from keyposes.curve import Curve

    positions = None if curve.positions is None else np.ascontiguousarray(curve.positions[idx])
    spheres = [np.ascontiguousarray(s[idx]) for s in curve.spheres]
    return Curve(
        positions,
        spheres,
        weights=curve.weights,
        frames=np.asarray(curve.frames)[idx],
        labels=getattr(curve, "labels", None),
    )


def _n_parts(curve):
    return (0 if curve.positions is None else 1), len(curve.spheres)


class Run:
    """One analysed curve: the file, the settings, the analysis and the times."""

    def __init__(self, source, anim, settings, curve, result, elapsed):
        self.source = source
        self.anim = anim
        self.settings = settings
        self.curve = curve
        self.result = result
        self.elapsed = elapsed
        self.frames = np.asarray(result.frames)
        self.frame_time = float(anim.frame_time)
        self.first_frame = int(_file_frames(anim)[0])

    def time_of(self, frames):
        return (np.asarray(frames) - self.first_frame) * self.frame_time

    def keypose_rows(self, n):
        diag = self.result.diagram
        idx = np.asarray(diag.keyposes(n), dtype=np.int64)
        return [
            {
                "rank": r + 1,
                "frame": int(self.frames[i]),
                "time": round(float(self.time_of(self.frames[i])), 6),
                "saliency": float(diag.values[i]),
            }
            for r, i in enumerate(idx)
        ]


def _file_frames(anim):
    frames = getattr(anim, "frames", None)
    if frames is None:
        return np.arange(len(anim.positions))
    return np.asarray(frames)


def _check_length(anim):
    """The file has enough frames to analyse (said in frames, not in library words)."""
    n = len(_file_frames(anim))
    if n < MIN_FRAMES:
        raise InputError(
            f"{getattr(anim, 'source', 'the file')} has {n} frame(s); need at least "
            f"{MIN_FRAMES} frames to analyse"
        )


def _check_locator_joints(rotation_joints, modes):
    """--rotation-joints only with a mode that has rotation locators (the library refuses
    rotation_joints with mode='translation')."""
    if rotation_joints and set(modes) == {"translation"}:
        raise UsageError(
            "--rotation-joints places rotation locators, which --mode translation does not "
            "use; give --mode rotation or both, or drop --rotation-joints"
        )


def _prepare(anim, settings, console, *, curve_cache=None):
    """Check the settings against the file, build the curve and subsample it."""
    _check_length(anim)
    settings.joints = _joint_names(anim, settings.joints)
    settings.rotation_joints = _joint_names(anim, settings.rotation_joints)
    _check_locator_joints(settings.rotation_joints, [settings.mode])
    if settings.error == "line" and settings.mode != "translation":
        raise UsageError(
            "--error line works on joint positions only; use it with --mode translation"
        )
    key = (settings.mode, tuple(settings.joints or ()), tuple(settings.rotation_joints or ()))
    if curve_cache is not None and key in curve_cache:
        full = curve_cache[key]
    else:
        full = _full_curve(anim, settings)
        if curve_cache is not None:
            curve_cache[key] = full
    idx = _frame_indices(full.frames, settings, _n_parts(full), console)
    return _take(full, idx)


def _compute(source, anim, settings, curve, console, *, k_max=None):
    """Run the analysis of a prepared curve, inside a progress phase."""
    from keyposes import analyze

    n = len(curve.frames)
    fixed = tuple(int(i) for i in np.searchsorted(curve.frames, settings.fixed))
    t0 = time.perf_counter()
    label = f"analysing {n} frames"
    expected = _work(n, _n_parts(curve), settings) * SECONDS_PER_UNIT
    with console.phase(label, expected) as phase:
        extra = {}
        if settings.method != "auto":
            extra["method"] = settings.method
        if settings.window is not None:
            extra["window"] = settings.window
        if settings.band is not None:
            extra["band"] = settings.band
        if settings.threshold is not None:
            extra["threshold"] = settings.threshold
        if settings.uncertified:
            extra["uncertified"] = True
        if settings.method in ("segmented", "banded", "auto"):
            extra["progress"] = phase.update
        try:
            result = analyze(
                curve, error=settings.error, sigma=settings.sigma, fixed=fixed, k_max=k_max,
                **extra
            )
        except (ValueError, TypeError, ArithmeticError) as e:
            raise _analysis_failed(e, k_option=k_max is not None) from e
    return Run(source, anim, settings, curve, result, time.perf_counter() - t0)


# Library phrases that name Python parameters, and what the command line calls them.
_LIBRARY_TERMS = (
    (", or pass uncertified=True for the band's unproven optimum",
     ", or pass --uncertified for the band's unproven optimum"),
    ("; pass uncertified=True for the band's optimum",
     "; pass --uncertified for the band's optimum"),
    ("; raise band,", "; raise --band,"),
    ("band=", "--band "),
    ("window=", "--window "),
    ("threshold=", "--threshold "),
    ("sigma=", "--sigma "),
)


def _cli_terms(e, *, k_option):
    """A library error as one line in the command line's words (options, not parameters).

    ``k_option``: the largest -k is the library's k_max (select); elsewhere there is no such
    option and "raise k_max" is dropped.
    """
    text = _one_line(e)
    for old, new in _LIBRARY_TERMS:
        text = text.replace(old, new)
    more = "raise the largest -k or --band" if k_option else "raise --band"
    text = text.replace("raise k_max or band", more).replace("raise k_max or --band", more)
    return text.replace("k_max=", "k=")


def _analysis_failed(e, *, k_option):
    """The InputError for an error the library raised while analysing."""
    if isinstance(e, ArithmeticError):  # a numerical failure, not a refusal: say so
        return InputError(f"the analysis failed with these settings ({type(e).__name__}: "
                          f"{_one_line(e)}); try other values, e.g. of --sigma")
    return InputError(_cli_terms(e, k_option=k_option))


def _analyse(source, anim, settings, console, *, curve_cache=None, k_max=None):
    curve = _prepare(anim, settings, console, curve_cache=curve_cache)
    return _compute(source, anim, settings, curve, console, k_max=k_max)


# ---------------------------------------------------------------------------------------------
# output


def _one_line(e):
    text = str(e).strip() or type(e).__name__
    return " ".join(text.split())


def _picture_paths(args):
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


def _check_outputs(args, inputs):
    """Usage checks on output paths, before any work: suffixes, no output that is an input
    file, no two outputs on one file."""
    plot = getattr(args, "plot", None)
    if plot is not None and Path(plot).suffix.lower() not in PLOT_SUFFIXES:
        raise UsageError(
            f"--plot {plot}: expected a .png, .svg or .pdf file name "
            f"(the extension picks the format)"
        )
    if getattr(args, "panels", None):
        args.panels = list(dict.fromkeys(args.panels))  # a panel named twice is drawn once
    outs = []  # (what the user gave, path)
    for name, path in _picture_paths(args):
        given = f"--plot {plot}" if name is None else f"--separate picture {path} (from --plot)"
        outs.append((given, path))
    for opt in ("json", "csv"):
        path = getattr(args, opt, None)
        if path is not None:
            outs.append((f"--{opt} {path}", Path(path)))
    for i, (given, path) in enumerate(outs):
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


def _require_matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError(
            'pictures need matplotlib: pip install "keyposes[plot]" (or drop --plot)'
        ) from None


def _write_failed(path, e):
    return InputError(f"cannot write {path}: {e.strerror or _one_line(e)}")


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
        raise _write_failed(path, e) from e


def _json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    return obj


def _csv_number(value):
    """A float for CSV: its repr, or empty when it is not finite."""
    return repr(float(value)) if math.isfinite(value) else ""


def _finite_or_none(values):
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(values, float)]


def _errors_curve(sel):
    ks = np.asarray(sel.ks, dtype=np.int64)
    errs = np.asarray(sel.errors, dtype=float)
    return {"k": [int(k) for k in ks], "error": _finite_or_none(errs[ks])}


def _settings_json(run):
    s = dataclasses.asdict(run.settings)
    s["frames"] = [int(run.frames[0]), int(run.frames[-1])]
    s["fixed"] = [int(f) for f in s["fixed"]]
    s["n_frames"] = int(run.frames.size)
    s["method"] = str(getattr(run.result, "method", "exact"))
    s["joints"] = s["joints"] if s["joints"] is not None else list(run.anim.names)
    return s


def _run_json(run, n):
    diag = run.result.diagram
    return {
        "settings": _settings_json(run),
        "keyposes": run.keypose_rows(n),
        "frame": [int(f) for f in run.frames],
        "time": [round(float(t), 6) for t in run.time_of(run.frames)],
        "raw": [float(v) for v in diag.raw],
        "saliency": [float(v) for v in diag.values],
        "errors": _errors_curve(run.result.selections),
        "seconds": round(run.elapsed, 3),
    }


def _write_json(path, obj, console):
    text = json.dumps(_json_safe(obj), indent=1, allow_nan=False) + "\n"
    write_atomically(path, lambda f: f.write(text))
    console.note(f"wrote {path}")


def _write_csv(path, header, rows, console):
    import csv

    def write(f):
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)

    write_atomically(path, write)
    console.note(f"wrote {path}")


def _table(header, rows, fmts):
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


def _emit(text):
    """The result on stdout, once the files are written (a closed pipe loses nothing)."""
    print(text, flush=True)


def _save_figures(figs, console):
    from keyposes.plot import save_figure

    for fig, p in figs:
        try:
            save_figure(fig, p)
        except OSError as e:
            raise _write_failed(p, e) from e
        console.note(f"wrote {p}")


def _title(run):
    return f"{run.source}  ({run.settings.label()})"


# ---------------------------------------------------------------------------------------------
# subcommands


def _settings_from(args):
    return Settings(
        mode=getattr(args, "mode", "translation"),
        error=getattr(args, "error", "interp"),
        joints=args.joints,
        rotation_joints=args.rotation_joints,
        sigma=getattr(args, "sigma", 2.0),
        step=args.step,
        frames=args.frames or (None, None),
        fixed=tuple(sorted(set(args.fixed))),
        method=args.method,
        window=args.window,
        band=args.band,
        threshold=getattr(args, "threshold", None),
        uncertified=bool(getattr(args, "uncertified", False)),
    )


def _diagram(args, anim, source, console):
    if args.trail_joint is not None:
        _check_joint(anim, args.trail_joint, "--trail-joint joint")
    run = _analyse(source, anim, _settings_from(args), console)
    rows = run.keypose_rows(args.keyposes)
    if not rows:
        console.note("the diagram has no spikes besides its ends; try a smaller --sigma")
    report = _table(
        ["rank", "frame", "time (s)", "saliency"],
        [(r["rank"], r["frame"], r["time"], r["saliency"]) for r in rows],
        ["{}", "{}", "{:.3f}", "{:.5f}"],
    )
    if args.plot:
        from keyposes import plot

        with console.phase("drawing the pictures", expected=1.5):
            kw = {
                "animation": run.anim,
                "frame_time": run.frame_time,
                "first_frame": run.first_frame,
                "n": args.keyposes,
                "n_poses": min(args.poses, args.keyposes),
                "trail_joint": args.trail_joint,
                "title": _title(run),
            }
            figs = [
                (plot.plot_summary(run.result, panels=(name,) if name else tuple(args.panels),
                                   **kw), path)
                for name, path in _picture_paths(args)
            ]
        _save_figures(figs, console)
    if args.json:
        obj = {"file": str(source), "frame_time": run.frame_time, **_run_json(run, args.keyposes)}
        _write_json(args.json, obj, console)
    if args.csv:
        _write_csv(
            args.csv,
            ["rank", "frame", "time", "saliency"],
            [(r["rank"], r["frame"], r["time"], _csv_number(r["saliency"])) for r in rows],
            console,
        )
    _emit(report)
    return 0


def _cmd_diagram(args, console):
    _check_outputs(args, [args.file])
    anim = _load(args.file)
    return _diagram(args, anim, args.file, console)


def _cmd_demo(args, console):
    try:
        from keyposes import sample
    except ImportError:  # not exported yet
        from keyposes._sample import sample

    _check_outputs(args, [])
    anim = sample("jumps")
    return _diagram(args, anim, "keyposes sample 'jumps' (CMU)", console)


def _cmd_select(args, console):
    _check_outputs(args, [args.file])
    anim = _load(args.file)
    settings = _settings_from(args)
    ks = sorted(set(args.k))
    curve = _prepare(anim, settings, console)
    n = len(curve.frames)
    if ks[-1] > n:
        raise InputError(
            f"k={ks[-1]} is more than the {n} analysed frames"
            + (f" (after --step {settings.step})" if settings.step > 1 else "")
        )
    # The DP stops at the largest -k (the library's k_max); the diagram analyze() adds is
    # cheap.
    run = _compute(args.file, anim, settings, curve, console, k_max=ks[-1])
    sel = run.result.selections
    out = []
    available = np.asarray(sel.ks, dtype=np.int64)
    for k in ks:
        if k not in available:
            span = f"k from {available.min()} to {available.max()}"
            if run.result.method == "banded":
                why = (f"it proves optimal sets for {span} with --band {_band(settings)}; "
                       "raise --band for fewer keyframes"
                       + ("" if settings.uncertified else
                          ", or pass --uncertified for the band's unproven optimum"))
            elif run.result.method == "segmented":
                why = f"{span} (its cuts between windows are keyframes)"
            else:
                why = span
            raise InputError(f"k={k} is out of reach of the {run.result.method} method here: "
                             f"{why}")
        try:
            idx = np.asarray(sel.keyframes(k), dtype=np.int64)
            err = float(sel.error(k))
        except ValueError as e:
            raise InputError(_one_line(e)) from e
        frames = run.frames[idx]
        status = run.result.status(k) if hasattr(run.result, "status") else "exact"
        out.append({
            "k": k,
            "error": err if math.isfinite(err) else None,
            "status": status,
            "keyframes": [
                {"frame": int(f), "time": round(float(run.time_of(f)), 6)} for f in frames
            ],
        })
    report = []
    for s in out:
        err = "nan" if s["error"] is None else f"{s['error']:.4g}"
        flag = "" if s["status"] == "exact" else f" ({s['status']})"
        report.append(f"k={s['k']}  C_k={err}{flag}  frames: "
                      + " ".join(str(kf["frame"]) for kf in s["keyframes"]))
    if args.plot:
        from keyposes import plot

        with console.phase("drawing the pictures", expected=1.5):
            fig = plot.plot_selections(
                run.result,
                ks,
                frame_time=run.frame_time,
                first_frame=run.first_frame,
                title=f"{args.file}  ({run.settings.label(sigma=False)})",
            )
        _save_figures([(fig, Path(args.plot))], console)
    if args.json:
        settings_json = _settings_json(run)
        settings_json.pop("sigma", None)
        obj = {
            "file": str(args.file),
            "frame_time": run.frame_time,
            "settings": settings_json,
            "selections": out,
            "errors": _errors_curve(sel),
        }
        _write_json(args.json, obj, console)
    if args.csv:
        rows = [
            (s["k"], "" if s["error"] is None else repr(s["error"]), kf["frame"], kf["time"])
            for s in out
            for kf in s["keyframes"]
        ]
        _write_csv(args.csv, ["k", "error", "frame", "time"], rows, console)
    _emit("\n".join(report))
    return 0


def _cmd_compare(args, console):
    for one, many in (("mode", "modes"), ("error", "errors"), ("sigma", "sigmas")):
        if getattr(args, one) is not None and getattr(args, many):
            raise UsageError(f"--{one} and --{many} both set the {one}; give --{many} only "
                             "(one value per run)")
    for one in ("mode", "error", "sigma"):  # not given: the other commands' defaults
        if getattr(args, one) is None:
            setattr(args, one, getattr(Settings, one))
    base = _settings_from(args)
    modes = args.modes or [base.mode]
    errors = args.errors or [base.error]
    sigmas = args.sigmas or [base.sigma]
    if args.joint_sets and args.joints:
        raise UsageError(
            "--joints and --joint-sets both choose the joints; give --joint-sets only "
            "(one comma-separated list per run)"
        )
    _check_locator_joints(args.rotation_joints, modes)
    if args.joint_sets:
        joint_sets = [[j for j in s.split(",") if j] or None for s in args.joint_sets]
    else:
        joint_sets = [base.joints]
    combos = list(itertools.product(modes, errors, sigmas, range(len(joint_sets))))
    if len(combos) < 2:
        raise UsageError(
            "compare needs at least two settings, e.g. --modes translation rotation "
            "or --sigmas 1 4"
        )
    _check_outputs(args, [args.file])
    anim = _load(args.file)
    for js in joint_sets:
        for j in js or ():
            _check_joint(anim, j)
    curve_cache = {}
    settings = [
        dataclasses.replace(
            base, mode=mode, error=error, sigma=sigma, joints=joint_sets[js],
            # the locators' joints are for the runs that have locators
            rotation_joints=None if mode == "translation" else base.rotation_joints,
        )
        for mode, error, sigma, js in combos
    ]
    if base.step is None:
        # One step for all runs, so that the diagrams share their frames: the largest of the
        # runs' automatic steps (the dearest run decides).
        silent = _Console(True)
        steps = []
        for s in settings:
            trial = dataclasses.replace(s)
            _prepare(anim, trial, silent, curve_cache=curve_cache)
            steps.append(trial.step)
        step = max(steps)
        if step > 1:
            console.note(f"analysing every {_ordinal(step)} frame to stay quick; "
                         "--step 1 analyses all")
    else:
        step = base.step
    runs = []
    done = {}
    for s in settings:
        s.step = step
        curve = _prepare(anim, s, console, curve_cache=curve_cache)
        key = (s.mode, s.error, tuple(s.joints or ()), tuple(s.rotation_joints or ()))
        if key in done:
            # Same table and selections, another blur: only the diagram is new.
            from keyposes.diagram import saliency_diagram

            first = done[key]
            try:
                diag = saliency_diagram(first.result.selections, sigma=s.sigma)
            except (ValueError, TypeError, ArithmeticError) as e:
                raise _analysis_failed(e, k_option=False) from e
            result = dataclasses.replace(first.result, diagram=diag)
            runs.append(Run(args.file, anim, s, curve, result, 0.0))
            continue
        run = _compute(args.file, anim, s, curve, console)
        done[key] = run
        runs.append(run)
    rows = []
    for i, run in enumerate(runs, start=1):
        for r in run.keypose_rows(args.keyposes):
            rows.append((i, run.settings.label(), r["rank"], r["frame"], r["time"],
                         r["saliency"]))
    report = [f"run {i}: {run.settings.label()}" for i, run in enumerate(runs, start=1)]
    report.append(_table(
        ["run", "rank", "frame", "time (s)", "saliency"],
        [(r[0], r[2], r[3], r[4], r[5]) for r in rows],
        ["{}", "{}", "{}", "{:.3f}", "{:.5f}"],
    ))
    if args.plot:
        from keyposes import plot

        with console.phase("drawing the pictures", expected=1.5):
            fig = plot.plot_compare(
                [r.result for r in runs],
                labels=[r.settings.label() for r in runs],
                frame_time=runs[0].frame_time,
                first_frame=runs[0].first_frame,
                n=args.keyposes,
                title=str(args.file),
            )
        _save_figures([(fig, Path(args.plot))], console)
    if args.json:
        obj = {
            "file": str(args.file),
            "frame_time": runs[0].frame_time,
            "runs": [_run_json(r, args.keyposes) for r in runs],
        }
        _write_json(args.json, obj, console)
    if args.csv:
        _write_csv(
            args.csv,
            ["run", "settings", "rank", "frame", "time", "saliency"],
            [(*r[:5], _csv_number(r[5])) for r in rows],
            console,
        )
    _emit("\n".join(report))
    return 0


# ---------------------------------------------------------------------------------------------
# entry point


def main(argv=None):
    """Run the ``keyposes`` command; returns the exit status (0, 1 bad input, 2 usage).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name (default: ``sys.argv[1:]``).

    Examples
    --------
    >>> from keyposes.cli import main
    >>> main(["select", "walk.bvh", "-k", "8", "--quiet"])  # doctest: +SKIP
    0
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    quiet = "-q" in argv or "--quiet" in argv
    console = _Console(quiet)
    debug = bool(os.environ.get("KEYPOSES_DEBUG"))
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as e:  # --help, --version
            return int(e.code or 0)
        if args.command is None:
            raise UsageError(
                "choose a command: diagram, select, compare, demo or batch "
                "(see 'keyposes --help')"
            )
        console = _Console(args.quiet)
        # Warnings (a BVH header's frame count, a window longer than the take, ...) become
        # one-line notes, silenced by --quiet like the others.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = args.run(args, console)
        seen = set()
        for w in caught:
            text = _one_line(w.message)
            if text not in seen:
                seen.add(text)
                console.note(f"warning: {text}")
        return code
    except UsageError as e:
        if debug:
            raise
        _fail(f"error: {e}", console)
        return 2
    except InputError as e:
        if debug:
            raise
        _fail(f"error: {e}", console)
        return 1
    except MemoryError:
        if debug:
            raise
        _fail("error: out of memory: the exact method holds an N x N table; analyse fewer "
              "frames (--step, --frames) or use --method segmented", console)
        return 1
    except KeyboardInterrupt:
        _fail("interrupted", console)
        return 130
    except BrokenPipeError:
        # stdout closed early (e.g. piped into head): the files are written; stop quietly,
        # and keep Python from complaining when it flushes stdout at exit.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return 0
    except Exception as e:  # a bug: still one line, with the way to see where it happened
        if debug:
            raise
        _fail(f"error: unexpected {type(e).__name__}: {_one_line(e)} (please report it; "
              "KEYPOSES_DEBUG=1 shows the traceback)", console)
        return 1


def _fail(message, console):
    # Errors are printed even with --quiet: the exit status alone does not say what failed.
    if console.tty:
        sys.stderr.write("\r\x1b[K")
    print(f"{PROG}: {' '.join(str(message).split())}", file=sys.stderr, flush=True)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
