#!/usr/bin/env python3
"""Where one function's instructions go, instruction by instruction: a render of JOBS on
one thread under `valgrind --tool=callgrind --dump-instr=yes`, then the function's own
machine instructions (objdump) with how often each ran per call of the function.

    python3 benches/hot_instructions.py --jobs /tmp/bars.toml \
        --function 'Triangles::closest' [--min 0.5] [BINARY]

FUNCTION is matched against the end of the demangled name (callgrind's `fn=`, e.g.
`Triangles::closest`, not `Triangles::closest_packet`; `Integrator::shade'2` is a
recursive call's copy); a
function the compiler inlined has no instructions of its own, so name the caller it went
into (`Triangles::closest` holds the BVH traversal and the leaf tests). Per call is the
count over the calls callgrind recorded into the function. Lines that ran
fewer than --min times a call are left out. Why: callgrind_annotate gives a function's
instructions by source line, and with everything inlined into one function the lines
are stdarch's intrinsics, not the loop they sit in; per instruction the set-up, the node
loop and the leaf loop, and the spills between them, show (README, "Would packets help
the secondary rays?", was read off this). Needs valgrind and binutils' objdump; a job
takes about 50x its normal time. Never run by CI.
"""

import argparse
import collections
import os
import re
import subprocess
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMED = re.compile(r"c?fn=\((\d+)\)(?: (.*))?")


def per_instruction(profile, pattern):
    """({address: instructions}, calls) of the functions whose name ends with `pattern`:
    calls as callgrind counted them at their call sites, which unlike the count of the
    lowest address does not assume the entry is the function's first instruction."""
    names, counts, calls = {}, collections.Counter(), 0
    current, callee, last, after_call = None, None, 0, False
    with open(profile) as lines:
        for line in lines:
            line = line.rstrip("\n")
            if line.startswith(("fn=", "cfn=")):
                m = NAMED.match(line)
                if m and m.group(2):
                    names[m.group(1)] = m.group(2)
                if m:
                    if line.startswith("fn="):
                        current = names.get(m.group(1))
                    else:
                        callee = names.get(m.group(1))
                continue
            if line.startswith("calls="):
                after_call = True  # the next cost line is the call's inclusive cost
                if callee and callee.endswith(pattern):
                    calls += int(line.split("=", 1)[1].split()[0])
                continue
            fields = line.split()
            if len(fields) < 3 or not (fields[0][0] in "+-*" or fields[0].startswith("0x")):
                continue
            a = fields[0]
            address = int(a, 16) if a.startswith("0x") else last + int(a[1:]) if a[0] == "+" else \
                last - int(a[1:]) if a[0] == "-" else last
            last = address
            if after_call:
                after_call = False
                continue
            if current and current.endswith(pattern):
                counts[address] += int(fields[2])
    return counts, calls


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("binary", nargs="?", default=os.path.join(REPO, "target/release/raytracer"))
    parser.add_argument("--jobs", required=True, help="a job file to render (one thread)")
    parser.add_argument("--function", required=True, help="the end of the function's demangled name")
    parser.add_argument("--min", type=float, default=0.5, help="leave out instructions run fewer times a call")
    args = parser.parse_args()
    binary = os.path.abspath(args.binary)
    with tempfile.TemporaryDirectory(prefix="hot-") as scratch:
        profile = os.path.join(scratch, "callgrind.out")
        subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes", f"--callgrind-out-file={profile}",
                        binary, "render", args.jobs, "--out-dir", os.path.join(scratch, "out"), "--threads", "1",
                        "--quiet"], check=True, capture_output=True)
        counts, calls = per_instruction(profile, args.function)
    if not counts:
        raise SystemExit(f"no instructions of a function named like {args.function!r}")
    low, high = min(counts), max(counts)
    listing = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-C", f"--start-address={low}",
                              f"--stop-address={high + 16}", binary], check=True, capture_output=True,
                             text=True).stdout
    calls = max(calls, 1)
    total = sum(counts.values())
    print(f"{args.function}: {total:,} instructions, {calls:,} calls, {total / calls:.1f} a call")
    for line in listing.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(.*)", line)
        if m and (n := counts.get(int(m.group(1), 16), 0)) / calls >= args.min:
            print(f"{n / calls:7.2f}  {m.group(1)}  {m.group(2)[:90]}")


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:  # piped into `head`
        pass
