#!/usr/bin/env python3
"""Camera rays one by one, in row strips of 16 and in tiles of 4 x 4 pixels (as renders
trace them since issue 15), our tracer only, interleaved round by round, for the meshes
of benches/scale.py (same --dir, same names; they are made if missing):

    python3 benches/packet_shapes.py --dir /tmp/scale --mesh heightfield:1000000 \
        --mesh soup:1000000 [--rounds 3] [--threads 1]

Prints one Markdown row per mesh and query: Mrays/s of each shape (median of the rounds,
range) and tiles against strips and against single rays (median and range of the
per-round ratios). Never run by CI. Hits must agree between the shapes; it stops if not.
"""

import argparse
import os
import sys

from scale import REPO, fmt, prepare, sh

SHAPES = (("single", []), ("strips", ["--packets"]), ("tiles", ["--packets", "--tiles", "1000"]))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--ours", default=os.path.join(REPO, "target/release/raytracer"))
    parser.add_argument("--mesh", action="append", required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    print("| mesh | query | single Mrays/s | strips of 16 | tiles of 4 × 4 | tiles / strips | tiles / single |")
    print("|---|---|---|---|---|---|---|")
    for spec in args.mesh:
        name, mesh, rays = prepare(args.ours, args.dir, spec)
        speed = {}  # (query, shape) -> [Mrays/s per round]
        hits = {}
        for _ in range(args.rounds):
            for shape, flags in SHAPES:
                for r in sh([args.ours, "bench", "rays", "--mesh", mesh, "--rays", rays[0], "--both",
                             "--threads", str(args.threads), "--json"] + flags):
                    speed.setdefault((r["query"], shape), []).append(r["mrays_per_second"])
                    if hits.setdefault(r["query"], r["hits"]) != r["hits"]:
                        sys.exit(f"{name} {r['query']}: {shape} found {r['hits']} hits, not {hits[r['query']]}")
        for query in ("closest", "occluded"):
            s, p, t = (speed[(query, shape)] for shape, _ in SHAPES)
            print(f"| {name} | {query} | {fmt(s)} | {fmt(p)} | {fmt(t)} | "
                  f"{fmt([a / b for a, b in zip(t, p)], 2)} | {fmt([a / b for a, b in zip(t, s)], 2)} |", flush=True)


if __name__ == "__main__":
    main()
