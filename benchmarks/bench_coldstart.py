"""What a first use compiles: each scenario in a fresh process with an empty Numba cache.

Every Numba compilation (a cache miss) sends a ``numba:compile`` event; this script records
each one with its dispatcher, its signature and the main thread's CPU seconds spent in it
(exclusive of the compilations nested inside it, i.e. of the callees it compiled first), so
the load of a shared machine moves the figures less than wall-clock time would. A second run
of the same scenario with the cache now filled shows whether everything loads from it.

    python benchmarks/bench_coldstart.py                    # every scenario, a summary each
    python benchmarks/bench_coldstart.py demo --signatures  # the demo, every compilation
    python benchmarks/bench_coldstart.py --list

Scenarios: ``demo`` (the bundled clip as ``keyposes demo`` analyses it: the exact method on
translation, no picture), ``demo-threads`` (the same with the kernel built for Numba's threads,
which takes of ``_lazy.PARALLEL_MIN`` frames or more run), ``table`` (``error_table`` on
positions), ``table-line``, ``table-spheres``, ``dp`` (``salient_poses`` of a table),
``banded``, ``segmented``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time

SCENARIOS = {
    "demo": """
        from keyposes import analyze, curve_from_animation, sample
        analyze(curve_from_animation(sample("jumps")))
    """,
    "demo-threads": """
        from keyposes import curve_from_animation, sample
        from keyposes._lazy import lazy_salient_poses
        from keyposes._prepared import prepare
        # the lazy DP kernel built for two threads (long takes, PARALLEL_MIN frames or more)
        lazy_salient_poses(prepare(curve_from_animation(sample("jumps"))), parallel_min=0)
    """,
    "table": """
        import numpy as np, keyposes
        keyposes.error_table(np.random.default_rng(0).normal(size=(200, 9)))
    """,
    "table-line": """
        import numpy as np, keyposes
        keyposes.error_table(np.random.default_rng(0).normal(size=(200, 9)), error="line")
    """,
    "table-spheres": """
        import numpy as np, keyposes
        rng = np.random.default_rng(0)
        U = rng.normal(size=(200, 3)); U /= np.linalg.norm(U, axis=1)[:, None]
        keyposes.error_table(rng.normal(size=(200, 9)), [U])
    """,
    "dp": """
        import numpy as np, keyposes
        E = keyposes.error_table(np.random.default_rng(0).normal(size=(200, 9)))
        keyposes.salient_poses(E)
    """,
    "banded": """
        import numpy as np, keyposes
        keyposes.analyze(np.cumsum(np.random.default_rng(0).normal(size=(600, 9)), axis=0),
                         method="banded", band=50)
    """,
    "segmented": """
        import numpy as np, keyposes
        keyposes.analyze(np.cumsum(np.random.default_rng(0).normal(size=(600, 9)), axis=0),
                         method="segmented", window=100)
    """,
}

# Runs inside the child: records every compilation, then prints them as JSON on the last line.
CHILD = """
import json, time
from numba.core import event

records, stack = [], []

class Listener(event.Listener):
    def on_start(self, ev):
        d = ev.data["dispatcher"]
        stack.append([f"{d.py_func.__module__}.{d.py_func.__qualname__}", str(ev.data["args"]),
                      time.thread_time(), 0.0])

    def on_end(self, ev):
        name, sig, t0, nested = stack.pop()
        cpu = time.thread_time() - t0
        if stack:
            stack[-1][3] += cpu
        records.append((name, sig, cpu - nested))

t0 = time.perf_counter()
c0 = time.process_time()
with event.install_listener("numba:compile", Listener()):
    exec(compile(CODE, "<scenario>", "exec"))
print(json.dumps({"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0,
                  "compiles": records}))
"""


def run_scenario(name: str, cache_dir: str) -> dict:
    """Run one scenario in a fresh process with ``NUMBA_CACHE_DIR=cache_dir``."""
    code = f"CODE = {textwrap.dedent(SCENARIOS[name])!r}\n" + CHILD
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def summary(result: dict) -> dict:
    """CPU seconds by dispatcher (summed over its signatures) and signature counts."""
    by = {}
    for name, _sig, cpu in result["compiles"]:
        n, s = by.get(name, (0, 0.0))
        by[name] = (n + 1, s + cpu)
    return by


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenarios", nargs="*", help="default: all")
    p.add_argument("--list", action="store_true")
    p.add_argument("--signatures", action="store_true", help="every compilation")
    p.add_argument("--top", type=int, default=12, help="dispatchers shown per scenario")
    args = p.parse_args(argv)
    if args.list:
        print("\n".join(SCENARIOS))
        return 0
    names = args.scenarios or list(SCENARIOS)
    print(f"load average {os.getloadavg()[0]:.1f} at {time.strftime('%H:%M:%S')}")
    for name in names:
        with tempfile.TemporaryDirectory() as cache:
            cold = run_scenario(name, cache)
            warm = run_scenario(name, cache)
        total = sum(c[2] for c in cold["compiles"])
        print(f"\n{name}: cold {cold['wall']:.1f} s wall, {cold['cpu']:.1f} s CPU, "
              f"{len(cold['compiles'])} compilations in {total:.1f} s CPU; second process "
              f"{warm['wall']:.2f} s wall, {len(warm['compiles'])} compilations")
        by = summary(cold)
        for disp, (n, cpu) in sorted(by.items(), key=lambda kv: -kv[1][1])[: args.top]:
            print(f"  {cpu:6.2f} s  {n:2d} sig  {disp}")
        if args.signatures:
            for disp, sig, cpu in cold["compiles"]:
                print(f"    {cpu:6.2f} s  {disp} {sig[:150]}")
    print(f"\nload average {os.getloadavg()[0]:.1f} at {time.strftime('%H:%M:%S')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
