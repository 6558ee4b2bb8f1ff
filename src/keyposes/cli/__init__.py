"""The ``keyposes`` command line: from a BVH file to a saliency diagram and its key poses.

Subcommands::

    keyposes diagram FILE      saliency diagram, key-pose table, picture, JSON, CSV
    keyposes select FILE -k K  the Salient Poses keyframe sets for given k, with their errors
    keyposes compare FILE      several diagrams of one take, stacked on one time axis
    keyposes demo              the diagram of the bundled CMU clip, written to this folder
    keyposes batch PATH...     many takes on Dask into one resumable result store

Exit status: 0 on success, 2 for a usage error, 1 for bad input (a missing or malformed file, an
unknown joint, a k out of range). Errors are one line on stderr, never a traceback (set
``KEYPOSES_DEBUG=1`` to see one). Outputs never overwrite the input file; their folders are
created.

Frame numbers printed or written are the file's own frame numbers; times are in seconds from
the file's frame time.

Layout: ``app`` (parser, exit statuses, :func:`main`), ``options`` (shared option groups and
argument types), ``console`` (notes and the progress bar), ``run`` (load, frames, automatic
step, the analysis), ``output`` (output checks, JSON, CSV, pictures) and one module per
subcommand.
"""

from keyposes.cli.app import build_parser, main

__all__ = ["build_parser", "main"]
