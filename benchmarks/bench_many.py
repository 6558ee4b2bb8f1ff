"""Many short windows (issue 23): keyposes.analyze_many against long-mib's published DP.

pytest-benchmark cases (``pytest benchmarks/bench_many.py``): the batch entry on windows of
T = 60 positions and of 92 frames x 22 joints from local quaternions, and the per-window
overhead of the batch entry at T = 60 (its wall time per window less the kernel's own, one
thread).

Side by side with long-mib (Hong et al., SCA 2024; github seokhyeonhong/long-mib,
``preprocess/preprocess_mib.py``), run as a script in a benchmark-only environment that has
torch (never a dependency of keyposes or its tests)::

    python -m venv /work/tools/many/venv
    /work/tools/many/venv/bin/pip install torch==2.13.0 numba scipy tqdm
    PYTHONPATH=src /work/tools/many/venv/bin/python benchmarks/bench_many.py \\
        --longmib path/to/preprocess_mib.py --tables 200 --windows 2000 --theirs 128

``compute_pairwise_dist`` and ``compute_keyframe_scores`` are taken from the file as published
(the two function definitions, executed with torch and ``batch_size`` = 64, tqdm silenced).
``--fixed`` also runs them with one line added (see LONGMIB_FIX) that makes their DP exact.
"""

from __future__ import annotations

import argparse
import ast
import os
import resource
import sys
import time

import numpy as np

import keyposes

T_LONGMIB = 92  # 101-frame windows after 10 context frames (LaFAN1)
J_LAFAN = 22
PARENTS_LAFAN = np.array([-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 12, 11, 14, 15, 16, 11,
                          18, 19, 20])

# long-mib's compute_pairwise_dist leaves E[m, m] = 0 for m >= 1 (its mask is row > col), so
# level m may step from frame m - 1 "with m - 1 inner keys" at no cost, which no set of
# frames does; its backtracking (k >= m) never follows that step. This line masks it.
LONGMIB_FIX = ("        E[:, 0] = e_tab[:, 0]\n",
               "        E[:, 0] = e_tab[:, 0]\n"
               "        E[:, torch.arange(1, T), torch.arange(1, T)] = torch.inf\n")


def longmib_functions(path: str, fixed: bool = False, batch_size: int = 64):
    """long-mib's compute_pairwise_dist and compute_keyframe_scores, from its file."""
    import torch

    src = open(path).read()
    if fixed:
        assert src.count(LONGMIB_FIX[0]) == 1
        src = src.replace(*LONGMIB_FIX)
    tree = ast.parse(src)
    keep = [n for n in tree.body if isinstance(n, ast.FunctionDef)
            and n.name in ("compute_pairwise_dist", "compute_keyframe_scores")]
    ns = {"torch": torch, "tqdm": lambda it, **kw: it, "batch_size": batch_size}
    exec(compile(ast.Module(body=keep, type_ignores=[]), path, "exec"), ns)
    return ns["compute_pairwise_dist"], ns["compute_keyframe_scores"]


def longmib_tables(E: np.ndarray) -> np.ndarray:
    """Tables in long-mib's layout: float32, inf on and below the diagonal, 0 at j = i + 1."""
    B, T, _ = E.shape
    e = E.astype(np.float32)
    low = np.tril_indices(T)
    e[:, low[0], low[1]] = np.inf
    i = np.arange(T - 1)
    e[:, i, i + 1] = 0.0
    return e


def random_tables(rng, B: int, T: int = T_LONGMIB) -> np.ndarray:
    """Uniform random interval errors (float32 values), zero where j - i < 2."""
    return np.triu(rng.random((B, T, T)).astype(np.float32).astype(np.float64), 2)


