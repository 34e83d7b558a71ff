#!/usr/bin/env python3
"""Mesh-size scaling against Embree (issue 15): generates the big meshes and their ray
files with `raytracer bench`, then traces each with our tracer and with
benches/embree/embree_bench, interleaved (ours, Embree, ours, Embree, ...), and prints
the Markdown tables of README's Performance section.

    python3 benches/scale.py --dir /tmp/scale --embree /tmp/embree_bench \
        --mesh heightfield:1000000 --mesh soup:1000000 [--rounds 3] [--threads 1 2]

Never run by CI (it needs Embree and minutes per mesh). Meshes: KIND:TRIANGLES with
KIND one of heightfield, subdivided (of scenes/course/bunny_40k.obj), soup, thin.
Every figure is the median of 5 timed passes of one process; a table cell gives the
median over the rounds and the range. Hit counts are compared once more, after the
rounds, with Embree in its watertight mode (`embree_bench --robust`, one run a mesh
whose times are not used): its default triangle test lets rays through shared edges of
thin triangles, so that is the count ours should match (the last table).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def sh(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def prepare(ours, directory, spec):
    kind, triangles = spec.split(":")
    name = f"{kind}-{int(triangles) // 1000}k"
    mesh = os.path.join(directory, name + ".obj")
    if not os.path.exists(mesh):
        cmd = [ours, "bench", "make-mesh", "--kind", kind, "--triangles", triangles, "-o", mesh]
        if kind == "subdivided":
            cmd += ["--from", os.path.join(REPO, "scenes/course/bunny_40k.obj")]
        subprocess.run(cmd, check=True, capture_output=True)
    rays = []
    for which in ("primary", "random"):
        path = os.path.join(directory, f"{name}-{which}.bin")
        if not os.path.exists(path):
            subprocess.run([ours, "bench", "make-rays", "--mesh", mesh, "--kind", which, "-o", path],
                           check=True, capture_output=True)
        rays.append(path)
    return name, mesh, rays


def ray_kind(report):
    """"primary" or "random": which of `prepare`'s two ray files a JSON report traced."""
    return "primary" if report["rays_file"].endswith("primary.bin") else "random"


def spread(values):
    med = statistics.median(values)
    return med, min(values), max(values)


def fmt(values, digits=1):
    med, lo, hi = spread(values)
    return f"{med:.{digits}f} ({lo:.{digits}f}–{hi:.{digits}f})"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--embree", required=True, help="the built embree_bench")
    parser.add_argument("--ours", default=os.path.join(REPO, "target/release/raytracer"))
    parser.add_argument("--mesh", action="append", required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--packets", action="store_true",
                        help="also trace our primary rays in packets, tiles of 4 x 4 pixels of the 1000-wide "
                             "camera image (as renders trace camera rays), against Embree's single rays")
    args = parser.parse_args()
    os.makedirs(args.dir, exist_ok=True)
    # (mesh, rays kind, query, threads) -> {"ours": [...], "embree": [...]} of JSON reports
    runs = {}
    builds = {}
    robust = {}  # (mesh, rays kind, query) -> hits of Embree's watertight mode
    for spec in args.mesh:
        name, mesh, rays = prepare(args.ours, args.dir, spec)
        for threads in args.threads:
            for _ in range(args.rounds):
                ours = sh([args.ours, "bench", "rays", "--mesh", mesh] + sum((["--rays", r] for r in rays), [])
                          + ["--both", "--threads", str(threads), "--json"])
                embree = sh([args.embree, mesh] + rays + ["--both", "--threads", str(threads),
                                                          "--build-threads", str(threads)])
                for tracer, reports in (("ours", ours), ("embree", embree)):
                    builds.setdefault((name, threads), {}).setdefault(tracer, []).append(reports[0])
                    for r in reports:
                        kind = ray_kind(r)
                        key = (name, kind, r["query"], threads)
                        runs.setdefault(key, {}).setdefault(tracer, []).append(r)
                if args.packets:
                    packed = sh([args.ours, "bench", "rays", "--mesh", mesh, "--rays", rays[0], "--both", "--packets",
                                 "--tiles", "1000", "--threads", str(threads), "--json"])
                    for r in packed:
                        key = (name, "primary in packets", r["query"], threads)
                        runs.setdefault(key, {}).setdefault("ours", []).append(r)
                        single = next(e for e in embree if e["rays_file"] == r["rays_file"] and e["query"] == r["query"])
                        runs[key].setdefault("embree", []).append(single)
                    ours += packed
                for r in ours + embree:
                    print(json.dumps(r), file=sys.stderr, flush=True)
        for r in sh([args.embree, mesh] + rays + ["--both", "--robust", "--threads", str(args.threads[0])]):
            print(json.dumps(r), file=sys.stderr, flush=True)
            kind = ray_kind(r)
            robust[(name, kind, r["query"])] = r["hits"]
    print("| mesh | rays, query | threads | ours Mrays/s | Embree Mrays/s | ratio | ratio by CPU time | hits ours / Embree |")
    print("|---|---|---|---|---|---|---|---|")
    for (name, kind, query, threads), by in runs.items():
        ours = [r["mrays_per_second"] for r in by["ours"]]
        embree = [r["mrays_per_second"] for r in by["embree"]]
        ratios = [o / e for o, e in zip(ours, embree)]
        cpu = [e["median_cpu_seconds"] / o["median_cpu_seconds"] for o, e in zip(by["ours"], by["embree"])]
        hits = f'{by["ours"][0]["hits"]} / {by["embree"][0]["hits"]}'
        print(f"| {name} | {kind}, {query} | {threads} | {fmt(ours)} | {fmt(embree)} | {fmt(ratios, 2)} | {fmt(cpu, 2)} | {hits} |")
    print()
    print("| mesh | triangles | build threads | ours build s | Embree build s | ratio | ratio by CPU time | ours bytes/tri | Embree bytes/tri | ours load s | Embree load s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, threads), by in builds.items():
        ours = [r["build_seconds"] for r in by["ours"]]
        embree = [r["build_seconds"] for r in by["embree"]]
        ratios = [o / e for o, e in zip(ours, embree)]
        cpu = [o["build_cpu_seconds"] / e["build_cpu_seconds"] for o, e in zip(by["ours"], by["embree"])]
        tri = by["ours"][0]["triangles"]
        ob = by["ours"][0]["bvh_bytes"] / tri
        eb = by["embree"][0]["bvh_bytes"] / by["embree"][0]["triangles"]
        ol = [r["load_seconds"] for r in by["ours"]]
        el = [r["load_seconds"] for r in by["embree"]]
        print(f"| {name} | {tri} | {threads} | {fmt(ours, 3)} | {fmt(embree, 3)} | {fmt(ratios, 2)} | {fmt(cpu, 2)} | {ob:.1f} | {eb:.1f} "
              f"| {fmt(ol, 2)} | {fmt(el, 2)} |")
    print()
    print("| mesh | rays, query | hits ours | Embree | Embree, watertight (`--robust`) | ours − watertight |")
    print("|---|---|---|---|---|---|")
    for (name, kind, query, threads), by in runs.items():
        if threads != args.threads[0] or (name, kind, query) not in robust:
            continue
        ours, default, watertight = by["ours"][0]["hits"], by["embree"][0]["hits"], robust[(name, kind, query)]
        print(f"| {name} | {kind}, {query} | {ours} | {default} | {watertight} | {ours - watertight:+d} "
              f"({(ours - watertight) / max(watertight, 1) * 100:+.4f} %) |")


if __name__ == "__main__":
    main()
