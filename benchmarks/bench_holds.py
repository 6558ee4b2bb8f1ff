"""Held poses and near-holds in the exact method (issue 26): analyze on frames of the bundled
CMU clip (31 joints, translation, every frame) with holds, against as many real frames.

Run: ``pytest benchmarks/bench_holds.py --benchmark-columns=median,min,max`` (wall clock), or
``python benchmarks/bench_holds.py [CASE ...]`` for the CPU seconds of each case (medians of
``ROUNDS`` warm runs, ``KEYPOSES_BENCH_ROUNDS``, default 3; with 1, no warm-up run: for
main's slow cases), ``process_time``: the steadier figure on a shared machine) and the work
counters of the lazy DP. Run it with another checkout first on ``PYTHONPATH`` to compare
(alternating the two in the same minute); say the machine's load (``uptime``).

Target: every case within 2x of ``real3000``, and ``still2000`` no slower than ``real2000``.
"""

import os
import sys
import time

import numpy as np
import pytest

import keyposes

ROUNDS = int(os.environ.get("KEYPOSES_BENCH_ROUNDS", "3"))


def _real():
    X = keyposes.curve_from_animation(keyposes.sample()).positions
    return np.concatenate([X, X[::-1]])  # 5,504 frames, no jump at the seam


def _hold(X, n, at, noise=0.0):
    rng = np.random.default_rng(26)
    return np.repeat(X[at][None], n, axis=0) + noise * rng.standard_normal((n, X.shape[1]))


def cases():
    """{name: (N, D) positions}: the issue's rows, a hold at the end, and holds with 1e-6
    noise in the middle and at the end."""
    X = _real()
    return {
        "real3000": X[:3000],
        "hold1500+real1500": np.concatenate([_hold(X, 1500, 0), X[:1500]]),
        "hold1500(1e-6)+real1500": np.concatenate([_hold(X, 1500, 0, 1e-6), X[:1500]]),
        "hold1500(1e-3)+real1500": np.concatenate([_hold(X, 1500, 0, 1e-3), X[:1500]]),
        "real1000+hold1000+real1000": np.concatenate([X[:1000], _hold(X, 1000, 999),
                                                      X[1000:2000]]),
        "real1500+hold1500": np.concatenate([X[:1500], _hold(X, 1500, 1499)]),
        "real1000+hold1000(1e-6)+real1000": np.concatenate([X[:1000],
                                                            _hold(X, 1000, 999, 1e-6),
                                                            X[1000:2000]]),
        "real1500+hold1500(1e-6)": np.concatenate([X[:1500], _hold(X, 1500, 1499, 1e-6)]),
        "still2000": _hold(X, 2000, 0),
        "real2000": X[:2000],
    }


def _run(Y):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (a still take warns that every C_k is 0)
        return keyposes.analyze(Y, method="exact")


@pytest.fixture(scope="module")
def data():
    _run(keyposes.curve_from_animation(keyposes.sample()).positions[:200])  # compile
    return cases()


@pytest.mark.parametrize("name", list(cases()))
def test_holds(benchmark, data, name):
    benchmark.pedantic(_run, args=(data[name],), rounds=ROUNDS, warmup_rounds=1)


def main(names):
    data = cases()
    _run(data["real3000"][:200])
    for name in names or list(data):
        if ROUNDS > 1:
            _run(data[name])  # warm (a redo compiles the full kernel once)
        cpu = []
        for _ in range(ROUNDS):
            t0 = time.process_time()
            res = _run(data[name])
            cpu.append(time.process_time() - t0)
        stats = getattr(res.selections, "stats", {})
        runs = ", ".join(f"{c:.3f}" for c in cpu)
        print(f"{name:28s} cpu median {np.median(cpu):7.3f} s (runs {runs})  triples "
              f"{stats.get('triples', 0):.3g} visits {stats.get('visits', 0):.3g}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
