#!/usr/bin/env python3
"""What idle feeds cost dnfkit's LSL outlet in CPU time.

dnfkit's LSL peer (tests/lsl/peer.cpp) is an outlet of C channels at R Hz
with no inlet. The outlet's CPU time (user + system, /proc/PID/stat) is
measured over SECONDS, first alone, then with IDLE feed requests open that
never read (a small receive window) and ZERO that ask for a zero buffer, as
the interop scenario idle_feeds opens them; both in the same run, so the
ratio compares like with like.

  idle_feed_cpu.py PEER [--rate 1000] [--channels 8] [--idle 200] [--zero 40] [--seconds 10]

A benchmark tool, not a test (it needs real time and a quiet machine).
"""
import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lsl"))
from interop import LOOPBACK_CFG  # noqa: E402  (the interop suite's loopback-only lsl_api.cfg)


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime


def measure(pid, seconds):
    before, start = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pid) - before) / (time.monotonic() - start)


def closed_by_peer(s):
    """Whether the outlet closed the connection (what it sent before is left unread)."""
    s.setblocking(False)
    try:
        while True:
            data = s.recv(65536)
            if not data:
                return True
    except (BlockingIOError, InterruptedError):
        return False
    except OSError:
        return True


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("peer")
    parser.add_argument("--rate", type=float, default=1000)
    parser.add_argument("--channels", type=int, default=8)
    parser.add_argument("--idle", type=int, default=200)
    parser.add_argument("--zero", type=int, default=40)
    parser.add_argument("--seconds", type=float, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="dnfkit-idle-cpu-") as work:
        cfg = os.path.join(work, "lsl_api.cfg")
        with open(cfg, "w") as f:
            f.write(LOOPBACK_CFG)
        env = dict(os.environ, LSLAPICFG=cfg)
        out = subprocess.Popen([args.peer, "outlet", "--name", "dnfkit-idle-cpu", "--channels", str(args.channels),
                                "--rate", str(args.rate), "--samples", "0", "--wait-inlets", "0"],
                               env=env, stdout=subprocess.PIPE, text=True)
        try:
            ready = dict(kv.split("=", 1) for kv in out.stdout.readline().split()[1:])
            time.sleep(1)
            alone = measure(out.pid, args.seconds)
            feeds = []
            for k in range(args.idle + args.zero):
                s = socket.socket()
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connecting: the window stays small
                s.connect(("127.0.0.1", int(ready["data_port"])))
                buffer = 0 if k >= args.idle else 1000
                s.sendall(("LSL:streamfeed/110 " + ready["uid"] + "\r\nNative-Byte-Order: 1234\r\nValue-Size: 8\r\n"
                           f"Max-Buffer-Length: {buffer}\r\n\r\n").encode())
                feeds.append(s)
            time.sleep(1)
            busy = measure(out.pid, args.seconds)
            closed = sum(1 for s in feeds if closed_by_peer(s))
            for s in feeds:
                s.close()
        finally:
            out.kill()
            out.wait()
    print(f"outlet at {args.rate:g} Hz x {args.channels}: CPU {100 * alone:.2f} % of a core alone, "
          f"{100 * busy:.2f} % with {args.idle} never-reading and {args.zero} zero-buffer feeds "
          f"({busy / alone:.2f} x; the outlet had closed {closed} of them by the end)" if alone > 0
          else f"alone {alone}, with feeds {busy}")


if __name__ == "__main__":
    sys.exit(main())
