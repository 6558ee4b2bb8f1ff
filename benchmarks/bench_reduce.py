"""Keyframe reduction: how close the reduced motion stays, by way of choosing the keys.

For k = 2%, 5%, 10%, 20% of the frames (every frame analysed), the max and mean
joint-position error (file units and % of the skeleton's height) of:

(u) uniformly spaced keys, fitted by keyposes.reduce's defaults,
(d) Douglas-Peucker keys (greedy top-down splitting of the pose curve, time-matched
    distance, at the worst frame of the worst stretch until k keys), same fitter,
(o) the straight-line-optimal keys (Salient Poses, ``error="interp"`` on all joint
    positions: the optimal C_k), same fitter,
(c) the cubic-optimal keys (``error="cubic"`` on all joint positions, ``REDUCE_ERROR``: what
    ``keyposes select --error cubic`` prints, and ``keyposes reduce --refine 0`` keeps), same
    fitter,
and for each seed error of ``--seeds`` (default: ``REDUCE_ERROR`` and the others of
``SEEDS``), the keys that error selects on all joint positions:

(s) straight lines between those keys in joint positions (what C_k measures; not a playable
    animation: bones stretch),
(r) those keys refined by ``keyposes.reduce(..., refine=REDUCE_REFINE)`` on the reduction's own
    error, fitted by its defaults (``REDUCE_TANGENTS``, ``ROTATION_FORMS[0]``); the seed
    ``REDUCE_ERROR``'s is keyposes' default, what ``keyposes reduce -k K`` keeps;

on the bundled clip, a synthetic take (the clip's skeleton moved by smooth random Euler
angles) and any BVH files given with ``--takes`` (benchmarks/README.md says which real takes
the table used and where they come from).

    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py            # clip + synthetic
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --takes a.bvh b.bvh
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --take none --takes a.bvh \
        --global-max 1100     # and the exact optimum of the reduction's own error (short takes)
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --seeds interp cubic --timing 3

Each take's line gives the CPU seconds (and wall) of each seed's selection (the exact DP on
every k) and of its refinement at each k; ``--timing R`` adds the medians of R runs of
``analyze(smooth_curve(2000))`` (bench_core's take, the issue's reference) and of each
seed's selection + one refinement on the synthetic take (N = 2,000) and the clip.
"""

from __future__ import annotations

import argparse
import heapq
import os
import time
import warnings
from pathlib import Path

import numpy as np

import keyposes
from keyposes import _defaults

FRACTIONS = (0.02, 0.05, 0.10, 0.20)
PLAIN = ("uniform", "Douglas-Peucker", "line-optimal", "cubic-optimal")
#: The selection errors the refinement can start from (the table's --seeds default).
SEEDS = ("cubic", "interp", "line")


def seed_order(seeds) -> list[str]:
    """The seeds with REDUCE_ERROR (the default's) first."""
    seeds = list(dict.fromkeys(seeds))
    if _defaults.REDUCE_ERROR in seeds:
        seeds.remove(_defaults.REDUCE_ERROR)
        seeds.insert(0, _defaults.REDUCE_ERROR)
    return seeds


def columns(seeds) -> list[str]:
    out = list(PLAIN)
    for e in seeds:
        tag = "default: " if e == _defaults.REDUCE_ERROR else ""
        out += [f"straight lines ({e} keys)", f"{tag}{e} keys refined"]
    return out


def synthetic_take(n_frames: int = 2000, seed: int = 0):
    """The bundled clip's skeleton moved by smooth random Euler angles (sum of sinusoids,
    slowest cycle ~300 frames) and a wandering root."""
    base = keyposes.sample("jumps")
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)[:, None] / 300.0 * 2 * np.pi
    c = base.motion.shape[1]
    motion = np.zeros((n_frames, c))
    for h in (1, 2, 3):
        amp = rng.normal(0, 25.0 / h, c)
        motion += amp * np.sin(t * rng.uniform(0.5, 1.5, c) * h + rng.uniform(0, 6.3, c))
    motion[:, :3] = base.motion[0, :3] + 10 * np.sin(t * [0.4, 0.3, 0.5])  # root position
    return base.with_motion(motion)


def douglas_peucker(X: np.ndarray, k: int) -> np.ndarray:
    """k keys by greedy top-down splitting: the stretch whose worst frame (distance to the
    linear interpolation in time) is largest is split there, until k keys."""
    n = X.shape[0]

    def worst(a, b):
        if b - a < 2:
            return -1.0, -1
        t = ((np.arange(a + 1, b) - a) / (b - a))[:, None]
        d = np.linalg.norm(X[a + 1 : b] - ((1 - t) * X[a] + t * X[b]), axis=1)
        i = int(np.argmax(d))
        return float(d[i]), a + 1 + i

    keys = {0, n - 1}
    err, f = worst(0, n - 1)
    heap = [(-err, 0, n - 1, f)]
    while len(keys) < k and heap:
        neg, a, b, f = heapq.heappop(heap)
        if f < 0:
            break
        keys.add(f)
        for lo, hi in ((a, f), (f, b)):
            e, g = worst(lo, hi)
            heapq.heappush(heap, (-e, lo, hi, g))
    return np.array(sorted(keys), dtype=np.int64)


