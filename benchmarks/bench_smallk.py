"""Small k on long takes: the refined method's C_k against the exact C_k, k = 2..50.

Two takes at N = 10,000 and 30,000: the synthetic smooth curve of ``_curves.py`` (D = 93)
and a real-ish one, the bundled jumps clip (2752 frames, 31 joints) played forward and
backward in turn (no jump at the joins) to N frames, with Gaussian noise of 0.2% of its
extent. The exact C_k (the lazy exact DP, ``method="exact"``, k_max = 50) takes minutes at
30,000 frames and about 7 GB: each is computed once and kept in ``smallk_exact.json`` here
(pass ``--recompute`` to redo them). Prints one table row per take::

    NUMBA_NUM_THREADS=2 python benchmarks/bench_smallk.py            # N = 10,000 and 30,000
    NUMBA_NUM_THREADS=2 python benchmarks/bench_smallk.py --sizes 10000
    python benchmarks/bench_smallk.py --exact-only --sizes 30000     # fill the cache only
    python benchmarks/bench_smallk.py --cached-only                  # no exact run

Targets (issue 10): median ratio <= 1.02, worst <= 1.15.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

import keyposes
from keyposes._prepared import prepare
from keyposes.methods import exact, refined

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _curves import smooth_curve  # noqa: E402

CACHE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "smallk_exact.json")
K_MAX = 50


def jumps_take(n: int, seed: int = 0) -> np.ndarray:
    """The jumps clip's joint positions, forward then backward in turn, to n frames, with
    Gaussian noise of 0.2% of the clip's extent."""
    X = keyposes.curve_from_animation(keyposes.sample("jumps")).positions
    reps = -(-n // X.shape[0])
    tiled = np.concatenate([X if r % 2 == 0 else X[::-1] for r in range(reps)])[:n]
    extent = float(np.ptp(X, axis=0).max())
    rng = np.random.default_rng(seed)
    return tiled + rng.normal(scale=0.002 * extent, size=tiled.shape)


TAKES = {"smooth": smooth_curve, "jumps": jumps_take}


def _load_cache() -> dict:
    if os.path.exists(CACHE):
        with open(CACHE) as f:
            return json.load(f)
    return {}


def exact_errors(name: str, n: int, recompute: bool = False) -> np.ndarray:
    """The exact C_k, k = 0..K_MAX (NaN below 2), from the cache or computed (and cached)."""
    key = f"{name}-{n}"
    cache = _load_cache()
    if key not in cache or recompute:
        X = TAKES[name](n)
        t0 = time.perf_counter()
        sel = exact.run(prepare(X), k_max=K_MAX).selections
        cache = _load_cache()  # another run may have added one meanwhile
        cache[key] = {"errors": [None if not np.isfinite(e) else float(e) for e in sel.errors],
                      "seconds": round(time.perf_counter() - t0, 1)}
        with open(CACHE, "w") as f:
            json.dump(cache, f, indent=1)
    return np.array([np.nan if e is None else e for e in cache[key]["errors"]])


def quality(name: str, n: int, cached_only: bool = False) -> dict:
    """The refined method at k_max = 50 against the exact C_k: ratios and seconds (None
    for the ratios when ``cached_only`` and the exact C_k are not in the cache)."""
    have = f"{name}-{n}" in _load_cache()
    Ce = exact_errors(name, n) if have or not cached_only else None
    X = TAKES[name](n)
    t0 = time.perf_counter()
    sel = refined.refined(X, k_max=K_MAX)
    seconds = time.perf_counter() - t0
    out = {"take": name, "n": n, "step": sel.parameters["step"], "seconds": seconds,
           "median": None, "p90": None, "worst": None, "worst_k": None, "below": None,
           "exact_seconds": None}
    if Ce is None:
        return out
    ks = np.arange(2, K_MAX + 1)
    r = sel.errors[ks] / Ce[ks]
    out.update(median=float(np.median(r)), p90=float(np.percentile(r, 90)),
               worst=float(r.max()), worst_k=int(ks[np.argmax(r)]),
               below=int((r < 1.0 - 1e-9).sum()),
               exact_seconds=_load_cache()[f"{name}-{n}"]["seconds"])
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[10_000, 30_000])
    p.add_argument("--takes", nargs="+", default=list(TAKES), choices=list(TAKES))
    p.add_argument("--exact-only", action="store_true", help="fill the cache, no table")
    p.add_argument("--recompute", action="store_true", help="recompute the exact C_k")
    p.add_argument("--cached-only", action="store_true",
                   help="no exact run: ratios only where the cache has the exact C_k")
    args = p.parse_args(argv)
    if not args.cached_only:
        for n in args.sizes:
            for name in args.takes:
                exact_errors(name, n, args.recompute)
    if args.exact_only:
        return
    threads = os.environ.get("NUMBA_NUM_THREADS", str(os.cpu_count()))
    print(f"# {os.cpu_count()} cores, NUMBA_NUM_THREADS={threads}, load average "
          f"{os.getloadavg()[0]:.1f}; refined(k_max=50) against the exact C_k, k = 2..50\n")
    print("| take | N | step s | refined s | C_k / exact: median | p90 | worst (at k) | "
          "exact s (cached) |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        for name in args.takes:
            q = quality(name, n, args.cached_only)
            if q["median"] is None:
                print(f"| {name} | {n:,} | {q['step']} | {q['seconds']:.1f} | - | - | - | "
                      "not cached |", flush=True)
                continue
            print(f"| {name} | {n:,} | {q['step']} | {q['seconds']:.1f} | {q['median']:.4f} | "
                  f"{q['p90']:.4f} | {q['worst']:.4f} (k={q['worst_k']}) | "
                  f"{q['exact_seconds']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
