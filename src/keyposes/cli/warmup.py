"""``keyposes warmup``: compile (or load from Numba's cache) the kernels ahead of a first run.

A fresh install compiles each kernel the first time it runs (tens of seconds in all); the
compiled code is cached on disk, so later processes load it in a fraction of a second. This
command runs the default pipeline once on a short piece of the bundled clip: the exact method
(what ``keyposes diagram`` runs up to the automatic limit: its one-thread kernel, and on a
machine with more threads the kernel that takes of ``_lazy.PARALLEL_MIN`` frames or more run)
and the segmented method (beyond it); for the exact method also the lazy DP's kernel with its
rare steps (see ``_lazy.sweep``: the redo that ties and rounded data can need) and its variant
for quiet runs (a hold with noise far below the motion's size, ``_quiet.py``); ``--all`` adds
the banded method, the line error and rotation locators.
"""

from __future__ import annotations

import time

from keyposes.cli.options import Formatter, wrap

EPILOG = """\
examples:
  keyposes warmup          the kernels of the default pipeline
  keyposes warmup --all    every kernel (banded method, line error, rotation locators too)
"""
FRAMES = 80  # enough for every method's small-window settings below
QUIET_FRAMES = 40  # the held start of the quiet-run piece (at least _quiet.QUIET_MIN)


def add_parser(sub):
    p = sub.add_parser(
        "warmup",
        help="compile the kernels ahead of a first run (cached for later runs)",
        description=wrap("Compiles the Numba kernels of the default pipeline, or loads them "
        "from Numba's cache when they are already compiled, so that the first real run starts "
        "at once. Prints what it did and how long it took."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    p.add_argument("--all", action="store_true",
                   help="also the banded method, the line error and rotation locators")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="print nothing on stderr (no progress)")
    p.set_defaults(run=run)
    return p


def pipelines(everything=False):
    """(name, curve settings, analyze settings) of each pipeline to run once."""
    runs = [
        ("exact method", {"mode": "translation"}, {"method": "exact"}),
        ("segmented method", {"mode": "translation"},
         {"method": "segmented", "window": 30}),
        # the error keyposes reduce chooses its keys by (its default --error)
        ("cubic error", {"mode": "translation"}, {"method": "exact", "error": "cubic"}),
    ]
    if everything:
        runs += [
            ("banded method", {"mode": "translation"}, {"method": "banded", "band": 20}),
            ("line error", {"mode": "translation"}, {"method": "exact", "error": "line"}),
            ("rotation locators", {"mode": "both", "rotation_joints": [0, 1, 2]},
             {"method": "exact"}),
        ]
    return runs


def quiet_take(X):
    """X (N, D) whose first QUIET_FRAMES frames hold frame 0 with noise 1e-9 of the motion's
    size: a quiet run, whose entries the exact method bounds by their own Gram matrix."""
    import numpy as np

    held = X.copy()
    noise = np.random.default_rng(0).standard_normal((QUIET_FRAMES, X.shape[1]))
    held[:QUIET_FRAMES] = X[0] + 1e-9 * np.ptp(X) * noise
    return held


def run(args, console):
    import warnings

    from keyposes import analyze, curve_from_animation, sample
    from keyposes._lazy import lazy_salient_poses
    from keyposes._prepared import prepare
    from keyposes._tasks import n_threads

    anim = sample("jumps")
    compiled, seconds = 0, 0.0
    start = time.perf_counter()
    for name, curve_settings, settings in pipelines(args.all):
        with console.phase(f"warming up: {name}") as phase, phase.watch_compiling():
            curve = curve_from_animation(anim, stop=FRAMES, **curve_settings)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a window or band covering the short piece
                analyze(curve, **settings)
            if settings["method"] == "exact":  # and the lazy DP's kernel with the rare steps
                lazy_salient_poses(prepare(curve, error=settings.get("error", "interp")),
                                   full=True)
        compiled += phase.compiled
        seconds += phase.compile_seconds
    moving = curve_from_animation(anim, stop=FRAMES, mode="translation").positions
    held = quiet_take(moving)
    more = [("held poses", held, None)]
    if n_threads() > 1:  # the long takes' kernels (the pipelines above run short ones)
        more += [("long takes", moving, 0), ("long takes, held poses", held, 0)]
    for name, X, parallel_min in more:
        with console.phase(f"warming up: exact method, {name}") as phase, \
                phase.watch_compiling():
            for full in (False, True):
                lazy_salient_poses(prepare(X), parallel_min=parallel_min, full=full)
        compiled += phase.compiled
        seconds += phase.compile_seconds
    total = time.perf_counter() - start
    if compiled:
        report = (f"kernels ready in {total:.1f} s: compiled {compiled} (in {seconds:.1f} s), "
                  "the others loaded from the cache")
    else:
        report = f"kernels ready in {total:.1f} s: all loaded from the cache"
    print(report, flush=True)
    return 0
