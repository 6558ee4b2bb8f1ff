"""``keyposes diagram FILE``: the saliency diagram, its key poses, picture, JSON and CSV."""

from __future__ import annotations

from keyposes.cli.errors import UsageError
from keyposes.cli.explain import near_ties
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_diagram_options,
    add_input,
    add_output_options,
    wrap,
)
from keyposes.cli.output import (
    check_outputs,
    csv_number,
    emit,
    picture_paths,
    run_json,
    save_figures,
    table,
    title,
    write_csv,
    write_json,
)
from keyposes.cli.run import analyze_take, check_joint, load, settings_from

EPILOG = """\
examples:
  keyposes diagram walk.bvh --plot walk.png
  keyposes diagram walk.bvh -m both -j Hips LeftFoot RightFoot Head --step 2 -n 5 --json out.json
  keyposes diagram walk.bvh --frames 100:800 --sigma 3 --csv keyposes.csv
"""


def add_parser(sub):
    p = sub.add_parser(
        "diagram",
        help="saliency diagram and key poses of a motion file",
        description=wrap("Saliency diagram of a motion: its spikes are the key poses, ranked by "
        "height. Prints the key poses (rank, frame, time, saliency, prominence: how far the "
        "spike rises above the valleys that part it from a higher one); --plot, --json and "
        "--csv write the picture and data."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    add_input(p)
    add_curve_options(p)
    add_diagram_options(p)
    add_output_options(p)
    p.add_argument_group("which joints drive each key pose").add_argument(
        "--joints-table",
        action="store_true",
        help="also print each key pose's three joints (or locators) with the largest share "
        "of the error that makes it necessary (docs/paper.md); the JSON gets every share",
    )
    p.set_defaults(run=run)
    return p


def run(args, console):
    if args.joints_table and args.error != "interp":  # the library refuses it too
        raise UsageError("--joints-table splits the interpolation error of each key pose "
                         f"among the joints; it does not apply to --error {args.error}")
    check_outputs(args, [args.file])
    anim = load(args.file, args.max_read, console)
    return report_diagram(args, anim, args.file, console)


def report_diagram(args, anim, source, console):
    """Analyse ``anim`` and write what ``args`` asks for (shared with ``keyposes demo``)."""
    if args.trail_joint is not None:
        check_joint(anim, args.trail_joint, "--trail-joint joint")
    result = analyze_take(source, anim, settings_from(args), console)
    rows = result.keypose_rows(args.keyposes)
    if not rows and result.moves():  # a still take: the library's warning says why
        n = len(result.curve.frames)
        console.note("the diagram has no spikes besides its ends; " + (
            "try a smaller --sigma" if n > 3 else
            f"with {n} analysed frames the middle one is a keyframe only of the one set of 3, "
            "so it cannot stand out from the ends (analyse more frames)"))
    report = table(
        ["rank", "frame", "time (s)", "saliency", "prominence"],
        [(r["rank"], r["frame"], r["time"], r["saliency"], r["prominence"]) for r in rows],
        ["{}", "{}", "{:.3f}", "{:.5f}", "{:.5f}"],
    )
    ties = near_ties(rows)
    if ties:
        console.note_at_end(ties)
    shares = None
    if args.joints_table and rows:
        shares = _joint_shares(result, args.keyposes, console)
        report += "\n\n" + _shares_table(rows, shares)
    if args.plot:
        _draw(args, result, console)
        if shares is not None:
            _draw_shares(args, rows, shares, console)
    if args.json:
        obj = {"file": str(source), "frame_time": result.frame_time,
               **run_json(result, args.keyposes)}
        if shares is not None:
            obj["joint_shares"] = [
                {"frame": r["frame"], **{name: float(v) for name, v in
                                         zip(shares.names, row, strict=True)}}
                for r, row in zip(rows, shares.shares, strict=True)
            ]
        write_json(args.json, obj, console)
    if args.csv:
        write_csv(
            args.csv,
            ["rank", "frame", "time", "saliency", "prominence", "gap"],
            [(r["rank"], r["frame"], r["time"], csv_number(r["saliency"]),
              csv_number(r["prominence"]), csv_number(r["gap"])) for r in rows],
            console,
        )
    emit(report)
    return 0


def _draw(args, result, console):
    from keyposes import plot

    with console.phase("drawing the pictures", expected=1.5):
        kw = {
            "animation": result.anim,
            "frame_time": result.frame_time,
            "first_frame": result.first_frame,
            "n": args.keyposes,
            "n_poses": min(args.poses, args.keyposes),
            "trail_joint": args.trail_joint,
            "title": title(result),
        }
        figs = [
            (plot.plot_summary(result.result, panels=(name,) if name else tuple(args.panels),
                               **kw), path)
            for name, path in picture_paths(args)
        ]
    save_figures(figs, console)


def _joint_shares(result, n, console):
    """Each key pose's shares per joint and locator (keyposes.joint_shares)."""
    from keyposes.contributions import joint_shares

    curve = result.curve
    names = None
    if curve.positions is not None:
        names = list(result.settings.joints or result.anim.names)
    idx = result.result.diagram.keyposes(n)
    with console.phase("splitting the key poses' errors by joint", expected=1.0):
        return joint_shares(result.result.selections, curve, idx, names=names)


def _shares_table(rows, shares, top=3):
    """rank, frame and the largest shares (name and per cent) of each key pose."""
    body = []
    for i, r in enumerate(rows):
        best = shares.top(i, top)
        cells = [f"{name} {100 * v:.0f}%" for name, v in best]
        body.append((r["rank"], r["frame"], *(cells + [""] * (top - len(cells)))))
    header = ["rank", "frame", *(f"joint {q + 1}" for q in range(top))]
    return "which joints drive each key pose (share of the error its removal adds):\n" + \
        table(header, body, ["{}", "{}"] + ["{}"] * top)


def _draw_shares(args, rows, shares, console):
    """The joints picture beside --plot: PATH-joints.png (same suffix)."""
    from pathlib import Path

    from keyposes.plot._axes import mpl_figure
    from keyposes.plot.joints import plot_joint_shares

    p = Path(args.plot)
    path = p.with_name(f"{p.stem}-joints{p.suffix}")
    with console.phase("drawing the joints picture", expected=0.5):
        fig = mpl_figure()(figsize=(8, 0.45 * len(rows) + 1.6), layout="constrained")
        ax = fig.add_subplot()
        plot_joint_shares(shares, labels=[f"#{r['rank']}  frame {r['frame']}" for r in rows],
                          ax=ax)
        ax.set_title("which joints drive each key pose", fontsize=10, loc="left")
    save_figures([(fig, path)], console)
