"""``keyposes compare FILE``: diagrams of one take under several settings, on one time axis."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

from keyposes.cli.console import Console
from keyposes.cli.errors import UsageError
from keyposes.cli.explain import analysis_failed
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_diagram_options,
    add_input,
    add_output_options,
    positive_float,
    wrap,
)
from keyposes.cli.output import (
    check_outputs,
    csv_number,
    emit,
    run_json,
    save_figures,
    table,
    write_csv,
    write_json,
)
from keyposes.cli.run import (
    Run,
    Settings,
    check_joint,
    check_locator_joints,
    compute,
    load,
    ordinal,
    prepare,
    settings_from,
)

EPILOG = """\
examples:
  keyposes compare walk.bvh --modes translation rotation --plot compare.png
  keyposes compare walk.bvh --sigmas 1 2 4 --json compare.json
  keyposes compare walk.bvh --joint-sets Hips,Head LeftHand,RightHand
"""


def add_parser(sub):
    p = sub.add_parser(
        "compare",
        help="several diagrams of one take stacked on one time axis",
        description=wrap("Diagrams of the same take under two or more settings, one above the "
        "other on one time axis with their spikes marked. Every combination of the lists "
        "given is run; the other options are shared."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    add_input(p)
    g = p.add_argument_group("settings to compare (at least two runs in all)")
    g.add_argument(
        "--modes", nargs="+", choices=("translation", "rotation", "both"), metavar="MODE"
    )
    g.add_argument("--errors", nargs="+", choices=("interp", "line"), metavar="ERROR")
    g.add_argument("--sigmas", nargs="+", type=positive_float, metavar="SIGMA")
    g.add_argument(
        "--joint-sets",
        nargs="+",
        metavar="A,B,...",
        help="comma-separated joint lists, one per run",
    )
    add_curve_options(p)
    add_diagram_options(p)
    add_output_options(p, figures=False)
    # None when not given, so that -m with --modes (and the like) can be refused.
    p.set_defaults(run=run, mode=None, error=None, sigma=None)
    return p


def run(args, console):
    base, combos, joint_sets = _combinations(args)
    check_outputs(args, [args.file])
    anim = load(args.file)
    for js in joint_sets:
        for j in js or ():
            check_joint(anim, j)
    settings = [
        dataclasses.replace(
            base, mode=mode, error=error, sigma=sigma, joints=joint_sets[js],
            # the locators' joints are for the runs that have locators
            rotation_joints=None if mode == "translation" else base.rotation_joints,
        )
        for mode, error, sigma, js in combos
    ]
    curve_cache = {}
    step = _common_step(anim, base, settings, curve_cache, console)
    runs = _analyse_all(args.file, anim, settings, step, curve_cache, console)
    rows = []
    for i, r in enumerate(runs, start=1):
        for row in r.keypose_rows(args.keyposes):
            rows.append((i, r.settings.label(), row["rank"], row["frame"], row["time"],
                         row["saliency"]))
    report = [f"run {i}: {r.settings.label()}" for i, r in enumerate(runs, start=1)]
    report.append(table(
        ["run", "rank", "frame", "time (s)", "saliency"],
        [(r[0], r[2], r[3], r[4], r[5]) for r in rows],
        ["{}", "{}", "{}", "{:.3f}", "{:.5f}"],
    ))
    if args.plot:
        _draw(args, runs, console)
    if args.json:
        obj = {
            "file": str(args.file),
            "frame_time": runs[0].frame_time,
            "runs": [run_json(r, args.keyposes) for r in runs],
        }
        write_json(args.json, obj, console)
    if args.csv:
        write_csv(
            args.csv,
            ["run", "settings", "rank", "frame", "time", "saliency"],
            [(*r[:5], csv_number(r[5])) for r in rows],
            console,
        )
    emit("\n".join(report))
    return 0


def _combinations(args):
    """(base settings, every (mode, error, sigma, joint-set index) to run, the joint sets)."""
    for one, many in (("mode", "modes"), ("error", "errors"), ("sigma", "sigmas")):
        if getattr(args, one) is not None and getattr(args, many):
            raise UsageError(f"--{one} and --{many} both set the {one}; give --{many} only "
                             "(one value per run)")
    for one in ("mode", "error", "sigma"):  # not given: the other commands' defaults
        if getattr(args, one) is None:
            setattr(args, one, getattr(Settings, one))
    base = settings_from(args)
    modes = args.modes or [base.mode]
    errors = args.errors or [base.error]
    sigmas = args.sigmas or [base.sigma]
    if args.joint_sets and args.joints:
        raise UsageError(
            "--joints and --joint-sets both choose the joints; give --joint-sets only "
            "(one comma-separated list per run)"
        )
    check_locator_joints(args.rotation_joints, modes)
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
    return base, combos, joint_sets


def _common_step(anim, base, settings, curve_cache, console):
    """One step for all runs, so that the diagrams share their frames: the given one, or the
    largest of the runs' automatic steps (the dearest run decides)."""
    if base.step is not None:
        return base.step
    silent = Console(True)
    steps = []
    for s in settings:
        trial = dataclasses.replace(s)
        prepare(anim, trial, silent, curve_cache=curve_cache)
        steps.append(trial.step)
    step = max(steps)
    if step > 1:
        console.note(f"analysing every {ordinal(step)} frame to stay quick; "
                     "--step 1 analyses all")
    return step


def _analyse_all(source, anim, settings, step, curve_cache, console):
    runs = []
    done = {}
    for s in settings:
        s.step = step
        curve = prepare(anim, s, console, curve_cache=curve_cache)
        key = (s.mode, s.error, tuple(s.joints or ()), tuple(s.rotation_joints or ()))
        if key in done:
            # Same table and selections, another blur: only the diagram is new.
            from keyposes.diagram import saliency_diagram

            first = done[key]
            try:
                diag = saliency_diagram(first.result.selections, sigma=s.sigma)
            except (ValueError, TypeError, ArithmeticError) as e:
                raise analysis_failed(e, k_option=False) from e
            result = dataclasses.replace(first.result, diagram=diag)
            runs.append(Run(source, anim, s, curve, result, 0.0))
            continue
        done[key] = compute(source, anim, s, curve, console)
        runs.append(done[key])
    return runs


def _draw(args, runs, console):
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
    save_figures([(fig, Path(args.plot))], console)
