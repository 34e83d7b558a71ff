#!/usr/bin/env python3
"""Issue 15's memory figure: peak resident memory of the whole process rendering the
faceted gem with every pass (multilayer EXR + course TGA) at 3840 x 2160 and at twice
the height, with one centre sample and with 4 jittered samples through a tent filter
of radius 1.5 (5 bounces, shadows, shade_back).

    python3 benches/memory.py [--rounds N] [--outputs exr|all] [--sweep JOBS] [--binary PATH] [--keep DIR]

Each render is one process under `/usr/bin/time -v` (apt-get install time), whose
"Maximum resident set size" is the figure; the cases run interleaved, `--rounds`
times each, and the median, minimum and maximum are printed. `--outputs all` adds a
PNG of the beauty and 8-bit previews of N, Z (5 to 15), P, shadow and crypto_object.
`--sweep JOBS` adds a bounce sweep at 3840 x 2160, 1 sample: JOBS jobs of 1, 2, ...
bounces, one trace for them all, whose files complete on up to four writer threads
while the later jobs are made (the batch's pending jobs); its peak is printed beside the
one job's. Output files go to a temporary folder (or `--keep DIR`)."""
import argparse, os, re, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GEM = os.path.join(ROOT, "scenes", "course", "scene4_14_faceted_gem.txt")
CASES = [
    ("1 sample", 2160, ""),
    ("1 sample", 4320, ""),
    ("4 jittered, tent 1.5", 2160, 'samples = 4\nsampler = "jittered"\nfilter = { kind = "tent", radius = 1.5 }\n'),
    ("4 jittered, tent 1.5", 4320, 'samples = 4\nsampler = "jittered"\nfilter = { kind = "tent", radius = 1.5 }\n'),
]


def job_file(folder, out, height, sampling, outputs, sweep=0):
    ldr = '["{name}.tga", "{name}.png"]' if outputs == "all" else '["{name}.tga"]'
    previews = ('passes_ldr = ["N", "Z", "P", "shadow", "crypto_object"]\ndepth = { near = 5, far = 15 }\n'
                if outputs == "all" else "")
    jobs = [("gem", 5)] if sweep == 0 else [(f"gem_b{b}", b) for b in range(1, sweep + 1)]
    text = f"out_dir = {out!r}\n"
    for name, bounces in jobs:
        text += f"""[[job]]
name = "{name}"
scene = {GEM!r}
size = [3840, {height}]
specular = "phong"
shadows = true
shade_back = true
bounces = {bounces}
weight = 0.01
passes = "all"
exr = "{{name}}.exr"
ldr = {ldr}
{previews}tonemap = {{ preset = "course" }}
{sampling}"""
    path = os.path.join(folder, f"gem-{height}-{len(sampling)}-{sweep}.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def peak_kib(binary, path):
    run = subprocess.run(["/usr/bin/time", "-v", binary, "render", path, "--quiet"], capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"{path}: exit {run.returncode}\n{run.stderr}")
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", run.stderr)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", run.stderr)
    return int(rss.group(1)), wall.group(1)


def main():
    args = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    args.add_argument("--rounds", type=int, default=3)
    args.add_argument("--outputs", choices=["exr", "all"], default="exr")
    args.add_argument("--sweep", type=int, default=0, metavar="JOBS")
    args.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "raytracer"))
    args.add_argument("--keep")
    a = args.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = a.keep or os.path.join(tmp, "out")
        files = [(name, h, job_file(tmp, out, h, s, a.outputs)) for name, h, s in CASES]
        sweep = f"{a.sweep}-job bounce sweep" if a.sweep > 0 else None
        if sweep:
            files.append((sweep, 2160, job_file(tmp, out, 2160, "", a.outputs, a.sweep)))
        peaks = {(n, h): [] for n, h, _ in files}
        for r in range(a.rounds):
            for name, height, path in files:
                kib, wall = peak_kib(a.binary, path)
                peaks[(name, height)].append(kib)
                print(f"round {r + 1}: {name:22} 3840x{height}: {kib / 1024:7.1f} MiB  ({wall})", flush=True)
        print(f"\npeak RSS, whole process, outputs: {a.outputs}, {a.rounds} rounds (median, min-max):")
        for name in dict.fromkeys(n for n, _, _ in files if n != sweep):
            low, high = (statistics.median(peaks[(name, h)]) for h in (2160, 4320))
            for h in (2160, 4320):
                p = peaks[(name, h)]
                print(f"  {name:22} 3840x{h}: {statistics.median(p) / 1024:7.1f} MiB "
                      f"({min(p) / 1024:.1f}-{max(p) / 1024:.1f})")
            print(f"  {name:22} twice the height: {100 * (high / low - 1):+.1f} %")
        if sweep:
            p, one = peaks[(sweep, 2160)], statistics.median(peaks[("1 sample", 2160)])
            print(f"  {sweep:22} 3840x2160: {statistics.median(p) / 1024:7.1f} MiB "
                  f"({min(p) / 1024:.1f}-{max(p) / 1024:.1f}), {100 * (statistics.median(p) / one - 1):+.1f} % "
                  "against one job")


if __name__ == "__main__":
    main()
