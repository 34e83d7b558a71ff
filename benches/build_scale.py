#!/usr/bin/env python3
"""BVH build time on big meshes (issue 15): one or more of our binaries against
benches/embree/embree_bench, interleaved round by round (each binary, then Embree, for
every mesh), with the same thread count for the build and the tracer.

    python3 benches/build_scale.py --dir /tmp/scale --embree /tmp/embree_bench \
        --ours before=/tmp/raytracer-old --ours now=target/release/raytracer \
        --mesh heightfield:1000000 --mesh thin:1000000 [--rounds 5] [--threads 2]

Meshes are made as benches/scale.py makes them (KIND:TRIANGLES, cached in --dir); each
process traces a file of 1 000 random rays once after loading, so the run is the load
and the build. Prints each binary's build time (wall clock, median and range over the
rounds) and its ratio to Embree's in the same round, and to the first binary's. Never
run by CI (it needs Embree).
"""

import argparse
import os
import subprocess

from scale import fmt, prepare, sh


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--embree", required=True, help="the built embree_bench")
    parser.add_argument("--ours", action="append", required=True, help="NAME=BINARY; the first is the baseline")
    parser.add_argument("--mesh", action="append", required=True)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    os.makedirs(args.dir, exist_ok=True)
    ours = [tuple(spec.split("=", 1)) for spec in args.ours]
    first_binary = ours[0][1]
    meshes = []
    for spec in args.mesh:
        name, mesh, _ = prepare(first_binary, args.dir, spec)
        few = os.path.join(args.dir, f"{name}-few.bin")
        if not os.path.exists(few):
            subprocess.run([first_binary, "bench", "make-rays", "--mesh", mesh, "--kind", "random", "--n", "1000",
                            "-o", few], check=True, capture_output=True)
        meshes.append((name, mesh, few))
    threads = str(args.threads)
    # (mesh, tracer) -> [build seconds per round]
    builds = {}
    for _ in range(args.rounds):
        for name, mesh, few in meshes:
            for label, binary in ours:
                r = sh([binary, "bench", "rays", "--mesh", mesh, "--rays", few, "--threads", threads,
                        "--json", "--passes", "1"])[0]
                builds.setdefault((name, label), []).append(r["build_seconds"])
            r = sh([args.embree, mesh, few, "--threads", threads, "--build-threads", threads])[0]
            builds.setdefault((name, "Embree"), []).append(r["build_seconds"])
    labels = [label for label, _ in ours]
    head = [f"mesh ({threads} threads)", "Embree s"]
    head += sum(([f"{label} s", f"{label} / Embree"] for label in labels), [])
    head += [f"{label} / {labels[0]}" for label in labels[1:]]
    print("| " + " | ".join(head) + " |")
    print("|---" * len(head) + "|")
    for name, _, _ in meshes:
        embree = builds[(name, "Embree")]
        base = builds[(name, labels[0])]
        cells = [name, fmt(embree, 3)]
        for label in labels:
            mine = builds[(name, label)]
            cells += [fmt(mine, 3), fmt([m / e for m, e in zip(mine, embree)], 2)]
        cells += [fmt([m / b for m, b in zip(builds[(name, label)], base)], 2) for label in labels[1:]]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
