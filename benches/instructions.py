#!/usr/bin/env python3
"""Instruction counts of whole renders, binary against binary: `raytracer render JOBS
--threads 1` under `valgrind --tool=callgrind` for each binary, then the totals, their
ratio and the functions whose own instructions moved most.

    python3 benches/instructions.py [--jobs configs/assignment4.toml] [--top 15] BINARY...

Why: the development machine's wall and CPU times move by ±10-20 % from run to run, so a
change of a few per cent cannot be seen in them; the instructions a binary executes for
the same job are the same on every run (two runs of one binary differ by < 0.01 %; the
rayon worker's idle spinning is the only part that varies) and whatever else the machine
does. Inlining moves instructions from one function to another between builds, so read
the totals first. Instructions are not time: memory stalls, page faults and the kernel are not in
them, and callgrind counts a `rep stosb` memset per byte, so confirm a gain with
benches/exr_overhead.py or course_compare.py before claiming it in seconds. Needs
valgrind (apt-get install valgrind); a job takes about 50x its normal time. Never run by
CI.
"""

import argparse
import collections
import os
import re
import subprocess
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# A cost line of callgrind_annotate: "1,234 (12.3%)  file:function [object]"; the file
# (a path that differs between checkouts) is dropped, so builds from two folders compare.
COST = re.compile(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+(?:.*?\.(?:rs|c|S|h|cc|cpp)|\?\?\?):(.+?)(?: \[.*\])?$")
TOTAL = re.compile(r"^\s*([\d,]+) \(\s*100\.0%\)\s+PROGRAM TOTALS")


def count(binary, jobs, scratch, label):
    """(total instructions, {function: own instructions}) of one render of `jobs`."""
    out = os.path.join(scratch, label + ".callgrind")
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", binary, "render", jobs,
                    "--out-dir", os.path.join(scratch, label), "--threads", "1", "--quiet"],
                   check=True, capture_output=True, cwd=REPO)
    text = subprocess.run(["callgrind_annotate", "--threshold=100", "--auto=no", out], check=True,
                          capture_output=True, text=True).stdout
    own = collections.Counter()
    total = 0
    for line in text.splitlines():
        if t := TOTAL.match(line):
            total = int(t.group(1).replace(",", ""))
        elif m := COST.match(line):
            # callgrind_annotate splits a function by the source file of each line; sum them.
            own[m.group(2).strip()] += int(m.group(1).replace(",", ""))
    return total, own


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("binaries", nargs="+", help="the first is the baseline")
    parser.add_argument("--jobs", default="configs/assignment4.toml")
    parser.add_argument("--top", type=int, default=15, help="functions listed (by the largest change)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="instructions-") as scratch:
        results = [count(os.path.abspath(b), args.jobs, scratch, f"b{i}") for i, b in enumerate(args.binaries)]
    base_total, base_own = results[0]
    print(f"{args.jobs}, one thread, instructions (callgrind):")
    for binary, (total, _) in zip(args.binaries, results):
        print(f"  {binary:40s} {total:>16,}  {total / base_total:.4f} of the first")
    for binary, (_, own) in zip(args.binaries[1:], results[1:]):
        names = set(base_own) | set(own)
        moved = sorted(names, key=lambda f: -abs(own[f] - base_own[f]))[: args.top]
        print(f"\nlargest changes, {args.binaries[0]} -> {binary} (own instructions):")
        for f in moved:
            print(f"  {base_own[f]:>14,} -> {own[f]:>14,}  {own[f] - base_own[f]:>+14,}  {f[:110]}")


if __name__ == "__main__":
    main()
