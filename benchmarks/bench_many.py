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


def longmib_sets(e: np.ndarray, fixed: bool) -> tuple[np.ndarray, dict]:
    """long-mib's DP transcribed to numpy in its arithmetic (float32 sums, first minimum
    wins), for one table ``e`` in its layout: (scores, {k: its k-set}); ``compare`` checks
    that the scores are its code's, bitwise, before reading the sets."""
    T = e.shape[0]
    E = np.zeros((T, T), np.float32)
    low = np.tril_indices(T, -1)
    E[low] = np.inf
    if fixed:
        E[np.arange(1, T), np.arange(1, T)] = np.inf
    E[0] = e[0]
    for m in range(1, T):
        for j in range(m + 1, T):
            E[m, j] = np.min(E[m - 1, 1:j] + e[1:j, j])
    kf = {}
    for m in range(T - 1):
        for j in range(m + 1, T):
            if m == 0:
                kf[(m, j)] = [0, j]
            else:
                k = int(np.argmin(E[m - 1, m:j] + e[m:j, j])) + m
                kf[(m, j)] = kf[(m - 1, k)] + [j]
    counts = np.zeros(T)
    sets = {}
    for inner in range(1, T - 1):
        sets[inner + 2] = kf[(inner, T - 1)]
        counts[sets[inner + 2]] += 1
    return counts / (T - 2), sets


def near_ties(E: np.ndarray, e32: np.ndarray, theirs: np.ndarray, res, differ, fixed: bool):
    """For the windows whose scores differ: whether the transcription gives long-mib's scores
    (so its sets are long-mib's), and the largest relative excess of long-mib's k-set's sum
    (float64, over the same float32 values) over our optimal C_k."""
    worst, reproduced = 0.0, 0
    for b in differ:
        scores, sets = longmib_sets(e32[b], fixed)
        reproduced += bool(np.array_equal(scores.astype(np.float32), theirs[b]))
        for k, frames in sets.items():
            total = sum(E[b, a, c] for a, c in zip(frames[:-1], frames[1:], strict=True))
            if res.errors[b, k] > 0:
                worst = max(worst, (total - res.errors[b, k]) / res.errors[b, k])
    return reproduced, worst


_FK = []


