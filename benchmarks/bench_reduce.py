"""Keyframe reduction: how close the reduced motion stays, by way of choosing the keys.

For k = 2%, 5%, 10%, 20% of the frames, the max and mean joint-position error (file units
and % of the skeleton's height) of:

(a) the optimal Salient Poses keyframes with fitted cubics (``keyposes.reduce``),
(b) the same keys with linear in-betweens: of the channels (what a DCC tool's linear keys
    play back, through forward kinematics), and of the joint positions (what C_k measures),
(c) uniformly spaced keys with fitted cubics,
(d) greedy curve simplification (Douglas-Peucker on the pose curve, time-matched distance,
    splitting the worst stretch at its worst frame until k keys) with fitted cubics;

on the bundled clip and on a synthetic take (the clip's skeleton moved by smooth random
Euler angles), plus the fitting time per 1,000 frames x 31 joints against the selection's.

    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py            # both takes, ~1-2 min
    NUMBA_NUM_THREADS=2 python benchmarks/bench_reduce.py --take jumps
"""

from __future__ import annotations

import argparse
import heapq
import os
import time
import warnings

import numpy as np

import keyposes

FRACTIONS = (0.02, 0.05, 0.10, 0.20)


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


def linear_channels_error(anim, keys: np.ndarray) -> np.ndarray:
    """(N, J) joint-position error of linear in-betweens of the (unwrapped) channels."""
    f = np.arange(keys[0], keys[-1] + 1)
    values = anim.motion.copy()
    rot = [i for i, name in enumerate(c for cs in anim.channels for c in cs)
           if name.endswith("rotation")]
    values[:, rot] = np.unwrap(values[:, rot], period=360.0, axis=0)
    lin = np.column_stack([np.interp(f, keys, values[keys, c]) for c in range(values.shape[1])])
    return np.linalg.norm(anim.with_motion(lin).positions - anim.positions[f], axis=-1)


def rows_for(anim, name: str, *, step: int = 1):
    """The table rows of one take (selection on all joint positions, exact method)."""
    n = anim.n_frames
    X = anim.positions.reshape(n, -1)[::step]
    t0 = time.perf_counter()
    res = keyposes.analyze(X, method="exact")
    t_select = time.perf_counter() - t0
    size = anim.size()
    rows = []
    for frac in FRACTIONS:
        k = max(2, round(frac * n / step))
        opt = res.keyframes(k) * step
        opt[-1] = n - 1  # with a step the last analysed frame may stop short of the end
        uni = np.unique(np.linspace(0, n - 1, k).round().astype(np.int64))
        dp = douglas_peucker(anim.positions.reshape(n, -1), k)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
            a = keyposes.reduce(anim, opt)
            c = keyposes.reduce(anim, uni)
            d = keyposes.reduce(anim, dp)
        lin = linear_channels_error(anim, opt)
        cells = [(a.errors.max(), a.errors.mean()), (lin.max(), lin.mean()),
                 (a.linear_errors.max(), a.linear_errors.mean()),
                 (c.errors.max(), c.errors.mean()), (d.errors.max(), d.errors.mean())]
        rows.append((name, n, k, frac, size, cells))
    return rows, t_select


def fit_timing(anim, repeat: int = 5):
    """Median seconds of fit_keys on all channels and of the whole reduce, per 1,000 frames
    x 31 joints, with keys at 5% of the frames."""
    n = anim.n_frames
    keys = np.unique(np.linspace(0, n - 1, max(2, n // 20)).round().astype(np.int64))
    values = anim.motion
    fits, reds = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
        keyposes.reduce(anim, keys)  # warm
        for _ in range(repeat):
            t0 = time.perf_counter()
            keyposes.fit_keys(values, keys)
            t1 = time.perf_counter()
            keyposes.reduce(anim, keys)
            t2 = time.perf_counter()
            fits.append(t1 - t0)
            reds.append(t2 - t1)
    per = 1000.0 / n * 31.0 / anim.n_joints
    return float(np.median(fits)) * per, float(np.median(reds)) * per


def table(rows) -> str:
    head = ("| take | k (% of N) | (a) optimal + cubic | (b) same keys, linear channels | "
            "(b') same keys, linear positions | (c) uniform + cubic | (d) Douglas-Peucker + "
            "cubic |\n|---|---|---|---|---|---|---|")
    out = [head]
    for name, n, k, frac, size, cells in rows:
        txt = [f"{mx:.3g} / {mean:.3g} ({100 * mx / size:.2g}% / {100 * mean / size:.2g}%)"
               for mx, mean in cells]
        out.append(f"| {name} (N = {n}) | {k} ({100 * frac:g}%) | " + " | ".join(txt) + " |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--take", choices=("jumps", "synthetic", "both"), default="both")
    p.add_argument("--frames", type=int, default=2000, help="synthetic take length")
    args = p.parse_args(argv)
    takes = []
    if args.take in ("jumps", "both"):
        takes.append(("jumps", keyposes.sample("jumps")))
    if args.take in ("synthetic", "both"):
        takes.append(("synthetic", synthetic_take(args.frames)))
    rows = []
    print(f"load average {os.getloadavg()[0]:.1f}; cells: max / mean joint-position error, "
          "file units (% of skeleton height)")
    for name, anim in takes:
        r, t_select = rows_for(anim, name)
        rows += r
        fit, red = fit_timing(anim)
        print(f"{name}: selection (analyze, exact, all k) {t_select:.2f} s for {anim.n_frames} "
              f"frames; per 1,000 frames x 31 joints: fit_keys {1e3 * fit:.1f} ms, whole "
              f"reduce (fit + FK + errors) {1e3 * red:.1f} ms")
    print(table(rows))


if __name__ == "__main__":
    main()
