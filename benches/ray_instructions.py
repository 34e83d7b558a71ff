#!/usr/bin/env python3
"""Instructions per ray of our binaries on the big meshes, by ray file and query
(callgrind): the deterministic figure beside benches/rays_ab.py's times, which move by
±10-30 % from run to run on a shared machine.

    python3 benches/ray_instructions.py --dir /tmp/scale --mesh thin:1000000 \
        [--mesh soup:1000000] [--rays 100000] BEFORE_BINARY AFTER_BINARY...

Meshes and ray files are benches/scale.py's (same --dir, same names; made if missing);
--rays rays of each file, evenly spread through it, are traced. Each binary runs `bench rays` under
`valgrind --tool=callgrind` once per ray file and query (a warm-up and one pass: two
traces) and once on a single ray, whose count (load and build) is subtracted; so a
figure is (total − build) / (2 × rays). Binaries run side by side, one per core. Prints
one Markdown row per mesh, ray file and query: each binary's instructions per ray and
its ratio to the first (< 1 is fewer). The binaries must find the same hits. Not time:
random rays through big meshes wait on memory, which instructions do not show, so
confirm with rays_ab.py. Needs valgrind; about a minute per run for a 1M mesh. Never
run by CI.
"""

import argparse
import concurrent.futures
import json
import os
import re
import subprocess
import sys
import tempfile

from scale import prepare

SUMMARY = re.compile(r"^summary:\s+(\d+)", re.M)


def instructions(binary, mesh, rays, occluded, scratch, label, collect=None):
    """(instructions, hits) of `bench rays` on one ray file under callgrind; with
    `collect` (a function's name), only the instructions inside that function."""
    out = os.path.join(scratch, label + ".callgrind")
    only = [f"--toggle-collect={collect}"] if collect else []
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *only, binary, "bench", "rays",
           "--mesh", mesh, "--rays", rays, "--threads", "1", "--passes", "1", "--json"]
    run = subprocess.run(cmd + (["--occluded"] if occluded else []), check=True, capture_output=True, text=True)
    hits = [json.loads(line)["hits"] for line in run.stdout.splitlines() if line.startswith("{")]
    with open(out) as f:
        return int(SUMMARY.search(f.read()).group(1)), hits[0]


def every_nth_ray(path, count, scratch):
    """A ray file of `count` rays of `path` (24 bytes a ray) evenly spread through it: a
    primary file is the camera's rows, and its first rows may all miss the mesh."""
    with open(path, "rb") as f:
        data = f.read()
    total = len(data) // 24
    step = max(total // count, 1)
    cut = os.path.join(scratch, f"{count}-" + os.path.basename(path))
    with open(cut, "wb") as f:
        f.write(b"".join(data[24 * i:24 * i + 24] for i in range(0, total, step)[:count]))
    return cut


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("binaries", nargs="+", help="the first is the baseline")
    parser.add_argument("--dir", required=True)
    parser.add_argument("--mesh", action="append", required=True)
    parser.add_argument("--rays", type=int, default=100_000)
    args = parser.parse_args()
    binaries = [os.path.abspath(b) for b in args.binaries]
    names = [os.path.basename(b) for b in args.binaries]
    print(f"| mesh | rays, query | {' | '.join(names)} | " + " | ".join(f"{n} / {names[0]}" for n in names[1:]) + " |")
    print("|---|---|" + "---|" * (2 * len(names) - 1))
    with tempfile.TemporaryDirectory(prefix="ray-instructions-") as scratch, \
            concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for spec in args.mesh:
            mesh_name, mesh, ray_files = prepare(binaries[0], args.dir, spec)
            one = every_nth_ray(ray_files[0], 1, scratch)
            cases = [(kind, path, occluded) for kind, path in zip(("primary", "random"), ray_files)
                     for occluded in (False, True)]
            cut = {path: every_nth_ray(path, args.rays, scratch) for path in ray_files}
            jobs = {}
            for b, binary in enumerate(binaries):
                jobs[(b, "build")] = pool.submit(instructions, binary, mesh, one, False, scratch, f"{mesh_name}-{b}-build")
                for kind, path, occluded in cases:
                    label = f"{mesh_name}-{b}-{kind}-{occluded}"
                    jobs[(b, kind, occluded)] = pool.submit(instructions, binary, mesh, cut[path], occluded, scratch, label)
            for kind, _, occluded in cases:
                per_ray, hits = [], set()
                for b in range(len(binaries)):
                    total, found = jobs[(b, kind, occluded)].result()
                    per_ray.append((total - jobs[(b, "build")].result()[0]) / (2 * args.rays))
                    hits.add(found)
                query = "occluded" if occluded else "closest"
                if len(hits) != 1:
                    sys.exit(f"{mesh_name} {kind} {query}: the binaries disagree on the hits: {hits}")
                figures = " | ".join(f"{p:,.0f}" for p in per_ray)
                ratios = " | ".join(f"{p / per_ray[0]:.3f}" for p in per_ray[1:])
                print(f"| {mesh_name} | {kind}, {query} | {figures} | {ratios} |", flush=True)


if __name__ == "__main__":
    main()