def skeleton_windows(rng, B: int, T: int = T_LONGMIB, J: int = J_LAFAN):
    """Smooth random local quaternions (B, T, J, 4), root positions (B, T, 3), offsets (J, 3):
    each joint turns about a slowly drifting axis at a slowly varying speed."""
    w = np.cumsum(0.02 * rng.standard_normal((B, T, J, 3)), axis=1)
    w += 0.05 * rng.standard_normal((B, 1, J, 3))
    angle = np.linalg.norm(w, axis=-1, keepdims=True)
    axis = w / np.maximum(angle, 1e-12)
    q = np.concatenate([axis * np.sin(angle / 2), np.cos(angle / 2)], axis=-1)
    root = np.cumsum(0.03 * rng.standard_normal((B, T, 3)), axis=1)
    offsets = 0.15 * rng.standard_normal((J, 3))
    return q, root, offsets


def ours_scores(res, T: int) -> np.ndarray:
    """long-mib's keyframe scores from a ManyAnalysis (k_range = 3..T): counts / (T - 2)."""
    return res.counts / (T - 2)


def compare(args) -> None:
    import torch

    torch.set_num_threads(int(os.environ.get("NUMBA_NUM_THREADS", "2")))
    rng = np.random.default_rng(0)
    T = T_LONGMIB
    import numba

    print(f"load average {os.getloadavg()}; torch {torch.__version__}, threads "
          f"{torch.get_num_threads()}, keyposes threads {numba.get_num_threads()}")

    # 1. The same scores on random tables of its window shape.
    E = random_tables(rng, args.tables)
    e = torch.from_numpy(longmib_tables(E))
    for fixed in ((False, True) if args.fixed else (False,)):
        dist_f, score_f = longmib_functions(args.longmib, fixed)
        t0 = time.process_time()
        theirs = score_f(dist_f(e), e)[:, 9:, 0]
        dt = time.process_time() - t0
        res = keyposes.salient_poses_many(E, objective="sum", k_range=range(3, T + 1))
        ours = ours_scores(res, T)
        same = np.all(np.abs(ours - theirs) < 1e-6, axis=1)
        print(f"random tables, long-mib {'with the fix' if fixed else 'as published'}: "
              f"{same.sum()} of {len(same)} windows give the same scores "
              f"(CPU {dt / len(same) * 1e3:.0f} ms per window)")

    # 2. Speed, error tables included: ours from local quaternions, theirs the DP alone.
    q, root, off = skeleton_windows(rng, args.windows)
    kw = dict(error="skeleton", offsets=off, parents=PARENTS_LAFAN, objective="sum",
              interval="mean", joints="sum", k_range=range(3, T + 1))
    keyposes.analyze_many(q[:4], root_positions=root[:4], **kw)  # compile / load the cache
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    w0, c0 = time.perf_counter(), time.process_time()
    res = keyposes.analyze_many(q, root_positions=root, **kw)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"ours, {args.windows} windows of {T} frames x {J_LAFAN} joints, skeleton tables + "
          f"additive DP + counts: {wall / args.windows * 1e3:.2f} ms wall, "
          f"{cpu / args.windows * 1e3:.2f} ms CPU per window; peak RSS grew "
          f"{(rss - rss0) / 1024:.0f} MB (inputs {q.nbytes / 2**20:.0f} MB)")
    tabs = keyposes.salient_poses_many  # the DP alone on the same tables, for the ratio
    Es = np.stack([keyposes.skeleton_error_table(q[b], root[b], off, PARENTS_LAFAN,
                                                 interval="mean", joints="sum")
                   for b in range(args.theirs)])
    w0, c0 = time.perf_counter(), time.process_time()
    tabs(Es, objective="sum", k_range=range(3, T + 1))
    dp_wall, dp_cpu = ((time.perf_counter() - w0) / args.theirs,
                       (time.process_time() - c0) / args.theirs)
    e = torch.from_numpy(longmib_tables(Es))
    dist_f, score_f = longmib_functions(args.longmib)
    w0, c0 = time.perf_counter(), time.process_time()
    theirs = score_f(dist_f(e), e)[:, 9:, 0]
    lm_wall, lm_cpu = ((time.perf_counter() - w0) / args.theirs,
                       (time.process_time() - c0) / args.theirs)
    same = np.all(np.abs(ours_scores(res, T)[: args.theirs] - theirs) < 1e-6, axis=1).sum()
    print(f"long-mib's DP alone ({args.theirs} windows, batch 64): {lm_wall * 1e3:.1f} ms wall, "
          f"{lm_cpu * 1e3:.1f} ms CPU per window; same scores on {same} of {args.theirs}")
    per_wall, per_cpu = wall / args.windows, cpu / args.windows
    print(f"ratio per window, ours with tables / theirs DP alone: wall "
          f"{lm_wall / per_wall:.1f}x, CPU {lm_cpu / per_cpu:.1f}x; our DP alone "
          f"{dp_wall * 1e6:.0f} us wall "
          f"({lm_wall / dp_wall:.0f}x), {dp_cpu * 1e6:.0f} us CPU ({lm_cpu / dp_cpu:.0f}x)")


