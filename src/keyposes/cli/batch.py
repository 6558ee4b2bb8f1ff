"""``keyposes batch PATH ... --out STORE``: many takes on Dask into one resumable store.

The command line of :func:`keyposes.batch`; Dask is imported only when a run starts.
"""

from __future__ import annotations

import argparse
import sys
import textwrap

from keyposes import _defaults
from keyposes.cli.errors import UsageError
from keyposes.cli.options import add_curve_options, add_read_limit, int_at_least, positive_float

# The options that become batch() settings when given.
SETTINGS = (
    "joints", "rotation_joints", "mode", "error", "step", "k_max", "sigma", "method", "window",
    "threshold", "band", "uncertified", "refine_k", "certify",
)


def add_parser(sub):
    """Add the ``batch`` subcommand to the ``keyposes`` command's subparsers; returns it."""
    p = sub.add_parser(
        "batch",
        help="analyse many BVH takes on Dask into one resumable result store",
        description=textwrap.fill(
            "Analyse BVH takes (files, folders, glob patterns) on a Dask cluster and store "
            "each take's key poses, C_k curve and saliency diagram in a Parquet result store. "
            "A rerun skips takes already stored with the same content and settings and retries "
            "failed ones. Prints 'N done, N failed, N skipped'; the exit status is 0 when no "
            "take failed, 1 when some did, 2 when the run could not start. "
            'Needs: pip install "keyposes[dask]".',
            width=79,
        ),
        epilog=(
            "examples:\n"
            "  keyposes batch cmu/ --recursive --out cmu-store\n"
            "  keyposes batch 'takes/*.bvh.gz' --out store --workers 4 -m both\n"
            "  keyposes batch cmu/ -r --out cmu-store --scheduler tcp://10.0.0.5:8786\n"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("paths", nargs="+", metavar="PATH", help="BVH files, folders or glob patterns")
    p.add_argument("--out", required=True, metavar="STORE", help="result store folder")
    p.add_argument("-r", "--recursive", action="store_true", help="search folders recursively")
    add_read_limit(p)
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (default: start a local cluster); "
        "'sequential' runs in this process without Dask",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    p.add_argument(
        "-q", "--quiet", action="store_true",
        help="no progress bar and no per-failure lines on stderr",
    )
    # The analysis options and their argument types are the other commands' (one definition,
    # one set of checks); --step defaults to 1, the library's, not to an automatic step.
    g = add_curve_options(p, batch=True)
    g.add_argument(
        "--k-max", type=int_at_least(2), dest="k_max", metavar="K",
        help="largest k computed (default: every k the method reaches)",
    )
    g.add_argument(
        "--sigma", type=positive_float,
        help=f"Gaussian blur of the diagram, in analysed frames (default: {_defaults.SIGMA:g})",
    )
    p.set_defaults(run=run)
    return p


def run(args, console=None) -> int:
    """Run the ``batch`` subcommand from parsed arguments; returns the exit status.

    Prints the summary line ``N done, N failed, N skipped`` on stdout. Exit status: 0 when no
    take failed, 1 when some did, 2 when the run could not start (bad arguments, no BVH files
    found, Dask or pyarrow missing); the reason is printed on stderr.
    """
    from keyposes.batch import batch
    from keyposes.cli.run import check_locator_joints

    settings = {}
    for name in SETTINGS:
        value = getattr(args, name, None)
        if value is not None:
            settings[name] = value
    try:
        try:
            check_locator_joints(settings.get("rotation_joints"), [settings.get("mode")])
        except UsageError as exc:
            raise ValueError(str(exc)) from None
        summary = batch(
            args.paths,
            args.out,
            recursive=args.recursive,
            scheduler=args.scheduler,
            workers=args.workers,
            quiet=args.quiet,
            max_bytes=args.max_read,
            **settings,
        )
    except (ImportError, TypeError, ValueError, OSError) as exc:
        print(f"keyposes: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(summary, flush=True)
    return summary.exit_status
