#!/usr/bin/env python3
"""What a viewer of dnfkitd's live view ([web]) costs the stream (issue 26).

usage: web_view_cost.py --dnfkitd build/daemon/dnfkitd --dnfkit build/tools/dnfkit
                        [--channels 64] [--fs 1000] [--seconds 20] [--rounds 3] [--browser]

A simulated cap of N compound electrodes (`dnfkit sim --electrodes`) is
replayed at real-time pace through N chains with the view on. Each round runs
the daemon, one way after the other: nobody watching; a viewer that
reads every WebSocket message, in a process under SCHED_IDLE (a browser elsewhere
on the network: what the daemon itself does for a viewer); and, with --browser, Debian's chromium on
this machine showing every panel (which also shares this machine's cores);
and without [web] at all.
Each run reports the daemon's handling time (frame_handling_ms: a frame's
arrival at the source to its hand-over to the sinks) p50 and p99 over the
whole run, samples lost and the view's dropped frames; with the browser, the
page's redraw intervals (requestAnimationFrame, p50/p99) and how far its last
sample lags the daemon's. The summary gives the medians over the rounds and
the ratios against the run without a viewer in the same round.
"""
import argparse
import base64
import json
import os
import shutil
import signal
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from loopback import connect, free_ports  # noqa: E402


def request_status(meta):
    s = connect(meta)
    s.sendall(b'{"request": "status"}\n')
    line = s.makefile().readline()
    s.close()
    reply = json.loads(line)
    return reply.get("counters", reply)


VIEWER = r"""
import base64, os, socket, sys, time
# On this machine it stands for a browser elsewhere: the daemon's cost, not the client's.
os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
s = socket.create_connection(("127.0.0.1", int(sys.argv[1])), timeout=5)
key = base64.b64encode(os.urandom(16)).decode()
s.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
total, end = 0, time.monotonic() + float(sys.argv[2])
s.settimeout(0.5)
while time.monotonic() < end:
    try:
        chunk = s.recv(1 << 20)
    except socket.timeout:
        continue
    if not chunk:
        break
    total += len(chunk)
print(total)
"""


class SocketViewer:
    """A WebSocket client in a process of its own (SCHED_IDLE) that reads everything the view sends."""

    def __init__(self, port, seconds):
        self.seconds = seconds
        self.process = subprocess.Popen([sys.executable, "-c", VIEWER, str(port), str(seconds)], stdout=subprocess.PIPE, text=True)

    def stop(self):
        out, _ = self.process.communicate(timeout=self.seconds + 10)
        self.bytes = int(out.strip() or 0)