def default_selection(anim, error: str | None = None):
    """What ``keyposes reduce`` analyses by default: every joint's position, its default
    selection error (or `error`), every frame, the exact method."""
    curve = keyposes.curve_from_animation(anim, mode=_defaults.CURVE_MODE)
    error = _defaults.REDUCE_ERROR if error is None else error
    return keyposes.analyze(curve, error=error, method="exact"), error


def default_reduction(anim, keys):
    """What ``keyposes reduce`` makes of the selection's keys: refined, then fitted."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
        return keyposes.reduce(anim, keys, refine=_defaults.REDUCE_REFINE)


def rows_for(anim, name: str, seeds):
    """The table rows of one take, the seconds its selections and refinements took (CPU, and
    wall in brackets), and each seed's selection."""
    n = anim.n_frames
    X = anim.positions.reshape(n, -1)
    line = keyposes.analyze(X, method="exact")
    selections, seconds = {}, {}
    for e in seeds:
        c0, w0 = time.process_time(), time.perf_counter()
        selections[e], _ = default_selection(anim, e)
        seconds[f"{e} selection"] = (time.process_time() - c0, time.perf_counter() - w0)
    cubic = selections.get("cubic") or keyposes.analyze(X, error="cubic", method="exact")
    rows = []
    for frac in FRACTIONS:
        k = max(2, round(frac * n))
        sets = [np.unique(np.linspace(0, n - 1, k).round().astype(np.int64)),
                douglas_peucker(X, k), line.keyframes(k), cubic.keyframes(k)]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
            reds = [keyposes.reduce(anim, keys) for keys in sets]
        cells = [(r.max_error, r.mean_error) for r in reds]
        for e in seeds:
            c0, w0 = time.process_time(), time.perf_counter()
            own = default_reduction(anim, selections[e].keyframes(k))
            seconds[f"{e} refine k={k}"] = (time.process_time() - c0,
                                            time.perf_counter() - w0)
            cells += [(own.linear_max_error, own.linear_mean_error),
                      (own.max_error, own.mean_error)]
        rows.append((name, n, k, frac, anim.size(), cells))
    return rows, seconds, selections


def global_rows(anim, name: str, selection) -> list[str]:
    """The exact optimum of the reduction's own max error over all key sets, for each k of
    the table: the error of every interval (broken tangents: it depends on the interval
    alone; O(N^3 (C + J)), so for short takes only), the minimax DP on that table, against
    the default's refined keys."""
    from keyposes._kernels.playback import interval_errors
    from keyposes.reduction.refine import Playback
    from keyposes.reduction.rotations import filtered_channels, quaternion_joints

    n = anim.n_frames
    values = filtered_channels(anim, anim.motion)
    play = Playback(anim, values, quaternion_joints(anim, values), anim.positions)
    a, b = (x.astype(np.int64) for x in np.triu_indices(n, 1))
    emax, esum = np.empty(a.size), np.empty(a.size)
    t0 = time.process_time()
    interval_errors(play.Y, *play.args, a, b, emax, esum)
    seconds = time.process_time() - t0
    E = np.zeros((n, n))
    E[a, b] = emax
    best = keyposes.salient_poses(E)
    out = []
    for frac in FRACTIONS:
        k = max(2, round(frac * n))
        own = default_reduction(anim, selection.keyframes(k))
        out.append(f"| {name} (N = {n}) | {k} ({100 * frac:g}%) | {best.error(k):.4g} | "
                   f"{own.max_error:.4g} | {own.max_error / best.error(k):.3f} | "
                   f"{seconds:.1f} |")
    return out


def table(rows, seeds) -> str:
    cols = columns(seeds)
    head = ("| take | k (% of N) | " + " | ".join(cols) + " |\n|---|---|"
            + "---|" * len(cols))
    out = [head]
    for name, n, k, frac, size, cells in rows:
        best_max = min(mx for mx, _ in cells)
        best_mean = min(mean for _, mean in cells)
        txt = []
        for mx, mean in cells:
            a = f"**{mx:.3g}**" if mx == best_max else f"{mx:.3g}"
            b = f"**{mean:.3g}**" if mean == best_mean else f"{mean:.3g}"
            txt.append(f"{a} / {b} ({100 * mx / size:.2g}%)")
        out.append(f"| {name} (N = {n}) | {k} ({100 * frac:g}%) | " + " | ".join(txt) + " |")
    return "\n".join(out)


