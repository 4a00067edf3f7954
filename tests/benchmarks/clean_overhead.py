#!/usr/bin/env python3
"""What `dnfkit clean` costs around the net (issue 24): its end-to-end rate
on a long text recording against the bare DNF's rate at the same shape,
measured in one run.

usage: clean_overhead.py --dnfkit build/tools/dnfkit
                         --bench build/tests/benchmarks/dnfkit_bench_dnf
                         [--minutes 30] [--fs 500] [--taps 100] [--layers 3] [--rounds 5]
                         [--compare OTHER_DNFKIT]

A simulated ring recording (`dnfkit sim`, text: index, inner, outer,
trigger) of the given length is cleaned with `--baselines none` and the
given shape, `--fs` given (the rate the text does not carry). Each round
runs BM_Dnf100TapsLayers/LAYERS with the machine's widest kernel set (the
bare DNF: filter and backprop, no pre-filter, no I/O) before and after the
command, whose rate is the samples over its wall time as it prints it; its
ratio is against the mean of the two (this machine's speed drifts by 20 %
over seconds). The summary gives each round's ratio and their median: the
fraction of the bare DNF's rate that the whole command keeps. --compare runs
another build of dnfkit in the same rounds (a baseline, say) the same way.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile


def bare_rate(bench, layers):
    """Samples/s of the bare DNF, 100 taps, with the widest kernel set the CPU runs."""
    out = subprocess.run([bench, f"--benchmark_filter=^BM_Dnf100TapsLayers/{layers}/",
                          "--benchmark_format=json", "--benchmark_min_time=1"],
                         check=True, capture_output=True, text=True).stdout
    rates = [b["items_per_second"] for b in json.loads(out)["benchmarks"] if "items_per_second" in b]
    if not rates:
        sys.exit("clean_overhead.py: the benchmark gave no rate")
    return max(rates)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dnfkit", required=True)
    p.add_argument("--bench", required=True)
    p.add_argument("--minutes", type=float, default=30)
    p.add_argument("--fs", type=float, default=500)
    p.add_argument("--taps", type=int, default=100)
    p.add_argument("--layers", type=int, default=3)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--compare", help="another dnfkit, measured in the same rounds")
    a = p.parse_args()
    if a.taps != 100:
        sys.exit("clean_overhead.py: the bare benchmark runs 100 taps")
    with tempfile.TemporaryDirectory() as tmp:
        recording = os.path.join(tmp, "recording.tsv")
        subprocess.run([a.dnfkit, "sim", "-o", recording, "--seconds", str(a.minutes * 60), "--fs", str(a.fs)],
                       check=True, capture_output=True)
        builds = [("dnfkit", a.dnfkit)] + ([("compared", a.compare)] if a.compare else [])
        ratios = {name: [] for name, _ in builds}
        for r in range(a.rounds):
            for name, program in builds:
                before = bare_rate(a.bench, a.layers)
                line = subprocess.run([program, "clean", recording, "--fs", str(a.fs), "--taps", str(a.taps),
                                       "--layers", str(a.layers), "--baselines", "none", "-q",
                                       "-o", os.path.join(tmp, "cleaned.tsv")],
                                      check=True, capture_output=True, text=True).stdout
                after = bare_rate(a.bench, a.layers)
                m = re.search(r"([0-9.]+) s wall time, ([0-9.]+) samples/s", line)
                if not m:
                    sys.exit("clean_overhead.py: no rate in: " + line)
                bare, clean = (before + after) / 2, float(m.group(2))
                ratios[name].append(clean / bare)
                print(f"round {r + 1} {name}: bare DNF {before:,.0f} / {after:,.0f} samples/s, "
                      f"clean {clean:,.0f} samples/s ({m.group(1)} s): {clean / bare:.2f}")
        for name, program in builds:
            v = ratios[name]
            print(f"{name} ({program}), median over {a.rounds} rounds: clean keeps {statistics.median(v):.2f} of the "
                  f"bare DNF's rate (min {min(v):.2f}, max {max(v):.2f})")

if __name__ == "__main__":
    main()
