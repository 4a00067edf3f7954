#!/usr/bin/env python3
"""Latency of LSL through dnfkit's outlet and inlet, against liblsl's own (issue 25).

    python3 tests/benchmarks/lsl_latency.py [--build build] [--seconds 5]

For 8 and 64 channels at 1 kHz, the time from a sample's push at an outlet
(its timestamp: lsl_local_clock() at the push) to its pull at an inlet on
the same host, p50/p99/max, for the four pairs of dnfkit's and liblsl's
outlets and inlets. Builds liblsl from ../shared/vendor into BUILD/lsl-ref
as the interoperability tests do (tests/lsl/interop.py), and runs in a
network namespace of its own when it can. A benchmark, not a test: it
asserts nothing. Then the daemon's path: a liblsl outlet of C channels as the
amplifier, dnfkitd's [source] type = "lsl" cleaning C/2 channels (signal
2k+1, reference 2k+2, the 1 kHz defaults: 200 taps, 3 layers) and its
[lsl] outlet read by a liblsl inlet: the outlet keeps the amplifier's
timestamps, so the figure is from the push at the amplifier to the cleaned
value's pull, the daemon's chains and both hops included. Beside it the
same frames through the TCP stream: a Python client stamps each frame's
arrival (CLOCK_MONOTONIC, liblsl's clock) and a liblsl inlet of the outlet
gives each frame's amplifier stamp, matched by the cleaned values (the TCP
frames carry none; the Python client's own reading adds to its figure).

    python3 tests/benchmarks/lsl_latency.py --daemon build/daemon/dnfkitd
"""

import argparse
import os
import struct
import subprocess
import sys
import time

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


def percentiles(latencies):
    latencies = sorted(latencies)
    return {"p50_ms": 1e3 * latencies[len(latencies) // 2], "p99_ms": 1e3 * latencies[len(latencies) * 99 // 100],
            "max_ms": 1e3 * latencies[-1], "matched": len(latencies)}


def measure_daemon(channels, seconds, partner, daemon, env, work):
    rate = 1000
    samples = seconds * rate
    name = f"lat-amp-{channels}"
    processes = []
    try:
        amp = interop.Process("liblsl-amp", [partner, "outlet", "--name", name, "--source-id", name, "--channels",
                                             str(channels), "--rate", str(rate), "--samples", "0"], env)
        processes.append(amp)
        amp.wait_line("ready", 10)
        port, meta = interop.free_ports(2)
        config = os.path.join(work, f"lat-{channels}.toml")
        with open(config, "w") as f:
            f.write(f'[source]\ntype = "lsl"\nquery = "name=\'{name}\'"\ntimeout = 10\nconfig = "{env["LSLAPICFG"]}"\n')
            for k in range(channels // 2):
                f.write(f'[[channel]]\nlabel = "C{k + 1}"\nsignal = "{2 * k + 1}"\nreference = "{2 * k + 2}"\n')
            f.write(f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n'
                    f'[lsl]\nenabled = true\nname = "{name}-clean"\nconfig = "{env["LSLAPICFG"]}"\n')
        d = interop.Process("dnfkitd", [daemon, "--config", config], env)
        processes.append(d)
        d.wait_line("dnfkitd ", 30)
        tcp = interop.TcpReader(port)
        record = interop.Process("liblsl-record", [partner, "record", "--by", "name", "--value", f"{name}-clean",
                                                   "--samples", str(samples)], env)
        processes.append(record)
        inlet = interop.Process("liblsl-inlet", [partner, "latency", "--by", "name", "--value", f"{name}-clean",
                                                 "--samples", str(samples)], env)
        processes.append(inlet)
        lsl = fields(inlet.finish(seconds + 60))
        record.finish(seconds + 60)
        time.sleep(0.2)
        arrived = tcp.arrivals()
        matched = []  # (amplifier stamp, TCP arrival)
        for line in record.lines:
            parts = line.split()
            if parts[:1] != ["sample"] or len(parts) < 4:
                continue
            key = struct.pack("<d", float.fromhex(parts[2])) + struct.pack("<d", float.fromhex(parts[3]))
            if key in arrived:
                matched.append((float.fromhex(parts[1]), arrived[key]))
        # The first half second is the Python client's start (its reads wait while the
        # inlets' processes are forked), not the stream's: left out.
        first = min(stamp for stamp, _ in matched)
        return lsl, percentiles([arrival - stamp for stamp, arrival in matched if stamp >= first + 0.5])
    finally:
        for p in processes:
            p.kill()


def main():
    sys.setswitchinterval(1e-4)  # the TCP client thread stamps arrivals: let it run when data comes
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", default="build")
    parser.add_argument("--seconds", type=int, default=5)
    parser.add_argument("--daemon", help="dnfkitd: also measure through it")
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
        if args.daemon:
            print("through dnfkitd (liblsl amplifier -> [source] lsl -> C/2 chains -> [lsl] outlet -> liblsl inlet)")
            for channels in (8, 64):
                lsl, tcp = measure_daemon(channels, args.seconds, partner, os.path.abspath(args.daemon), env, work)
                for label, r in (("liblsl", lsl), ("tcp", tcp)):
                    print(f"{'dnfkitd':8} {label:8} {channels:8d} {float(r['p50_ms']):8.3f} {float(r['p99_ms']):8.3f} "
                          f"{float(r['max_ms']):8.3f}" + (f"  ({r['matched']} frames matched)" if 'matched' in r else ""),
                          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
