#!/usr/bin/env python3
"""Per-call overhead of the Python bindings: chunks of 1, 32 and 1024 samples against one whole-array
call, whose time is the C++ loop itself (its single call's overhead is negligible).

    PYTHONPATH=build/python python3 tests/benchmarks/python_overhead.py [--seconds 60] [--repeat 3]

For the DNF (50 taps, 3 layers: the chain's net at 250 Hz), the whole chain (dnfkit.Chain, defaults at
250 Hz: pre-filters, DNF, LMS/NLMS/Laplace) and a 4-section SosFilter it prints samples/s of each chunk
size, the time per call beyond the C++ work (the overhead: (t_chunked - t_whole) / calls) and the
slowdown against the whole-array call. A benchmark, not a test: the figures depend on the machine.
(tests/benchmarks/bench_dnf.cpp measures the bare C++ DNF step with Google Benchmark.)
"""

import argparse
import time

import dnfkit


def best_of(repeat, fn):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def chunked(make, call, n, chunk):
    def run():
        obj = make()
        for i in range(0, n, chunk):
            call(obj, i, i + chunk)
    return run


def report(name, make, call, n, repeat):
    whole = best_of(repeat, chunked(make, call, n, n))
    print(f"\n{name}: {n} samples; one whole-array call {n / whole:,.0f} samples/s ({whole * 1e9 / n:.0f} ns/sample)")
    print(f"  {'chunk':>6} {'samples/s':>14} {'overhead/call':>14} {'slowdown':>9}")
    for chunk in (1, 32, 1024):
        t = best_of(repeat, chunked(make, call, n, chunk))
        calls = -(-n // chunk)
        print(f"  {chunk:>6} {n / t:>14,.0f} {max(t - whole, 0.0) / calls * 1e6:>11.2f} us {t / whole:>8.2f}x")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0, help="length of the simulated recording at 250 Hz (default 60)")
    p.add_argument("--repeat", type=int, default=3, help="best of this many runs (default 3)")
    a = p.parse_args()
    sim = dnfkit.simulate(seconds=a.seconds, seed=1)
    s, r, t = sim["inner"], sim["outer"], sim["trigger"]
    n = s.size
    report("DeepNeuronalFilter (50 taps, 3 layers)", lambda: dnfkit.DeepNeuronalFilter.for_chain(250.0),
           lambda f, i, j: f.filter(s[i:j], r[i:j]), n, a.repeat)
    report("DeepNeuronalFilter float=True", lambda: dnfkit.DeepNeuronalFilter.for_chain(250.0, float=True),
           lambda f, i, j: f.filter(s[i:j], r[i:j]), n, a.repeat)
    report("Chain (defaults at 250 Hz, all baselines)", lambda: dnfkit.Chain(250.0),
           lambda c, i, j: c.run(s[i:j], r[i:j], t[i:j]), n, a.repeat)
    sos = dnfkit.butter(4, [5.0, 40.0], "bandpass", fs=250.0)
    report("SosFilter (4 sections)", lambda: dnfkit.SosFilter(sos), lambda f, i, j: f.filter(s[i:j]), n, a.repeat)


if __name__ == "__main__":
    main()