def run_once(args, work, edf, mode):
    port, meta, web = free_ports(3)
    config = os.path.join(work, f"{mode}.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "replay"\nfile = "{edf}"\n')
        for k in range(1, args.channels + 1):
            f.write(f'[[channel]]\nlabel = "E{k}"\nsignal = "inner{k}"\nreference = "outer{k}"\n')
        f.write(f'[stream]\nport = {port}\nmetadata_port = {meta}\n')
        if mode != "web off":
            f.write(f'[web]\nenabled = true\nport = {web}\n')
    log = open(os.path.join(work, f"{mode}.log"), "w")
    daemon = subprocess.Popen([args.dnfkitd, "--config", config], stdout=log, stderr=subprocess.STDOUT)
    result = {"mode": mode}
    viewer = browser = None
    try:
        time.sleep(1.0)
        if mode == "socket viewer":
            viewer = SocketViewer(web, args.seconds + 1)
        elif mode == "chromium":
            from selenium import webdriver
            from selenium.webdriver.chrome.service import Service
            options = webdriver.ChromeOptions()
            for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,900", "--disable-dev-shm-usage"):
                options.add_argument(a)
            browser = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
            browser.get(f"http://127.0.0.1:{web}/")
        time.sleep(args.seconds)
        if browser:
            # Redraw intervals over 5 s, and the page's lag behind the daemon.
            intervals = browser.execute_async_script("""
                const done = arguments[0], t = [];
                function step(now) { t.push(now); if (now - t[0] < 5000) requestAnimationFrame(step);
                  else done(t.slice(1).map((x, i) => x - t[i])); }
                requestAnimationFrame(step);""")
            intervals.sort()
            result["raf_p50_ms"] = intervals[len(intervals) // 2]
            result["raf_p99_ms"] = intervals[int(0.99 * (len(intervals) - 1))]
            page = browser.execute_script("return window.dnfkitView.latest().sample")
            result["page_lag_s"] = (request_status(meta)["last_sample"] - page) / args.fs
            result["panels"] = len(browser.execute_script("return window.dnfkitView.channels()"))
        status = request_status(meta)
        result["p50_ms"] = status["frame_handling_ms"]["p50"]
        result["p99_ms"] = status["frame_handling_ms"]["p99"]
        result["frames"] = status["frame_handling_ms"]["frames"]
        result["lost"] = status["samples_lost"]
        result["view_dropped"] = status.get("web", {}).get("frames_dropped", 0)
        result["viewers"] = status.get("web", {}).get("viewers", 0)
        if viewer:
            viewer.stop()
            result["viewer_kB_per_s"] = viewer.bytes / 1000 / args.seconds
    finally:
        if browser:
            browser.quit()
        daemon.send_signal(signal.SIGTERM)
        daemon.wait(15)
    return result


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dnfkitd", required=True)
    p.add_argument("--dnfkit", required=True)
    p.add_argument("--channels", type=int, default=64)
    p.add_argument("--fs", type=float, default=1000)
    p.add_argument("--seconds", type=float, default=20)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--browser", action="store_true", help="also chromium on this machine")
    args = p.parse_args()
    work = tempfile.mkdtemp(prefix="dnfkit-webcost-")
    try:
        edf = os.path.join(work, "cap.edf")
        subprocess.run([args.dnfkit, "sim", "--electrodes", str(args.channels), "--fs", str(args.fs), "--seconds",
                        str(args.seconds + 40), "-o", edf], check=True, capture_output=True)
        modes = ["no viewer", "socket viewer", "web off"] + (["chromium"] if args.browser else [])
        runs = {m: [] for m in modes}
        for r in range(args.rounds):
            for m in modes:
                res = run_once(args, work, edf, m)
                runs[m].append(res)
                print(f"round {r + 1} {m:14s} " + " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                                           for k, v in res.items() if k != "mode"), flush=True)
        base = runs["no viewer"]
        print(f"\n{args.channels} channels at {args.fs:g} Hz, {args.seconds:g} s per run, {args.rounds} rounds "
              "(medians; ratios against the run without a viewer in the same round):")
        for m in modes:
            p50 = statistics.median(x["p50_ms"] for x in runs[m])
            p99 = statistics.median(x["p99_ms"] for x in runs[m])
            r50 = statistics.median(x["p50_ms"] / b["p50_ms"] for x, b in zip(runs[m], base))
            r99 = statistics.median(x["p99_ms"] / b["p99_ms"] for x, b in zip(runs[m], base))
            extra = ""
            if m == "chromium":
                extra = (f", page redraw p50 {statistics.median(x['raf_p50_ms'] for x in runs[m]):.1f} ms "
                         f"p99 {statistics.median(x['raf_p99_ms'] for x in runs[m]):.1f} ms, "
                         f"lag {statistics.median(x['page_lag_s'] for x in runs[m]):.2f} s")
            print(f"  {m:14s} handling p50 {p50:.4f} ms ({r50:.3f}x), p99 {p99:.4f} ms ({r99:.3f}x), "
                  f"lost {sum(x['lost'] for x in runs[m])}, view dropped {sum(x['view_dropped'] for x in runs[m])}{extra}")
    finally:
        if os.environ.get("KEEP"):
            print("kept", work)
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
