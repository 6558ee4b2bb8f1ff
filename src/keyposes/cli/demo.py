"""``keyposes demo``: the diagram of the bundled CMU clip, written to this folder."""

from __future__ import annotations

from keyposes.cli.diagram import report_diagram
from keyposes.cli.errors import InputError
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_diagram_options,
    add_output_options,
    wrap,
)
from keyposes.cli.output import check_outputs, has_matplotlib

PLOT = "keyposes-demo.png"
EPILOG = f"""\
examples:
  keyposes demo                   writes {PLOT} into the current folder
  keyposes demo --plot demo.svg --json demo.json
"""


def add_parser(sub):
    p = sub.add_parser(
        "demo",
        help=f"diagram of the bundled CMU clip, written to ./{PLOT}",
        description=wrap("Runs 'keyposes diagram' on the bundled CMU motion-capture clip (jumps) "
        f"and writes the picture to {PLOT} in the current folder."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    add_curve_options(p)
    add_diagram_options(p)
    add_output_options(p, plot_default=PLOT)
    p.set_defaults(run=run, joints_table=False)  # diagram's report reads it
    return p


def run(args, console):
    from keyposes import sample

    if args.plot == PLOT and not has_matplotlib():  # its picture, not one asked for
        raise InputError('keyposes demo draws a picture, and pictures need matplotlib: pip '
                         'install "keyposes[plot]" (the README\'s demo command installs it)')
    check_outputs(args, [])
    anim = sample("jumps")
    code = report_diagram(args, anim, "keyposes sample 'jumps' (CMU)", console)
    if console.compiled:  # a first run: say why it was slow, and what makes the next quick
        n = console.compiled
        kernels, they = ("1 kernel", "it is") if n == 1 else (f"{n} kernels", "they are")
        console.note_at_end(
            f"this first run compiled {kernels} in {console.compile_seconds:.0f} s; {they} "
            "cached now, so the next run starts at once ('keyposes warmup --all' compiles the "
            "long-take methods' kernels too)")
    return code
