#!/usr/bin/env python3
"""Issue 15's EXR figure: whole-process time of configs/assignment4.toml (every pass,
multilayer EXR + TGA) against configs/bench-seed.toml (the same 27 renders, TGA
only), interleaved, so both see the same load on a shared machine.

    python3 benches/exr_overhead.py [ROUNDS] [BINARY...]

With several binaries (e.g. a copy of main's build and this one) every round runs
each binary on both configurations; prints median, min and max per pair and the
ratio of medians, and the same for CPU time (user + system, from the child's
rusage), which a loaded machine disturbs less than wall time."""
import os, statistics, subprocess, sys, tempfile, time

if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0)
rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 10
binaries = sys.argv[2:] or ["target/release/raytracer"]
configs = ["configs/bench-seed.toml", "configs/assignment4.toml"]
times = {(b, c): [] for b in binaries for c in configs}
cpu = {(b, c): [] for b in binaries for c in configs}
with tempfile.TemporaryDirectory() as out:
    for r in range(rounds):
        for b in binaries:
            for c in configs:
                start = time.perf_counter()
                child = subprocess.Popen([b, "render", c, "--out-dir", out], stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL)
                _, status, usage = os.wait4(child.pid, 0)
                times[(b, c)].append(time.perf_counter() - start)
                assert status == 0, f"{b} {c} failed"
                cpu[(b, c)].append(usage.ru_utime + usage.ru_stime)
for b in binaries:
    med = {}
    for c in configs:
        t = times[(b, c)]
        med[c] = statistics.median(t)
        print(f"{b:40} {c:28} median {med[c]:.3f} s  min {min(t):.3f}  max {max(t):.3f}  (n={len(t)})")
    print(f"{b:40} ratio assignment4/bench-seed: {med[configs[1]] / med[configs[0]]:.2f}")
    cmed = {c: statistics.median(cpu[(b, c)]) for c in configs}
    for c in configs:
        t = cpu[(b, c)]
        print(f"{b:40} {c:28} CPU median {cmed[c]:.3f} s  min {min(t):.3f}  max {max(t):.3f}")
    print(f"{b:40} CPU ratio assignment4/bench-seed: {cmed[configs[1]] / cmed[configs[0]]:.2f}")
