#!/usr/bin/env python3
"""Instructions of the BVH build (issue 15) of our binaries on the big meshes
(callgrind): the deterministic figure beside benches/build_scale.py's times, which move
by ±10-30 % from run to run on a shared machine.

    python3 benches/build_instructions.py --dir /tmp/scale --mesh thin:1000000 \
        [--mesh soup:1000000] BEFORE_BINARY AFTER_BINARY...

Meshes are benches/scale.py's (same --dir, same names; made if missing). Each binary
runs `bench rays` on one thread under `valgrind --tool=callgrind`, collecting only
inside `Triangles::new` (the boxes, the build, the layout and the packing into blocks;
not the OBJ load, not the trace of the 1 000 rays after it), side by side, one per
core. Prints one Markdown row per mesh: each binary's instructions and its ratio to the
first (< 1 is fewer). The binaries must find the same hits. Not time: page faults and
cache misses do not show here (an allocator's huge pages took a quarter off the build's
time and few instructions), so confirm with build_scale.py. Needs valgrind; about 15 s
per 1M mesh and binary. Never run by CI.
"""

import argparse
import concurrent.futures
import os
import subprocess
import sys
import tempfile

from ray_instructions import instructions
from scale import prepare

BUILD = "raytracer::accel::triangles::Triangles::new"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--mesh", action="append", required=True, help="KIND:TRIANGLES, as scale.py takes")
    parser.add_argument("binaries", nargs="+")
    args = parser.parse_args()
    os.makedirs(args.dir, exist_ok=True)
    print("| mesh | " + " | ".join(args.binaries) + " |" + "".join(f" {b} / first |" for b in args.binaries[1:]))
    print("|---" * (1 + 2 * len(args.binaries) - 1) + "|")
    with tempfile.TemporaryDirectory() as scratch, concurrent.futures.ThreadPoolExecutor(os.cpu_count()) as pool:
        for spec in args.mesh:
            name, mesh, _ = prepare(args.binaries[0], args.dir, spec)
            rays = os.path.join(args.dir, f"{name}-few.bin")
            if not os.path.exists(rays):
                subprocess.run([args.binaries[0], "bench", "make-rays", "--mesh", mesh, "--kind", "random", "--n",
                                "1000", "-o", rays], check=True, capture_output=True)
            runs = [pool.submit(instructions, b, mesh, rays, False, scratch, f"{name}-{i}", collect=BUILD)
                    for i, b in enumerate(args.binaries)]
            counts, hits = zip(*(run.result() for run in runs))
            if len(set(hits)) != 1:
                sys.exit(f"{name}: the binaries found different hits: {hits}")
            cells = [f"{c / 1e9:.3f} G" for c in counts] + [f"{c / counts[0]:.3f}" for c in counts[1:]]
            print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
