"""Long-take benchmarks: scaling of the long-take methods (segmented, banded, and what
``method="auto"`` runs beyond the exact limit: the refined method), and the quality of the
first two against the exact method.

pytest-benchmark (timings, small set; ``KEYPOSES_BENCH_FULL=1`` adds N = 30,000 and 100,000)::

    pytest benchmarks/bench_longtake.py --benchmark-columns=median,min,max

The table of benchmarks/README.md (each scaling case in a fresh process, for its peak RSS)::

    python benchmarks/bench_longtake.py            # N = 10,000, 30,000, 100,000 (median of
                                                   # 3 fresh processes each); quality
    python benchmarks/bench_longtake.py --quick    # N = 10,000 and 20,000; quality at 2,000
    python benchmarks/bench_longtake.py --split    # banded: table / bounds / DP, kernels alone
    python benchmarks/bench_longtake.py --methods auto --sizes 30000 60000 100000 --no-quality
                                                   # analyze(X) as is (refined beyond 20,000)
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np
import pytest

import keyposes
from keyposes._defaults import BAND as DEFAULT_BAND
from keyposes._defaults import WINDOW as DEFAULT_WINDOW

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _curves import smooth_curve  # noqa: E402

FULL = os.environ.get("KEYPOSES_BENCH_FULL") == "1"


def _run(method, X, **kw):
    if method == "segmented":
        kw.setdefault("window", DEFAULT_WINDOW)
    if method == "banded":
        kw.setdefault("band", DEFAULT_BAND)
    return keyposes.analyze(X, method=method, **kw)


@pytest.fixture(scope="module", autouse=True)
def warm_jit():
    X = smooth_curve(400)
    _run("segmented", X, window=100)
    _run("banded", X, band=50)


SIZES = [10_000] + ([30_000, 100_000] if FULL else [])


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("method", ["segmented", "banded", "auto"])
def test_scaling(benchmark, method, n):
    """Whole analysis (selections for every k + diagram); targets: 100,000 frames <= 60 s
    (segmented, banded; issue 5), <= 10 s for auto, i.e. the refined method (issue 25)."""
    if method == "auto" and n <= 20_000:
        pytest.skip("auto runs the exact method up to 20,000 frames")
    X = smooth_curve(n)
    res = benchmark.pedantic(_run, args=(method, X), rounds=1, iterations=1, warmup_rounds=0)
    assert res.method == ("refined" if method == "auto" else method)


@pytest.mark.parametrize("n", [2000])
def test_quality(benchmark, n):
    """Segmented vs exact at the default window: median C_k ratio <= 1.03 and diagram
    correlation >= 0.95 (issue 5's targets; 1.000 and 0.968 measured); every certified k of
    the banded method equals the exact one. All numbers go to the benchmark's extra_info."""
    q = benchmark.pedantic(quality, args=(n,), rounds=1, iterations=1)
    benchmark.extra_info.update(q)
    assert q["seg_median"] <= 1.03
    assert q["seg_corr"] >= 0.95
    assert q["band_corr"] >= 0.95
    assert q["band_cert_equal"]


# ----------------------------------------------------------------------------- the table


def _ratios(approx, exact, ks):
    """C_k(approx) / C_k(exact) over ks; 1 where both are 0."""
    a, e = approx[ks], exact[ks]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(e > 0, a / e, np.where(a > 0, np.inf, 1.0))
    return r


def quality(n, window=DEFAULT_WINDOW, band=DEFAULT_BAND, seed=0):
    """Quality numbers of both long-take methods against the exact method at N = n."""
    X = smooth_curve(n, seed=seed)
    ex = _run("exact", X)
    sg = _run("segmented", X, window=window)
    bsel = keyposes.banded(X, band=band, k_max=n, uncertified=True)  # every k of the band
    bd = keyposes.Analysis(None, bsel, keyposes.saliency_diagram(bsel), np.arange(n), "banded")
    Ce = ex.selections.errors
    ks = sg.selections.ks
    r = _ratios(sg.selections.errors, Ce, ks)
    kb = bd.selections.ks
    rb = _ratios(bd.selections.errors, Ce, kb)
    cert = np.flatnonzero(bd.selections.certified)
    cert_ok = all(
        bd.selections.errors[k] == Ce[k]
        or abs(bd.selections.errors[k] - Ce[k]) <= 1e-9 * max(Ce[k], 1.0)
        for k in cert
    )
    ex_d = ex.diagram.values
    off_cuts = np.ones(n, dtype=bool)  # frames farther than 4 sigma from an inner cut
    for c in sg.selections.cuts[1:-1]:
        off_cuts[max(c - 8, 0) : c + 9] = False
    return {
        "n": n,
        "window": window,
        "band": band,
        "segments": int(sg.selections.cuts.size - 1),
        "seg_k_from": int(ks[0]),
        "seg_median": float(np.median(r)),
        "seg_p90": float(np.percentile(r, 90)),
        "seg_worst": float(r.max()),
        "seg_best": float(r.min()),
        "seg_corr": float(np.corrcoef(sg.diagram.values, ex_d)[0, 1]),
        "seg_corr_off_cuts": float(np.corrcoef(sg.diagram.values[off_cuts], ex_d[off_cuts])[0, 1]),
        "band_k_from": int(kb[0]),
        "band_cert_frac": float(cert.size / (n - 1)),  # of k = 2..N
        "band_cert_from": int(cert[0]) if cert.size else None,
        "band_cert_equal": bool(cert_ok),
        "band_worst": float(rb.max()),
        "band_corr": float(np.corrcoef(bd.diagram.values, ex_d)[0, 1]),
    }


def _scale_case(method, n):
    """One scaling case in this process: wall and CPU time (warm JIT), peak RSS."""
    if method == "auto":  # warm the refined method's kernels (auto: exact on small takes)
        keyposes.analyze(smooth_curve(4000), method="refined")
    else:
        _run(method, smooth_curve(400), window=100, band=50)
    X = smooth_curve(n)
    c0, t0 = time.process_time(), time.perf_counter()
    res = _run(method, X)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # MB (Linux: KiB)
    sel = res.selections
    ks = sel.ks
    cuts = getattr(sel, "cuts", None)
    return {"method": res.method, "n": n, "seconds": dt, "cpu": cpu, "peak_rss_mb": rss,
            "k_from": int(ks[0]), "k_to": int(ks[-1]), "load": os.getloadavg()[0],
            "certified": int(sel.certified.sum()),
            "segments": int(cuts.size - 1) if cuts is not None else None}


def banded_split(n, band=DEFAULT_BAND):
    """Seconds of the banded method's stages at N = n (kernels alone, one piece, no
    diagram): band table, block bounds + reach, DP over the default k range."""
    from keyposes._defaults import BANDED_K_MAX
    from keyposes._kernels import band as kb
    from keyposes._prepared import prepare
    from keyposes.methods.banded import CERT_RTOL, LEVELS_PER_STEP

    parts = prepare(smooth_curve(n), None, None, "interp", 0.0)
    t0 = time.perf_counter()
    Ec = parts.band_table(band)
    t1 = time.perf_counter()
    cap = float(kb.band_lower_bound(Ec, band)) * (1.0 - CERT_RTOL)
    reach = kb.band_reach(Ec, 0, n, band, cap)
    Emin, Emax, Tail = kb.band_block_bounds(Ec, 0, n, band)
    t2 = time.perf_counter()
    m_max = min(n, max(BANDED_K_MAX, 6 * (-(-(n - 1) // band) + 1)))
    prev = np.full(n, np.inf)
    prev[0] = 0.0
    off = np.zeros((m_max + 1, n), dtype=np.uint16)
    C = np.full(m_max + 1, np.nan)
    steps = 0
    for m0 in range(2, m_max + 1, LEVELS_PER_STEP):
        steps += kb.band_dp(Ec, 0, n, band, m0, min(m0 + LEVELS_PER_STEP, m_max + 1), m_max,
                             cap, reach, Emin, Emax, Tail, prev, C, off)
    t3 = time.perf_counter()
    return {"n": n, "table": t1 - t0, "bounds": t2 - t1, "dp": t3 - t2, "scanned": steps}


def _scale_in_subprocess(method, n, repeat=1):
    """The case in ``repeat`` fresh processes: median seconds, largest peak RSS."""
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, __file__, "--case", method, str(n)],
                             check=True, capture_output=True, text=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    r = dict(runs[0])
    r["seconds"] = float(np.median([x["seconds"] for x in runs]))
    r["cpu"] = float(np.median([x["cpu"] for x in runs]))
    r["load"] = float(np.median([x["load"] for x in runs]))
    r["peak_rss_mb"] = max(x["peak_rss_mb"] for x in runs)
    return r


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--case", nargs=2, metavar=("METHOD", "N"))
    p.add_argument("--no-scaling", action="store_true")
    p.add_argument("--no-quality", action="store_true")
    p.add_argument("--split", action="store_true", help="banded stages only")
    p.add_argument("--repeat", type=int, default=3,
                   help="fresh processes per scaling case; the median time is shown")
    p.add_argument("--methods", nargs="+", default=["segmented", "banded"],
                   choices=["segmented", "banded", "auto"])
    p.add_argument("--sizes", type=int, nargs="+", help="frames (default by --quick)")
    args = p.parse_args(argv)
    if args.case:
        print(json.dumps(_scale_case(args.case[0], int(args.case[1]))))
        return
    sizes = args.sizes or ([10_000, 20_000] if args.quick else [10_000, 30_000, 100_000])
    threads = os.environ.get("NUMBA_NUM_THREADS", str(os.cpu_count()))
    print(f"# {os.cpu_count()} cores, NUMBA_NUM_THREADS={threads}, D = 93 smooth curve; "
          f"scaling: median of {args.repeat} fresh processes\n")
    if args.split:
        _run("banded", smooth_curve(400), band=50)
        print("| N | band table s | block bounds + reach s | DP s | predecessors scanned |")
        print("|---|---|---|---|---|")
        for n in sizes:
            r = banded_split(n)
            print(f"| {n:,} | {r['table']:.2f} | {r['bounds']:.2f} | {r['dp']:.2f} | "
                  f"{r['scanned']:.3g} |", flush=True)
        return
    if not args.no_scaling:
        print("| method | N | wall s | CPU s | load | peak RSS MB | k range | certified k | "
              "segments |")
        print("|---|---|---|---|---|---|---|---|---|")
        for method in args.methods:
            prev = None
            for n in sizes:
                r = _scale_in_subprocess(method, n, args.repeat)
                ratio = ""
                if prev is not None:
                    per2 = (r['seconds'] / prev['seconds']) ** (np.log(2) / np.log(n / prev['n']))
                    ratio = f" (t(2N)/t(N) = {per2:.2f})"
                print(f"| {r['method']} | {n:,} | {r['seconds']:.1f}{ratio} | "
                      f"{r['cpu']:.1f} | {r['load']:.1f} | "
                      f"{r['peak_rss_mb']:.0f} | {r['k_from']}..{r['k_to']} | "
                      f"{r['certified']} | {r['segments'] or '-'} |", flush=True)
                prev = r
        print()
    if not args.no_quality:
        print("| N | W | segmented C_k / exact: median, p90, worst | segmented diagram corr "
              "(away from cuts) | L | banded: certified k (fraction of 2..N) | banded diagram "
              "corr |")
        print("|---|---|---|---|---|---|---|")
        for n in [2000] if args.quick else [2000, 5000]:
            q = quality(n)
            print(f"| {n:,} | {q['window']} | {q['seg_median']:.3f}, {q['seg_p90']:.3f}, "
                  f"{q['seg_worst']:.3f} (k >= {q['seg_k_from']}) | {q['seg_corr']:.3f} "
                  f"({q['seg_corr_off_cuts']:.3f}) | "
                  f"{q['band']} | k >= {q['band_cert_from']} ({q['band_cert_frac']:.1%}), "
                  f"equal to exact: {q['band_cert_equal']} | {q['band_corr']:.3f} |",
                  flush=True)


if __name__ == "__main__":
    main()
