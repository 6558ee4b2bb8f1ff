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
(s) straight lines between the default's own keys in joint positions (what C_k measures; not
    a playable animation: bones stretch),
(D) keyposes' default: what ``keyposes reduce -k K`` keeps: the cubic-optimal keys refined
    by ``keyposes.reduce(..., refine=REDUCE_REFINE)`` on the reduction's own error, fitted by
    its defaults (``REDUCE_TANGENTS``, ``ROTATION_FORMS[0]``);

on the bundled clip, a synthetic take (the clip's skeleton moved by smooth random Euler
angles) and any BVH files given with ``--takes`` (benchmarks/README.md says which real takes
the table used and where they come from).

    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py            # clip + synthetic
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --takes a.bvh b.bvh
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --take none --takes a.bvh \
        --global-max 1100     # and the exact optimum of the reduction's own error (short takes)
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
COLUMNS = ("uniform", "Douglas-Peucker", "line-optimal", "cubic-optimal",
           "straight lines (positions)", "default")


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


def default_selection(anim):
    """What ``keyposes reduce`` analyses by default: every joint's position, its default
    selection error, every frame, the exact method."""
    curve = keyposes.curve_from_animation(anim, mode=_defaults.CURVE_MODE)
    error = _defaults.REDUCE_ERROR
    return keyposes.analyze(curve, error=error, method="exact"), error


def default_reduction(anim, keys):
    """What ``keyposes reduce`` makes of the selection's keys: refined, then fitted."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
        return keyposes.reduce(anim, keys, refine=_defaults.REDUCE_REFINE)


def rows_for(anim, name: str):
    """The table rows of one take, the seconds the two selections took, and the default
    selection."""
    n = anim.n_frames
    X = anim.positions.reshape(n, -1)
    t0 = time.perf_counter()
    line = keyposes.analyze(X, method="exact")
    t1 = time.perf_counter()
    default, error = default_selection(anim)
    t2 = time.perf_counter()
    rows = []
    refine = 0.0
    for frac in FRACTIONS:
        k = max(2, round(frac * n))
        sets = [np.unique(np.linspace(0, n - 1, k).round().astype(np.int64)),
                douglas_peucker(X, k), line.keyframes(k), default.keyframes(k)]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
            reds = [keyposes.reduce(anim, keys) for keys in sets]
        t3 = time.process_time()
        own = default_reduction(anim, default.keyframes(k))
        refine += time.process_time() - t3
        cells = [(r.max_error, r.mean_error) for r in reds]
        cells += [(own.linear_max_error, own.linear_mean_error),
                  (own.max_error, own.mean_error)]
        rows.append((name, n, k, frac, anim.size(), cells))
    return rows, {"line": t1 - t0, error: t2 - t1, "refinement CPU (4 k)": refine}, default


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


def table(rows) -> str:
    head = ("| take | k (% of N) | " + " | ".join(COLUMNS) + " |\n|---|---|"
            + "---|" * len(COLUMNS))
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


def verdict(rows) -> str:
    """How often the default has the smallest max, and its mean against the best column."""
    wins = sum(cells[-1][0] <= min(mx for mx, _ in cells) for *_, cells in rows)
    ratio = [cells[-1][1] / min(mean for _, mean in cells) for *_, cells in rows]
    return (f"default has the smallest max error in {wins} of {len(rows)} rows; its mean is "
            f"within {max(ratio):.2f}x of the best column's (worst row)")


def decimate_rows(anim, name: str, npz: Path, selection):
    """Blender Decimate (RATIO) against keyposes' default at equal total keys (keys summed
    over channels; keyposes keys every channel at its k frames): rows of (name, keep,
    decimate keys, its max, mean, keyposes keys, its max, mean)."""
    data = np.load(npz)
    original, decimated = data["original"], data["decimated"]
    mode = str(data["mode"]) if "mode" in data else "RATIO"
    rows = []
    for i, keep in enumerate(data["ratios"]):
        err = np.linalg.norm(decimated[i] - original, axis=-1)
        k = max(2, round(int(data["keys"][i]) / anim.n_channels))
        red = default_reduction(anim, selection.keyframes(k))
        rows.append((name, f"{mode} {keep:g}", int(data["keys"][i]), float(err.max()),
                     float(err.mean()), k * anim.n_channels, red.max_error, red.mean_error))
    return rows


def decimate_table(rows) -> str:
    out = ["| take | Decimate setting | Decimate keys | Decimate max / mean | keyposes keys | "
           "keyposes max / mean |", "|---|---|---|---|---|---|"]
    for name, keep, dk, dmax, dmean, kk, kmax, kmean in rows:
        out.append(f"| {name} | {keep} | {dk} | {dmax:.3g} / {dmean:.3g} | {kk} | "
                   f"{kmax:.3g} / {kmean:.3g} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--take", choices=("jumps", "synthetic", "both", "none"), default="both")
    p.add_argument("--frames", type=int, default=2000, help="synthetic take length")
    p.add_argument("--takes", nargs="*", default=[], metavar="BVH",
                   help="more takes (BVH files) to measure")
    p.add_argument("--global-max", type=int, default=0, metavar="N",
                   help="for takes of at most N frames, also the exact optimum of the "
                        "reduction's own max error over all key sets (O(N^3))")
    p.add_argument("--decimate", metavar="DIR",
                   help="folder of peer_decimate.py results (dec_TAKE*.npz) to compare with")
    args = p.parse_args(argv)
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
          "cells: max / mean "
          "joint-position error, file units (max in % of skeleton height); bold: best")
    for name, anim in takes:
        r, seconds, selection = rows_for(anim, name)
        rows += r
        for npz in sorted(Path(args.decimate or ".").glob(f"dec_{name}*.npz")):
            if args.decimate:
                peer += decimate_rows(anim, name, npz, selection)
        if anim.n_frames <= args.global_max:
            best += global_rows(anim, name, selection)
        print(f"{name}: {anim.n_frames} frames; selection seconds "
              + ", ".join(f"{e} {s:.2f}" for e, s in seconds.items()), flush=True)
    print(table(rows))
    print(verdict(rows))
    if peer:
        print(decimate_table(peer))
    if best:
        print("| take | k (% of N) | exact optimum (max) | default (refined) max | ratio | "
              "table CPU s |\n|---|---|---|---|---|---|")
        print("\n".join(best))


if __name__ == "__main__":
    main()
