"""Where the lazy DP kernel spends its time, instruction by instruction (Linux, perf, objdump).

Run: ``perf record -e cpu-clock -F 10000 -o /tmp/lazy.perf python benchmarks/profile_lazy.py
run 2000 15`` (N frames of smooth_curve, or ``jumps``; rounds), then ``python
benchmarks/profile_lazy.py annotate /tmp/lazy.perf`` prints the hottest windows of the kernel's
machine code and writes the whole disassembly with sample counts to /tmp/lazy_annot.txt.
Numba's JIT code has no symbols for perf: ``run`` dumps the loaded code of the one-thread
INTERP kernel (``_kernels.lazy.lazy_dp(0, 1)``) and its address to /tmp/lazy_code.bin and
/tmp/lazy_code.txt, and ``annotate`` maps perf's sampled addresses onto it. cpu-clock works
in VMs without hardware counters; a sample lands just after the instruction that stalled.
"""

import ctypes
import os
import re
import subprocess
import sys

CODE = "/tmp/lazy_code.bin"
ADDR = "/tmp/lazy_code.txt"
OUT = "/tmp/lazy_annot.txt"


def run(which, rounds):
    sys.path.insert(0, os.path.dirname(__file__))
    import keyposes
    from _curves import smooth_curve
    from keyposes._kernels.lazy import lazy_dp
    from keyposes._lazy import lazy_salient_poses
    from keyposes._prepared import prepare

    if which == "jumps":
        curve = keyposes.curve_from_animation(keyposes.sample("jumps"), mode="translation")
    else:
        curve = smooth_curve(int(which))
    parts = prepare(curve)
    lazy_salient_poses(parts, parallel_min=10**9)
    cres = next(iter(lazy_dp(0, 1).overloads.values()))
    addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
    with open("/proc/self/maps") as maps:
        for line in maps:
            lo, hi = (int(x, 16) for x in line.split()[0].split("-"))
            if lo <= addr < hi:
                size = hi - addr
                break
    with open(CODE, "wb") as f:
        f.write(ctypes.string_at(addr, size))
    with open(ADDR, "w") as f:
        f.write(f"{addr:x} {size}\n")
    for _ in range(rounds):
        lazy_salient_poses(parts, parallel_min=10**9)


def annotate(perf_data, window=20, top=20):
    with open(ADDR) as f:
        addr, size = f.read().split()
    base, size = int(addr, 16), int(size)
    ips = subprocess.run(["perf", "script", "-i", perf_data, "-F", "ip"], capture_output=True,
                         text=True, check=True).stdout.split()
    counts = {}
    for ip in ips:
        a = int(ip, 16)
        if base <= a < base + size:
            counts[a] = counts.get(a, 0) + 1
    dis = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64",
                          f"--adjust-vma={base:#x}", CODE], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    rows = []
    for line in dis:
        m = re.match(r"\s*([0-9a-f]+):", line)
        if m:
            rows.append((counts.get(int(m.group(1), 16), 0), line.rstrip()))
    with open(OUT, "w") as f:
        f.writelines(f"{c:6d} {line}\n" for c, line in rows)
    total = sum(c for c, _ in rows)
    print(f"{total} of {len(ips)} samples in the kernel; hottest windows of {window} "
          f"instructions (line in {OUT}, share):")
    windows = sorted(((sum(c for c, _ in rows[k:k + window]), k)
                      for k in range(0, len(rows), window)), reverse=True)
    for s, k in windows[:top]:
        print(f"  line {k + 1:5d}: {100 * s / max(total, 1):5.1f}%")


if __name__ == "__main__":
    if sys.argv[1] == "run":
        run(sys.argv[2], int(sys.argv[3]))
    else:
        annotate(sys.argv[2])
