"""The ``keyposes`` command: the parser over the subcommands, exit statuses, ``main``."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from keyposes.cli import batch, compare, demo, diagram, reduce, select, warmup
from keyposes.cli.ahead import ahead
from keyposes.cli.console import PROG, Console, fail
from keyposes.cli.errors import InputError, UsageError, one_line
from keyposes.cli.explain import cli_words
from keyposes.cli.options import Parser, wrap

# The subcommands, in the order of the help text: each module has add_parser(sub), whose
# parser's default ``run(args, console)`` runs the command and returns the exit status.
COMMANDS = (diagram, select, reduce, compare, demo, batch, warmup)


def build_parser():
    """The argument parser of the ``keyposes`` command (subcommands included)."""
    parser = Parser(
        prog=PROG,
        description=wrap("Find the poses that matter in a motion: saliency diagrams and exact "
        "Salient Poses keyframes from BVH files."),
        epilog="examples:\n  keyposes demo\n  keyposes diagram walk.bvh --plot walk.png\n"
        "  keyposes select walk.bvh -k 8\n"
        "  keyposes reduce walk.bvh --max-error 2% --out walk_reduced.bvh\n"
        "  keyposes compare walk.bvh --modes translation rotation\n"
        "  keyposes batch takes/ --out store\n"
        "  keyposes warmup\n\n"
        "'keyposes COMMAND --help' tells more.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from keyposes._version import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    parser.commands = {}  # name -> its parser (for the messages of unrecognized())
    for command in COMMANDS:
        p = command.add_parser(sub)
        parser.commands[p.prog.split()[-1]] = p
    return parser


def unrecognized(parser, command, extras):
    """The message for arguments the command does not take: the closest options it has for a
    misspelt one, and the command's own help."""
    import difflib

    own = parser.commands.get(command)
    options = [o for a in own._actions for o in a.option_strings  # (argparse lists no other way)
               if o.startswith("--")] if own is not None else []
    hints = []
    for arg in extras:
        name = arg.split("=", 1)[0]
        close = difflib.get_close_matches(name, options, n=2, cutoff=0.6) \
            if name.startswith("--") else []
        if close:
            hints.append(f"{name}: did you mean {' or '.join(close)}?")
    where = f"{PROG} {command}" if command else PROG
    hint = f"; {'; '.join(hints)}" if hints else ""
    return f"unrecognized arguments: {' '.join(extras)}{hint} (see '{where} --help')"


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
    console = Console(quiet)
    debug = bool(os.environ.get("KEYPOSES_DEBUG"))
    try:
        parser = build_parser()
        try:
            args, extras = parser.parse_known_args(argv)
        except SystemExit as e:  # --help, --version
            return int(e.code or 0)
        if extras:
            raise UsageError(unrecognized(parser, args.command, extras))
        if args.command is None:
            raise UsageError(
                "choose a command: diagram, select, reduce, compare, demo, batch or warmup "
                "(see 'keyposes --help')"
            )
        console = Console(args.quiet)
        # Warnings (a BVH header's frame count, a window longer than the take, ...) become
        # one-line notes, silenced by --quiet like the others. On a first run, a command that
        # draws has its picture's imports done while the kernels compile (cli/ahead.py).
        with warnings.catch_warnings(record=True) as caught, \
                ahead(console, bool(getattr(args, "plot", None))):
            warnings.simplefilter("always")
            code = args.run(args, console)
        console.flush_deferred()
        seen = set()
        for w in caught:
            text = cli_words(w.message, k_option=False)  # options, not parameters
            if text not in seen:
                seen.add(text)
                console.note(f"warning: {text}")
        return code
    except UsageError as e:
        if debug:
            raise
        fail(f"error: {e}", console)
        return 2
    except InputError as e:
        if debug:
            raise
        fail(f"error: {e}", console)
        return 1
    except MemoryError:
        if debug:
            raise
        fail("error: out of memory", console)
        return 1
    except KeyboardInterrupt:
        fail("interrupted", console)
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
        fail(f"error: unexpected {type(e).__name__}: {one_line(e)} (please report it; "
              "KEYPOSES_DEBUG=1 shows the traceback)", console)
        return 1
