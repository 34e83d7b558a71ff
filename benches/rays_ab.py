#!/usr/bin/env python3
"""Two or more of our binaries on the same ray files, interleaved round by round (issue
15's before / after figures): each process builds the tree once and traces every ray
file of the mesh, closest hits then any hits (`bench rays --both`).

    python3 benches/rays_ab.py --dir /tmp/scale --ours before=/tmp/raytracer-old \
        --ours now=target/release/raytracer --mesh soup:1000000 --mesh thin:1000000 \
        [--rounds 4] [--passes 3] [--threads 1] [--clock cpu|wall]

Meshes and ray files are benches/scale.py's (same --dir, same names; made if missing).
Prints one Markdown row per mesh, ray file and query: each binary's Mrays/s (median of
the rounds, range) and its ratio to the first binary (median and range of the per-round
ratios; > 1 is faster). `--clock cpu` (the default) rates each pass by the tracer's CPU
time, which other work on the machine disturbs less; its resolution is a few
milliseconds, so give fast passes more rays or read `--clock wall` beside it. The
binaries must find the same hits and Σt on every file: it stops if they do not. Never
run by CI.
"""

import argparse
import statistics
import sys

from scale import fmt, prepare, ray_kind, sh


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--ours", action="append", required=True, help="NAME=BINARY; the first is the baseline")
    parser.add_argument("--mesh", action="append", required=True)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--passes", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    args = parser.parse_args()
    binaries = [spec.split("=", 1) for spec in args.ours]
    if any(len(b) != 2 for b in binaries) or len(binaries) < 2:
        sys.exit("--ours NAME=BINARY, at least twice")
    seconds = "median_cpu_seconds" if args.clock == "cpu" else "median_seconds"
    names = [name for name, _ in binaries]
    print(f"| mesh | rays, query | {' | '.join(names)} | " + " | ".join(f"{n} / {names[0]}" for n in names[1:]) + " |")
    print("|---|---|" + "---|" * (2 * len(names) - 1))
    for spec in args.mesh:
        mesh_name, mesh, rays = prepare(binaries[0][1], args.dir, spec)
        speed = {}  # (ray file, query) -> {binary name: [Mrays/s per round]}
        answers = {}  # (ray file, query) -> {(hits, Σt)}
        for _ in range(args.rounds):
            for name, binary in binaries:
                cmd = [binary, "bench", "rays", "--mesh", mesh] + sum((["--rays", r] for r in rays), [])
                cmd += ["--both", "--threads", str(args.threads), "--passes", str(args.passes), "--json"]
                for r in sh(cmd):
                    kind = ray_kind(r)
                    key = (kind, r["query"])
                    speed.setdefault(key, {}).setdefault(name, []).append(r["rays"] / r[seconds] / 1e6)
                    answers.setdefault(key, set()).add((r["hits"], f"{r['sum_t']:.6f}"))
        for (kind, query), by in speed.items():
            if len(answers[(kind, query)]) != 1:
                sys.exit(f"{mesh_name} {kind} {query}: the binaries disagree: {answers[(kind, query)]}")
            base = by[names[0]]
            cells = [fmt(by[n], 2) for n in names]
            ratios = [fmt([o / b for o, b in zip(by[n], base)], 2) for n in names[1:]]
            print(f"| {mesh_name} | {kind}, {query} | " + " | ".join(cells + ratios) + " |", flush=True)


if __name__ == "__main__":
    main()