def fk_windows(q, root, offsets):
    """Joint positions (B, T, 3 J) of skeleton windows by forward kinematics (the skeleton
    kernel's), all windows in one compiled call."""
    if not _FK:
        from numba import njit

        from keyposes._kernels.skeleton import global_positions

        @njit(nogil=True)
        def run(q, root, offsets, parents):
            B, T, J = q.shape[0], q.shape[1], q.shape[2]
            out = np.empty((B, T, 3 * J))
            R = np.empty((J, 3, T))
            for b in range(B):
                global_positions(q[b], root[b], offsets, parents, R)
                for f in range(T):
                    for j in range(J):
                        for c in range(3):
                            out[b, f, 3 * j + c] = R[j, c, f]
            return out

        _FK.append(run)
    return _FK[0](np.ascontiguousarray(q), np.ascontiguousarray(root), offsets, PARENTS_LAFAN)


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
        differ = np.flatnonzero(~same)
        print(f"random tables, long-mib {'with the fix' if fixed else 'as published'}: "
              f"{same.sum()} of {len(same)} windows give the same scores "
              f"(CPU {dt / len(same) * 1e3:.0f} ms per window)")
        if differ.size:
            seen = differ[:20]
            n_rep, worst = near_ties(E, longmib_tables(E), theirs, res, seen, fixed)
            print(f"  of the {differ.size} others ({seen.size} examined), the transcription "
                  f"gives long-mib's scores on {n_rep}; long-mib's sets there cost up to "
                  f"{worst:.2e} (relative) more "
                  f"than our optimum C_k (float32 rounding of its sums is ~6e-8 per addition)")

    # 2. Speed, error tables included: ours from local quaternions, theirs the DP alone.
    q, root, off = skeleton_windows(rng, args.windows)
    kw = dict(error="skeleton", offsets=off, parents=PARENTS_LAFAN, objective="sum",
              interval="mean", joints="sum", k_range=range(3, T + 1))
    keyposes.analyze_many(q[:4], root_positions=root[:4], **kw)  # compile / load the cache
    w0, c0 = time.perf_counter(), time.process_time()
    res = keyposes.analyze_many(q, root_positions=root, **kw)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    print(f"ours, {args.windows} windows of {T} frames x {J_LAFAN} joints, skeleton playback "
          f"tables + additive DP + counts: {wall / args.windows * 1e3:.2f} ms wall, "
          f"{cpu / args.windows * 1e3:.2f} ms CPU per window")
    # The same windows by joint positions (forward kinematics once per frame, then the
    # interpolation error of the 66 coordinates), forward kinematics timed with it.
    fk_windows(q[:2], root[:2], off)
    w0, c0 = time.perf_counter(), time.process_time()
    X = fk_windows(q, root, off)
    keyposes.analyze_many(X, objective="sum", interval="mean", k_range=range(3, T + 1))
    p_wall = (time.perf_counter() - w0) / args.windows
    p_cpu = (time.process_time() - c0) / args.windows
    print(f"ours, the same windows by joint positions (forward kinematics + interpolation "
          f"tables, mean interval error, + DP + counts): {p_wall * 1e3:.2f} ms wall, "
          f"{p_cpu * 1e3:.2f} ms CPU per window")
    J = J_LAFAN
    table, offs = T * T * 8, (T + 1) * T * 2
    work = J * T * 8 * (3 + 4 + 3 + 1 + 4) + J * (T + 1) * 8 + 33 * T * 8
    print(f"per thread: one (T, T) table {table / 1024:.0f} KB, back-pointers {offs / 1024:.0f} "
          f"KB, skeleton scratch {work / 1024:.0f} KB; never B x T x T "
          f"({args.windows * table / 2**20:.0f} MB here)")
    tabs = keyposes.salient_poses_many  # the DP alone on the same tables, for the ratio
    Es = np.stack([keyposes.skeleton_error_table(q[b], root[b], off, PARENTS_LAFAN,
                                                 interval="mean", joints="sum")
                   for b in range(args.theirs)])
    w0, c0 = time.perf_counter(), time.process_time()
    tabs(Es, objective="sum", k_range=range(3, T + 1))
    dp_wall, dp_cpu = ((time.perf_counter() - w0) / args.theirs,
                       (time.process_time() - c0) / args.theirs)
    e = torch.from_numpy(longmib_tables(Es))
    for fixed in ((False, True) if args.fixed else (False,)):
        dist_f, score_f = longmib_functions(args.longmib, fixed)
        w0, c0 = time.perf_counter(), time.process_time()
        theirs = score_f(dist_f(e), e)[:, 9:, 0]
        if not fixed:
            lm_wall, lm_cpu = ((time.perf_counter() - w0) / args.theirs,
                               (time.process_time() - c0) / args.theirs)
            print(f"long-mib's DP alone ({args.theirs} windows, batch 64): "
                  f"{lm_wall * 1e3:.1f} ms wall, {lm_cpu * 1e3:.1f} ms CPU per window")
        same = np.all(np.abs(ours_scores(res, T)[: args.theirs] - theirs) < 1e-6, axis=1)
        print(f"  on these skeleton tables, long-mib {'with the fix' if fixed else 'as published'}"
              f" gives our scores on {same.sum()} of {args.theirs} windows")
    per_wall, per_cpu = wall / args.windows, cpu / args.windows
    print(f"ratio per window, theirs DP alone / ours with skeleton tables: wall "
          f"{lm_wall / per_wall:.1f}x, CPU {lm_cpu / per_cpu:.1f}x; / ours by joint positions: "
          f"wall {lm_wall / p_wall:.0f}x, CPU {lm_cpu / p_cpu:.0f}x; / our DP alone "
          f"({dp_wall * 1e6:.0f} us wall, {dp_cpu * 1e6:.0f} us CPU): wall "
          f"{lm_wall / dp_wall:.0f}x, CPU {lm_cpu / dp_cpu:.0f}x")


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
    if not (a.overhead or a.longmib):
        parser.error("nothing to run: give --longmib PATH (the comparison with long-mib, torch "
                     "needed) and/or --overhead; the pytest-benchmark cases run under pytest")
    if a.overhead:
        full, rest = overhead_per_window()
        print(f"analyze_many at T = 60, D = 66: {full:.1f} us CPU per window, of which "
              f"{rest:.2f} us outside its kernel (load {os.getloadavg()})")
    if a.longmib:
        compare(a)
    sys.exit(0)
