"""``keyposes compare FILE``: diagrams of one take under several settings, on one time axis."""

from __future__ import annotations

import dataclasses
import itertools
import warnings
from pathlib import Path

from keyposes import values
from keyposes._defaults import TAKES_AXIS, WEIGHTINGS
from keyposes.cli.console import Console
from keyposes.cli.errors import UsageError
from keyposes.cli.explain import analysis_failed, ordinal
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_diagram_options,
    add_output_options,
    add_read_limit,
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
    prepare,
    settings_from,
)

EPILOG = """\
examples:
  keyposes compare walk.bvh --modes translation rotation --plot compare.png
  keyposes compare walk.bvh --weightings uniform gain
  keyposes compare walk1.bvh walk2.bvh run.bvh --step 4
  keyposes compare --store results/ --nearest walk1.bvh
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
    p.add_argument("files", metavar="FILE", nargs="*",
                   help="motion file(s): one take under several settings, or several takes "
                   "under one (.bvh or .bvh.gz)")
    add_read_limit(p)
    g = p.add_argument_group("settings to compare (at least two runs in all)")
    g.add_argument(
        "--modes", nargs="+", choices=("translation", "rotation", "both"), metavar="MODE"
    )
    g.add_argument("--errors", nargs="+", choices=values.ERRORS, metavar="ERROR")
    g.add_argument("--sigmas", nargs="+", type=positive_float, metavar="SIGMA")
    g.add_argument("--weightings", nargs="+", choices=WEIGHTINGS, metavar="WEIGHTING",
                   help="uniform and/or gain (docs/paper.md)")
    g.add_argument(
        "--joint-sets",
        nargs="+",
        metavar="A,B,...",
        help="comma-separated joint lists, one per run",
    )
    add_curve_options(p)
    add_diagram_options(p)
    add_output_options(p, figures=False)
    t = p.add_argument_group("comparing takes (diagram distances: docs/paper.md)")
    t.add_argument("--axis", choices=("normalized", "seconds"), default=TAKES_AXIS,
                   help="common time axis of takes of different length: a fraction of each "
                   "take, or seconds")
    t.add_argument("--store", metavar="DIR",
                   help="a batch store (keyposes batch): list the takes nearest to --nearest")
    t.add_argument("--nearest", metavar="TAKE",
                   help="the store's take to compare with the others (its path, or a "
                   "unique end of it)")
    # None when not given, so that -m with --modes (and the like) can be refused.
    p.set_defaults(run=run, mode=None, error=None, sigma=None, weighting=None)
    return p


def run(args, console):
    if args.store or args.nearest:
        return run_store(args, console)
    if not args.files:
        raise UsageError("compare needs a motion file (or several), or --store and --nearest")
    if len(args.files) > 1:
        return run_takes(args, console)
    args.file = args.files[0]
    base, combos, joint_sets = _combinations(args)
    check_outputs(args, [args.file])
    anim = load(args.file, args.max_read, console)
    for js in joint_sets:
        for j in js or ():
            check_joint(anim, j)
    settings = [
        dataclasses.replace(
            base, mode=mode, error=error, sigma=sigma, weighting=weighting,
            joints=joint_sets[js],
            # the locators' joints are for the runs that have locators
            rotation_joints=None if mode == "translation" else base.rotation_joints,
        )
        for mode, error, sigma, weighting, js in combos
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
    distances = _distances([r.result for r in runs], "frames")
    report.append("diagram distances (earth mover's, in analysed frames):\n"
                  + _matrix(distances))
    if args.plot:
        _draw(args, runs, console)
    if args.json:
        obj = {
            "file": str(args.file),
            "frame_time": runs[0].frame_time,
            "runs": [run_json(r, args.keyposes) for r in runs],
            "distances": distances.tolist(),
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
    for one, many in (("mode", "modes"), ("error", "errors"), ("sigma", "sigmas"),
                      ("weighting", "weightings")):
        if getattr(args, one) is not None and getattr(args, many):
            raise UsageError(f"--{one} and --{many} both set the {one}; give --{many} only "
                             "(one value per run)")
    for one in ("mode", "error", "sigma", "weighting"):  # not given: the defaults
        if getattr(args, one) is None:
            setattr(args, one, getattr(Settings, one))
    base = settings_from(args)
    modes = args.modes or [base.mode]
    errors = args.errors or [base.error]
    sigmas = args.sigmas or [base.sigma]
    weightings = args.weightings or [base.weighting]
    if args.joint_sets and args.joints:
        raise UsageError(
            "--joints and --joint-sets both choose the joints; give --joint-sets only "
            "(one comma-separated list per run)"
        )
    check_locator_joints(args.rotation_joints, modes)
    positional = [e for e in errors if not values.get(e).spheres]
    if positional and set(modes) != {"translation"}:  # every combination is run
        what = "--errors" if args.errors else "--error"
        raise UsageError(f"{what} {positional[0]} works on joint positions only, and compare "
                         "runs every combination of its settings: use it with translation "
                         "only (--modes translation, the default), or compare the "
                         f"{positional[0]} error in its own command")
    if args.joint_sets:
        joint_sets = [[j for j in s.split(",") if j] or None for s in args.joint_sets]
    else:
        joint_sets = [base.joints]
    combos = list(itertools.product(modes, errors, sigmas, weightings,
                                    range(len(joint_sets))))
    if len(combos) < 2:
        raise UsageError(
            "compare needs at least two settings, e.g. --modes translation rotation "
            "or --sigmas 1 4, or two or more files"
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
            source = {}
            if s.weighting == "gain":  # the entries it needs: from the table, or the curve
                source = ({"table": first.result.table} if first.result.table is not None
                          else {"curve": curve})
                if "curve" in source and s.error != "interp":
                    raise UsageError(f"--weightings gain with --error {s.error} needs the "
                                     "exact method (--method exact)")
            try:
                diag = saliency_diagram(first.result.selections, sigma=s.sigma,
                                        weighting=s.weighting, **source)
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


def _distances(results, axis, frame_times=None):
    """The matrix of diagram distances between results (symmetric, zero diagonal)."""
    import numpy as np

    from keyposes.distance import diagram_distance

    n = len(results)
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            ft = None if frame_times is None else (frame_times[i], frame_times[j])
            D[i, j] = D[j, i] = diagram_distance(results[i], results[j], axis=axis,
                                                 frame_time=ft)
    return D


def _matrix(D, fmt="{:.4g}"):
    n = D.shape[0]
    return table(["", *(str(j + 1) for j in range(n))],
                 [(i + 1, *D[i]) for i in range(n)], ["{}"] + [fmt] * n)


def run_takes(args, console):
    """Several takes under one setting: each one's key poses, the distance matrix between
    their diagrams, and which key pose of the first matches which of each other."""
    from keyposes.distance import match_keyposes

    for many in ("modes", "errors", "sigmas", "weightings", "joint_sets"):
        if getattr(args, many):
            raise UsageError(f"--{many.replace('_', '-')} compares settings of one take; with "
                             "several files give one setting for all (e.g. -m rotation)")
    for one in ("mode", "error", "sigma", "weighting"):
        if getattr(args, one) is None:
            setattr(args, one, getattr(Settings, one))
    check_outputs(args, list(args.files))
    if args.plot:
        raise UsageError("--plot draws one take's settings; with several files use --json")
    runs = []
    for i, path in enumerate(args.files, start=1):
        # What the library says of one take (a still take, a header's frame count) names it.
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            anim = load(path, args.max_read, console)
            settings = settings_from(args)
            runs.append(compute(path, anim, settings, prepare(anim, settings, console),
                                console))
        for w in said:
            warnings.warn(f"take {i} ({path}): {w.message}", w.category, stacklevel=1)
    if args.axis == "seconds":
        D = _distances([r.result for r in runs], "seconds", [r.frame_time for r in runs])
        unit = "seconds"
    else:
        D = _distances([r.result for r in runs], "normalized")
        unit = "fractions of each take"
    report = [f"take {i}: {r.source} ({r.frames.size} frames analysed)"
              for i, r in enumerate(runs, start=1)]
    report.append(f"diagram distances (earth mover's, in {unit}):\n" + _matrix(D))
    matches = []
    for j, other in enumerate(runs[1:], start=2):
        ft = (runs[0].frame_time, other.frame_time) if args.axis == "seconds" else None
        m = match_keyposes(runs[0].result, other.result, n=args.keyposes, axis=args.axis,
                           frame_time=ft)
        pairs = [(int(runs[0].frames[a]), int(other.frames[b]), float(o))
                 for (a, b), o in zip(m.pairs, m.offsets, strict=True)]
        matches.append({"take": j, "pairs": pairs})
        report.append(f"key poses of take 1 matched to take {j} (frame, frame, offset in "
                      f"{unit}):\n" + (table(["take 1", f"take {j}", "offset"], pairs,
                                              ["{}", "{}", "{:+.4f}"])
                                        if pairs else "  none within the largest offset"))
    if args.json:
        obj = {"files": [str(f) for f in args.files], "axis": args.axis,
               "runs": [run_json(r, args.keyposes) for r in runs],
               "distances": D.tolist(), "matches": matches}
        write_json(args.json, obj, console)
    if args.csv:
        write_csv(args.csv, ["take", "other", "distance"],
                  [(i + 1, j + 1, csv_number(D[i, j])) for i in range(len(runs))
                   for j in range(len(runs)) if i != j], console)
    emit("\n".join(report))
    return 0


def run_store(args, console):
    """The takes of a batch store nearest to one of them."""
    from keyposes.distance import nearest_takes

    if not (args.store and args.nearest):
        raise UsageError("--store and --nearest go together: the store, and the take to "
                         "compare with its other takes")
    if args.files:
        raise UsageError("--store compares the takes of a store; give no FILE with it")
    from keyposes.batch.results import load_batch
    from keyposes.batch.store import Store
    from keyposes.cli.errors import InputError

    if not Store.holds_store(args.store):
        raise InputError(f"--store must be a keyposes batch store, got {str(args.store)!r}, "
                         f"which is not one; create one with 'keyposes batch FILES --out "
                         f"{args.store}'")
    try:
        results = load_batch(args.store)
        near = nearest_takes(results, args.nearest, n=args.keyposes, axis=args.axis)
    except (ValueError, TypeError, OSError) as e:
        raise InputError(str(e).splitlines()[0]) from e
    if not near:  # the store holds that one take only
        raise InputError(f"the store {args.store} holds one take, {args.nearest}: there is no "
                         "other take to compare it with")
    unit = "seconds" if args.axis == "seconds" else "fractions of each take"
    report = table(["rank", "take", "distance"],
                   [(i + 1, k, d) for i, (k, d) in enumerate(near)], ["{}", "{}", "{:.4g}"])
    if args.json:
        write_json(args.json, {"store": str(args.store), "take": args.nearest,
                               "axis": args.axis,
                               "nearest": [{"take": k, "distance": d} for k, d in near]},
                   console)
    emit(f"takes nearest to {args.nearest} (earth mover's distance, in {unit}):\n" + report)
    return 0
