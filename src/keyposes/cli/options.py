"""Option groups and argument types shared by the subcommands."""

from __future__ import annotations

import argparse
import math
import re
import shutil

from keyposes import _defaults, values
from keyposes.cli.errors import UsageError


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and raise instead of exiting."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # A value that starts like a negative number ("-1%", "-1e3", "-.5") is a value, as
        # Python 3.13's argparse reads it; 3.11's took "--max-error -1%" for an option and
        # said "expected one argument" where "-1" got the value's own message. (No option
        # of the command looks like a negative number, the condition argparse checks.)
        if hasattr(self, "_negative_number_matcher"):
            self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message):  # noqa: D401 - argparse API
        # argparse's "argument --sigma: must be ..." from the types below, in the house's
        # one style: "--sigma must be ..., got ...".
        message = re.sub(r"^argument (\S+): must be ", r"\1 must be ", message)
        raise UsageError(f"{message}{did_you_mean(message)} (see '{self.prog} --help')")


def did_you_mean(message: str) -> str:
    """"; did you mean 'select'?" for argparse's "invalid choice: 'selct' (choose from
    'diagram', 'select', ...)" when a choice is close, else ""."""
    import difflib

    found = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
    if found is None:
        return ""
    listed = found.group(2)  # 'a', 'b' (Python 3.11), a, b (later ones)
    choices = re.findall(r"'([^']*)'", listed) or [c.strip() for c in listed.split(",")]
    close = difflib.get_close_matches(found.group(1), choices, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


class Formatter(argparse.RawDescriptionHelpFormatter):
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


def wrap(text):
    import textwrap

    width = min(shutil.get_terminal_size((80, 24)).columns, 100) - 2
    return textwrap.fill(" ".join(text.split()), width=max(width, 40))


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def int_at_least(low):
    """An argparse type: a whole number >= ``low``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {low}, got {text!r}")
        return value

    return parse


positive_int = int_at_least(1)
_min2_int = int_at_least(2)
_min3_int = int_at_least(3)


def _fraction(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}") from None
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}")
    return value


def k_value(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 2 (both ends), got {text!r}")
    return value


def tolerance(text):
    """'1.5' (file units) or '2%' (percent of the skeleton's height) -> (value, is_percent)."""
    body = text.strip()
    percent = body.endswith("%")
    number = body[:-1].strip() if percent else body
    try:
        value = float(number)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a number of file units (e.g. 1.5) or a percentage of the skeleton's "
            f"height (e.g. 2%), got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value, percent


def add_keys_choice(p, *, many):
    """-k K (several for select) or --max-error VALUE[%], exactly one of them."""
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "-k",
        nargs="+" if many else None,
        type=k_value,
        metavar="K",
        help="numbers of keyframes (each >= 2)" if many else "number of keyframes (>= 2)",
    )
    g.add_argument(
        "--max-error",
        type=tolerance,
        metavar="VALUE[%]",
        help="the fewest keyframes whose largest interpolation error C_k is at most VALUE: "
        "in the file's length unit, or with %% in percent of the skeleton's height",
    )
    return g


def _step(text):
    if text == "auto":
        return None
    return positive_int(text)


def _frame_range(text):
    """'A:B', 'A:' or ':B' (file frame numbers, B included) -> (A or None, B or None)."""
    if ":" not in text:
        raise argparse.ArgumentTypeError(f"must be START:END (e.g. 100:400), got {text!r}")
    a, b = text.split(":", 1)
    try:
        start = int(a) if a.strip() else None
        end = int(b) if b.strip() else None
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be whole frame numbers START:END, got {text!r}"
        ) from None
    if start is not None and end is not None and end <= start:
        raise argparse.ArgumentTypeError(f"must be START:END with END after START, got {text!r}")
    return start, end


def add_input(p):
    p.add_argument("file", metavar="FILE", help="motion file: .bvh or .bvh.gz")
    add_read_limit(p)


SIZE_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def byte_size(text):
    """A size in bytes: a whole number, or a number with K, M, G or T (powers of 1024; KB,
    KiB, ... alike), e.g. ``500M`` or ``2G``."""

    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*(?:([KMGT])(?:I?B)?|B)?\s*", text.upper())
    if m is None:
        raise argparse.ArgumentTypeError(
            f"must be a size such as 500M or 2G (bytes, or K/M/G/T), got {text!r}")
    size = float(m.group(1)) * SIZE_UNITS[m.group(2) or ""]
    if size < 1 or size != math.floor(size):
        raise argparse.ArgumentTypeError(
            f"must be a whole number of bytes >= 1 (e.g. 500M, 2G), got {text!r}")
    return int(size)


def add_read_limit(p):
    """--max-read SIZE: the most bytes a BVH file may have, or inflate to (load_bvh's
    max_bytes)."""
    p.add_argument(
        "--max-read",
        type=byte_size,
        default=_defaults.MAX_BVH_BYTES,
        metavar="SIZE",
        help="read at most SIZE bytes of a BVH file, or of what a .bvh.gz inflates to, e.g. "
        "500M or 2G (K, M, G, T are powers of 1024); a larger file is refused with a message "
        "(default: 1G)",
    )


