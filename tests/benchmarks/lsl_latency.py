#!/usr/bin/env python3
"""Latency of LSL through dnfkit's outlet and inlet, against liblsl's own (issue 25).

    python3 tests/benchmarks/lsl_latency.py [--build build] [--seconds 5]

For 8 and 64 channels at 1 kHz, the time from a sample's push at an outlet
(its timestamp: lsl_local_clock() at the push) to its pull at an inlet on
the same host, p50/p99/max, for the four pairs of dnfkit's and liblsl's
outlets and inlets. Builds liblsl from ../shared/vendor into BUILD/lsl-ref
as the interoperability tests do (tests/lsl/interop.py), and runs in a
network namespace of its own when it can. A benchmark, not a test: it
asserts nothing. The daemon's end-to-end figure (a liblsl outlet into
dnfkitd's inlet source, cleaned, out of its outlet to a liblsl inlet) needs
the daemon's LSL sink and source (the lead's wiring).
"""

import argparse
import os
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "lsl"))
import interop  # noqa: E402


def fields(line):
    return dict(p.split("=", 1) for p in line.split()[1:] if "=" in p)


def measure(outlet_kind, inlet_kind, channels, seconds, peer, partner, env):
    rate = 1000
    samples = seconds * rate
    name = f"lat-{outlet_kind}-{inlet_kind}-{channels}"
    if outlet_kind == "dnfkit":
        out_cmd = [peer, "outlet", "--name", name, "--channels", str(channels), "--rate", str(rate), "--samples",
                   str(samples + 2000), "--wait-inlets", "1", "--source-id", name]
    else:
        out_cmd = [partner, "outlet", "--name", name, "--source-id", name, "--channels", str(channels), "--rate", str(rate),
                   "--samples", str(samples + 2000)]
    if inlet_kind == "dnfkit":
        in_cmd = [peer, "latency", "--query", f"name='{name}'", "--samples", str(samples)]
    else:
        in_cmd = [partner, "latency", "--by", "name", "--value", name, "--samples", str(samples)]
    processes = []
    try:
        out = interop.Process(outlet_kind + "-outlet", out_cmd, env)
        processes.append(out)
        out.wait_line("ready", 10)
        inlet = interop.Process(inlet_kind + "-inlet", in_cmd, env)
        processes.append(inlet)
        return fields(inlet.finish(seconds + 60))
    finally:
        for p in processes:
            p.kill()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", default="build")
    parser.add_argument("--seconds", type=int, default=5)
    parser.add_argument("--vendor", default=os.path.join(here, "..", "..", "..", "shared", "vendor"))
    args = parser.parse_args()
    build = os.path.abspath(args.build)
    vendor = os.path.abspath(args.vendor)
    if not os.path.exists(os.path.join(vendor, interop.TARBALL)):
        print(f"skip: {vendor}/{interop.TARBALL} is missing")
        return 77
    partner = interop.ensure_built(vendor, os.path.join(build, "lsl-ref"), os.path.join(here, "..", "lsl", "partner"))
    peer = os.path.join(build, "tests", "dnfkit_lsl_peer")
    if os.environ.get("DNFKIT_LSL_NETNS") != "1" and interop.can_unshare():
        return subprocess.run(["unshare", "-n", "--", "sh", "-c", 'ip link set lo up && exec "$@"', "sh", sys.executable,
                               os.path.abspath(__file__)] + sys.argv[1:],
                              env=dict(os.environ, DNFKIT_LSL_NETNS="1")).returncode
    import tempfile
    with tempfile.TemporaryDirectory() as work:
        cfg = os.path.join(work, "lsl_api.cfg")
        with open(cfg, "w") as f:
            f.write(interop.LOOPBACK_CFG)
        env = dict(os.environ, LSLAPICFG=cfg)
        print(f"push-to-pull latency on this host's loopback, 1 kHz, {args.seconds} s per row (ms)")
        print(f"{'outlet':8} {'inlet':8} {'channels':>8} {'p50':>8} {'p99':>8} {'max':>8}")
        for channels in (8, 64):
            for outlet_kind, inlet_kind in (("liblsl", "liblsl"), ("dnfkit", "liblsl"), ("liblsl", "dnfkit"), ("dnfkit", "dnfkit")):
                r = measure(outlet_kind, inlet_kind, channels, args.seconds, peer, partner, env)
                print(f"{outlet_kind:8} {inlet_kind:8} {channels:8d} {float(r['p50_ms']):8.3f} {float(r['p99_ms']):8.3f} "
                      f"{float(r['max_ms']):8.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