# ----------------------------------------------------------------------------------------------
# pytest-benchmark cases
# ----------------------------------------------------------------------------------------------


def test_positions_t60(benchmark):
    X = np.cumsum(np.random.default_rng(1).standard_normal((2000, 60, 66)), axis=1)
    keyposes.analyze_many(X[:4])
    benchmark.pedantic(keyposes.analyze_many, args=(X,), kwargs={"objective": "sum"},
                       rounds=3, warmup_rounds=1)


def test_skeleton_92x22(benchmark):
    q, root, off = skeleton_windows(np.random.default_rng(2), 100)
    kw = dict(error="skeleton", offsets=off, parents=PARENTS_LAFAN, root_positions=root,
              objective="sum", interval="mean", joints="sum")
    keyposes.analyze_many(q[:2], **{**kw, "root_positions": root[:2]})
    benchmark.pedantic(keyposes.analyze_many, args=(q,), kwargs=kw, rounds=3, warmup_rounds=0)


def overhead_per_window(B: int = 4000, T: int = 60, D: int = 66,
                        reps: int = 7) -> tuple[float, float]:
    """(median CPU us per window of analyze_many, of the same call with its kernel call
    stubbed out: everything the batch entry does besides the compiled work, i.e. its
    overhead), one thread, windows of T frames x D columns, the two in alternation."""
    from unittest import mock

    import numba

    import keyposes.many

    numba.set_num_threads(1)
    X = np.cumsum(np.random.default_rng(3).standard_normal((B, T, D)), axis=1)
    keyposes.analyze_many(X[:2])
    full, rest = [], []
    for _ in range(reps):
        t0 = time.process_time()
        keyposes.analyze_many(X)
        full.append(time.process_time() - t0)
        with mock.patch.object(keyposes.many, "run_tasks", lambda *a, **k: []):
            t0 = time.process_time()
            keyposes.analyze_many(X)
            rest.append(time.process_time() - t0)
    return np.median(full) / B * 1e6, np.median(rest) / B * 1e6


def test_overhead_t60():
    full, rest = overhead_per_window()
    print(f"\nanalyze_many at T = 60, D = 66: {full:.1f} us CPU per window, of which "
          f"{rest:.2f} us outside its kernel")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--longmib", help="path to long-mib's preprocess/preprocess_mib.py")
    parser.add_argument("--tables", type=int, default=200)
    parser.add_argument("--windows", type=int, default=25000)
    parser.add_argument("--theirs", type=int, default=128)
    parser.add_argument("--fixed", action="store_true", help="also run long-mib with the fix")
    parser.add_argument("--overhead", action="store_true")
    a = parser.parse_args()
    if a.overhead:
        full, rest = overhead_per_window()
        print(f"analyze_many at T = 60, D = 66: {full:.1f} us CPU per window, of which "
              f"{rest:.2f} us outside its kernel (load {os.getloadavg()})")
    if a.longmib:
        compare(a)
    sys.exit(0)