def verdict(rows, seeds) -> str:
    """For each seed's refined keys: in how many rows they have the smallest max of the
    issue's columns (uniform, Douglas-Peucker, line-optimal, straight lines between their own
    keys), and of every column (the cubic-optimal keys and the other seeds' refined keys
    too); their mean against the best of those columns' (worst row)."""
    out = []
    plain = len(PLAIN)
    for i, e in enumerate(seeds):
        col = plain + 2 * i + 1
        own = [0, 1, 2, col - 1, col]
        wins = sum(cells[col][0] <= min(cells[j][0] for j in own) for *_, cells in rows)
        every = sum(cells[col][0] <= min(mx for mx, _ in cells) for *_, cells in rows)
        ratio = max(cells[col][1] / min(cells[j][1] for j in own) for *_, cells in rows)
        ratio_all = max(cells[col][1] / min(mean for _, mean in cells) for *_, cells in rows)
        tag = " (the default)" if e == _defaults.REDUCE_ERROR else ""
        out.append(f"{e} keys refined{tag}: the smallest max of the issue's columns in {wins} "
                   f"of {len(rows)} rows, of every column in {every}; its mean within "
                   f"{ratio:.3f}x of the best of the issue's columns (worst row), "
                   f"{ratio_all:.3f}x of every column's")
    for i, e in enumerate(seeds[1:], 1):
        a, b = plain + 1, plain + 2 * i + 1
        lower = sum(cells[b][0] < cells[a][0] for *_, cells in rows)
        higher = sum(cells[b][0] > cells[a][0] for *_, cells in rows)
        worst = max(cells[b][0] / cells[a][0] for *_, cells in rows)
        out.append(f"{e} keys refined against {seeds[0]} keys refined: a smaller max in "
                   f"{lower} rows, a larger one in {higher} (up to {worst:.2f}x)")
    return "\n".join(out)


def decimate_rows(anim, name: str, npz: Path, selections):
    """Blender Decimate (RATIO or ERROR) against each seed's refined keys at equal total keys
    (keys summed over channels; keyposes keys every channel at its k frames): rows of (name,
    setting, decimate keys, its max, mean, keyposes keys, [(max, mean) per seed])."""
    data = np.load(npz)
    original, decimated = data["original"], data["decimated"]
    mode = str(data["mode"]) if "mode" in data else "RATIO"
    rows = []
    for i, keep in enumerate(data["ratios"]):
        err = np.linalg.norm(decimated[i] - original, axis=-1)
        k = max(2, round(int(data["keys"][i]) / anim.n_channels))
        cells = []
        for sel in selections.values():
            red = default_reduction(anim, sel.keyframes(k))
            cells.append((red.max_error, red.mean_error))
        rows.append((name, f"{mode} {keep:g}", int(data["keys"][i]), float(err.max()),
                     float(err.mean()), k * anim.n_channels, cells))
    return rows


def decimate_table(rows, seeds) -> str:
    seeds_head = " | ".join(f"keyposes max / mean ({e} keys refined)" for e in seeds)
    out = ["| take | Decimate setting | Decimate keys | Decimate max / mean | keyposes keys | "
           + seeds_head + " |", "|---|---|---|---|---|" + "---|" * len(seeds)]
    won = [0] * len(seeds)
    for name, keep, dk, dmax, dmean, kk, cells in rows:
        out.append(f"| {name} | {keep} | {dk} | {dmax:.3g} / {dmean:.3g} | {kk} | "
                   + " | ".join(f"{mx:.3g} / {mean:.3g}" for mx, mean in cells) + " |")
        for i, (mx, mean) in enumerate(cells):
            won[i] += mx < dmax and mean < dmean
    out += [f"{e} keys refined: smaller max and mean than Decimate in {w} of {len(rows)} rows"
            for e, w in zip(seeds, won, strict=True)]
    return "\n".join(out)


