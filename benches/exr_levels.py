#!/usr/bin/env python3
"""What the EXR's storage costs, whole process: `configs/assignment4.toml` (27 jobs,
every pass) written at each zlib level (`exr.zip_level`) and with each other lossless
compression, and `configs/bench-seed.toml` (the same renders, TGA only) beside them,
all interleaved round by round (the order reversed every other round).

    python3 benches/exr_levels.py [BINARY] [--rounds 8] [--levels 1 2 4 6 9]

Prints one Markdown row per variant: wall and CPU time (user + system, from wait4),
median and range, the ratio to bench-seed's wall in the same round, and the bytes of
the 27 EXRs. The variants are `--set exr={...}` on the job file, so one binary serves
all. Never run by CI.
"""

import argparse
import os
import statistics
import tempfile

from course_compare import REPO, timed


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("binary", nargs="?", default=os.path.join(REPO, "target/release/raytracer"))
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--levels", type=int, nargs="+", default=[1, 2, 4, 6, 9])
    args = parser.parse_args()
    variants = {"bench-seed (TGA only)": ("configs/bench-seed.toml", None)}
    for level in args.levels:
        variants[f"zip, level {level}"] = ("configs/assignment4.toml", f'zip_level={level}')
    for compression in ("rle", "piz", "none"):
        variants[compression] = ("configs/assignment4.toml", f'compression="{compression}"')
    names = list(variants)
    runs = {name: [] for name in names}
    with tempfile.TemporaryDirectory(prefix="exr-levels-") as scratch:
        outs = {name: os.path.join(scratch, str(i)) for i, name in enumerate(names)}
        for r in range(args.rounds):
            for name in names if r % 2 == 0 else names[::-1]:
                jobs, exr = variants[name]
                cmd = [args.binary, "render", jobs, "--quiet", "--out-dir", outs[name]]
                if exr:
                    cmd += ["--set", f'exr={{path="{{name}}.exr",{exr}}}']
                runs[name].append(timed(cmd, REPO))
        # Every round writes the same bytes: the last round's files are each variant's.
        sizes = {name: sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out) if f.endswith(".exr"))
                 for name, out in outs.items()}
    base = [w for w, _ in runs[names[0]]]
    med = statistics.median
    print("| variant | wall s | CPU s | wall / bench-seed's (same round) | EXR bytes |")
    print("|---|---|---|---|---|")
    for name in names:
        walls = [w for w, _ in runs[name]]
        cpus = [c for _, c in runs[name]]
        ratios = [w / b for w, b in zip(walls, base)]
        print(f"| {name} | {med(walls):.3f} ({min(walls):.3f}–{max(walls):.3f}) | {med(cpus):.3f} "
              f"({min(cpus):.3f}–{max(cpus):.3f}) | {med(ratios):.2f} ({min(ratios):.2f}–{max(ratios):.2f}) "
              f"| {sizes[name]:,} |")


if __name__ == "__main__":
    main()