def add_curve_options(p, *, modes=True, batch=False):
    """The analysis options ("what to analyse"), shared by every command.

    ``batch``: the variant of ``keyposes batch``, whose settings are the same for every take:
    no --frames and --fixed (file frame numbers of one take), --step is a number (default 1,
    the library's), and --rotation-joints has no -r (there it is --recursive).
    """
    g = p.add_argument_group(
        "analysis settings (the same for every take)" if batch else "what to analyse"
    )
    _add_joint_options(g, modes=modes, batch=batch)
    _add_frame_options(g, batch=batch)
    _add_method_options(g)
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


def _add_joint_options(g, *, modes, batch):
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
            default=_defaults.CURVE_MODE,
            help="joint positions, joint rotations (rotation locators), or both "
            "(default: translation)",
        )
        g.add_argument(
            "--error",
            choices=values.ERRORS,
            default=_defaults.ERROR,
            help="value function: distance to the time-matched interpolation (interp), to "
            "the straight line through the two keyframes (line), or to the cubic through "
            "them with least-squares slopes, what a keyframe reduction plays back (cubic); "
            f"line and cubic: translation only (default: {_defaults.ERROR})",
        )


def _add_frame_options(g, *, batch):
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
            type=positive_int,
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


def _add_method_options(g):
    g.add_argument(
        "--method",
        choices=_defaults.METHODS,
        default=_defaults.METHODS[0],
        help="exact: the exact DP without the error table (memory quadratic in the "
        "frames); segmented, banded: "
        f"the long-take methods (linear); auto (default): exact up to "
        f"{_defaults.AUTO_EXACT_MAX} analysed frames",
    )
    g.add_argument(
        "--window",
        type=_min3_int,
        metavar="W",
        help="segmented method: window length in analysed frames (library default "
        f"{_defaults.WINDOW})",
    )
    g.add_argument(
        "--threshold",
        type=_fraction,
        metavar="T",
        help="segmented method: cut at the latest spike of the window's later half at least T "
        f"times as high as the highest there (library default {_defaults.THRESHOLD:g})",
    )
    g.add_argument(
        "--band",
        type=_min2_int,
        metavar="L",
        help="banded method: longest keyframe interval in analysed frames (library default "
        f"{_defaults.BAND})",
    )
    g.add_argument(
        "--uncertified",
        action="store_true",
        default=None,  # None when absent: batch stores only the settings given
        help="banded method: also give the band's optimum, unproven (status "
        "'approximate'), for the k its certificate cannot prove",
    )
    g.add_argument(
        "--refine-k",
        type=int_at_least(0),
        metavar="K",
        help="refined method: refine k = 2..K at full resolution, each costing about 10-15 "
        "passes over the frames; larger k keep the subsampled DP's sets (library default "
        f"{_defaults.REFINE_K}; 0: none)",
    )
    g.add_argument(
        "--certify",
        action="store_true",
        default=None,  # None when absent: batch stores only the settings given
        help="refined method: also run the banded DP (--band) and mark the k it proves "
        "optimal 'certified' (about as long again as the rest of the method)",
    )


def add_diagram_options(p, *, sigma=True):
    g = p.add_argument_group("diagram")
    if sigma:
        g.add_argument(
            "--sigma",
            type=positive_float,
            default=_defaults.SIGMA,
            help="Gaussian blur of the diagram, in analysed frames",
        )
        g.add_argument(
            "--weighting",
            choices=_defaults.WEIGHTINGS,
            default=_defaults.WEIGHTINGS[0],
            help="spread each optimal k-set's weight evenly (uniform) or by what each "
            "keyframe buys (gain: the error its removal would add; docs/paper.md)",
        )
    g.add_argument(
        "-n",
        "--keyposes",
        type=positive_int,
        default=_defaults.SHOWN_KEYPOSES,
        metavar="N",
        help="number of key poses to report",
    )
    g.add_argument(
        "--min-distance",
        type=distance,
        metavar="D",
        help="key poses closer than D to a higher one are dropped: D file frames, or seconds "
        "with an 's' (0.25s); 0 keeps every spike (default: 3 sigma, one blurred bump)",
    )


def distance(text):
    """'12' (file frames) or '0.5s' (seconds) -> ("frames" or "seconds", value >= 0)."""
    body = text.strip()
    seconds = body.lower().endswith("s")
    number = body[:-1] if seconds else body
    try:
        value = float(number)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be file frames (12) or seconds (0.5s), got {text!r}") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a distance >= 0, got {text!r}")
    return ("seconds" if seconds else "frames"), value


def add_output_options(p, *, plot_default=None, figures=True):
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
            choices=_defaults.PANELS,
            default=list(_defaults.PANELS),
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
            type=positive_int,
            default=_defaults.SHOWN_POSES,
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