def _plain(anim, keys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
        return keyposes.reduce(anim, keys)


def _median_seconds(fn, runs: int) -> tuple[float, float]:
    """(CPU, wall) seconds of fn(), medians of `runs` runs after one warm-up."""
    fn()
    cpu, wall = [], []
    for _ in range(runs):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return float(np.median(cpu)), float(np.median(wall))


def timing(takes, seeds, runs: int, n_ref: int = 2000) -> list[str]:
    """The issue's time target: each seed's selection (the exact DP, every k) + one
    refinement (at 5% of the frames) against ``analyze(smooth_curve(2000))``, bench_core's
    take and reference; medians of `runs`, CPU (wall), the reference run between the seeds'
    runs."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from _curves import smooth_curve

    X = smooth_curve(n_ref)
    out = ["| take | what | CPU s | wall s | CPU / reference | wall / reference |",
           "|---|---|---|---|---|---|"]
    for name, anim in takes:
        k = max(2, round(0.05 * anim.n_frames))
        for e in seeds:
            ref = _median_seconds(lambda: keyposes.analyze(X), runs)
            sel = _median_seconds(lambda e=e, a=anim: default_selection(a, e), runs)
            keys = default_selection(anim, e)[0].keyframes(k)
            ref2 = _median_seconds(lambda: keyposes.analyze(X), runs)
            ref = ((ref[0] + ref2[0]) / 2, (ref[1] + ref2[1]) / 2)
            fit = _median_seconds(lambda keys=keys, a=anim: _plain(a, keys), runs)
            red = _median_seconds(lambda keys=keys, a=anim: default_reduction(a, keys), runs)
            refine = (red[0] - fit[0], red[1] - fit[1])
            rows = [(f"analyze(smooth_curve({n_ref})) (reference)", ref),
                    (f"{e} selection (exact, every k)", sel),
                    (f"{e} refinement at k = {k} (reduce with refine - without)", refine),
                    (f"{e} selection + refinement", (sel[0] + refine[0], sel[1] + refine[1]))]
            for what, (c, w) in rows:
                out.append(f"| {name} (N = {anim.n_frames}) | {what} | {c:.3f} | {w:.3f} | "
                           f"{c / ref[0]:.2f} | {w / ref[1]:.2f} |")
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--take", choices=("jumps", "synthetic", "both", "none"), default="both")
    p.add_argument("--frames", type=int, default=2000, help="synthetic take length")
    p.add_argument("--takes", nargs="*", default=[], metavar="BVH",
                   help="more takes (BVH files) to measure")
    p.add_argument("--seeds", nargs="+", choices=SEEDS, default=list(SEEDS[:2]),
                   metavar="ERROR", help=f"selection errors whose keys the refinement starts "
                   f"from, one pair of columns each (of {', '.join(SEEDS)}; default: "
                   f"{' '.join(SEEDS[:2])}; REDUCE_ERROR's is the default's)")
    p.add_argument("--global-max", type=int, default=0, metavar="N",
                   help="for takes of at most N frames, also the exact optimum of the "
                        "reduction's own max error over all key sets (O(N^3))")
    p.add_argument("--decimate", metavar="DIR",
                   help="folder of peer_decimate.py results (dec_TAKE*.npz) to compare with")
    p.add_argument("--timing", type=int, default=0, metavar="RUNS",
                   help="also time each seed's selection + refinement against "
                        "analyze(smooth_curve(2000)) on the clip and the synthetic take, "
                        "medians of RUNS")
    args = p.parse_args(argv)
    seeds = seed_order(args.seeds)
    takes = []
    if args.take in ("jumps", "both"):
        takes.append(("jumps", keyposes.sample("jumps")))
    if args.take in ("synthetic", "both"):
        takes.append(("synthetic", synthetic_take(args.frames)))
    takes += [(Path(path).stem, keyposes.load_bvh(path)) for path in args.takes]
    rows, peer, best = [], [], []
    print(f"load average {os.getloadavg()[0]:.1f}; defaults: keys by error "
          f"{_defaults.REDUCE_ERROR!r} refined within {_defaults.REDUCE_REFINE} frames, "
          f"{_defaults.REDUCE_TANGENTS} tangents, {_defaults.ROTATION_FORMS[0]} rotations; "
          f"seeds {' '.join(seeds)}; cells: max / mean "
          "joint-position error, file units (max in % of skeleton height); bold: best")
    for name, anim in takes:
        r, seconds, selections = rows_for(anim, name, seeds)
        rows += r
        for npz in sorted(Path(args.decimate or ".").glob(f"dec_{name}*.npz")):
            if args.decimate:
                peer += decimate_rows(anim, name, npz, selections)
        if anim.n_frames <= args.global_max:
            best += global_rows(anim, name, selections[seeds[0]])
        print(f"{name}: {anim.n_frames} frames; seconds CPU (wall) "
              + ", ".join(f"{e} {c:.2f} ({w:.2f})" for e, (c, w) in seconds.items()),
              flush=True)
    print(table(rows, seeds))
    print(verdict(rows, seeds))
    if peer:
        print(decimate_table(peer, seeds))
    if best:
        print("| take | k (% of N) | exact optimum (max) | default (refined) max | ratio | "
              "table CPU s |\n|---|---|---|---|---|---|")
        print("\n".join(best))
    if args.timing:
        timed = [(n, a) for n, a in takes if n in ("jumps", "synthetic")]
        print(f"load average {os.getloadavg()[0]:.1f}")
        print("\n".join(timing(timed, seeds, args.timing)))


if __name__ == "__main__":
    main()
