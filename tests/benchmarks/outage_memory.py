#!/usr/bin/env python3
"""What an outage costs dnfkitd in memory at a high declared rate.

dnfkit's LSL peer (tests/lsl/peer.cpp) is an outlet of C channels at R Hz;
dnfkitd reads it ([source] type = "lsl", taps 10 so that the chain keeps up)
and streams to one TCP client without counters, which reads everything. After
WARM s the outlet is stopped (SIGSTOP) for OUTAGE s and continued: the daemon
sees a gap of about OUTAGE * R instants, which it restarts (longer than
bridge_seconds), and the client gets one NaN frame per lost instant. The
daemon's RSS (VmRSS) is sampled every 0.1 s; the figure is its peak over
the outage and the 10 s after, minus its RSS just before.

  outage_memory.py DNFKITD PEER [--rate 100000] [--channels 2] [--outage 5]

A benchmark tool, not a test (it needs 30 s and real-time rates).
"""
import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from loopback import connect, free_ports  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lsl"))
from interop import LOOPBACK_CFG  # noqa: E402  (the interop suite's loopback-only lsl_api.cfg)


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dnfkitd")
    p.add_argument("peer")
    p.add_argument("--rate", type=float, default=100000)
    p.add_argument("--channels", type=int, default=2)
    p.add_argument("--outage", type=float, default=5)
    p.add_argument("--warm", type=float, default=8)
    a = p.parse_args()
    work = tempfile.mkdtemp(prefix="dnfkit-outage-")
    cfg = os.path.join(work, "lsl_api.cfg")
    port, meta = free_ports(2)
    with open(cfg, "w") as f:
        f.write(LOOPBACK_CFG)
    env = dict(os.environ, LSLAPICFG=cfg)
    toml = os.path.join(work, "d.toml")
    with open(toml, "w") as f:
        f.write(f'[source]\ntype = "lsl"\nquery = "name=\'outage\'"\n'
                f'[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n[dnf]\ntaps = 10\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\n')
    peer = subprocess.Popen([a.peer, "outlet", "--name", "outage", "--channels", str(a.channels), "--rate", str(a.rate),
                             "--samples", "0"], env=env, stdout=subprocess.DEVNULL)
    daemon = subprocess.Popen([a.dnfkitd, "--config", toml], env=env, stdout=subprocess.DEVNULL,
                              stderr=open(os.path.join(work, "d.log"), "w"))
    received = [0]
    stop = threading.Event()

    def client():
        s = connect(port, timeout=20)  # the daemon opens its port once the stream is found
        s.settimeout(1)
        while not stop.is_set():
            try:
                data = s.recv(1 << 20)
            except socket.timeout:
                continue
            if not data:
                break
            received[0] += len(data)

    t = threading.Thread(target=client, daemon=True)
    t.start()
    try:
        time.sleep(a.warm)
        before = rss_kib(daemon.pid)
        peer.send_signal(signal.SIGSTOP)
        peak = before
        end_outage = time.time() + a.outage
        while time.time() < end_outage:
            peak = max(peak, rss_kib(daemon.pid))
            time.sleep(0.1)
        peer.send_signal(signal.SIGCONT)
        end = time.time() + 10
        while time.time() < end:
            peak = max(peak, rss_kib(daemon.pid))
            time.sleep(0.1)
        after = rss_kib(daemon.pid)
    finally:
        stop.set()
        for proc in (daemon, peer):
            proc.send_signal(signal.SIGCONT)
            proc.terminate()
        for proc in (daemon, peer):
            proc.wait(timeout=10)
    log = open(os.path.join(work, "d.log")).read()
    gaps = [line for line in log.splitlines() if "gap" in line or "restart" in line or "lost" in line or "stall" in line]
    print(f"rate {a.rate:g} Hz, {a.channels} channels, outage {a.outage:g} s: RSS before {before / 1024:.1f} MiB, "
          f"peak {peak / 1024:.1f} MiB (+{(peak - before) / 1024:.1f}), 10 s after {after / 1024:.1f} MiB; "
          f"the client read {received[0] / 1e6:.1f} MB")
    for line in gaps[-3:]:
        print("  log:", line)


if __name__ == "__main__":
    main()
