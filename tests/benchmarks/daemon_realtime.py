"""dnfkitd in real time (not a test): N channels of a DNF at fs, recording
on, one external client that must read every frame.

usage: daemon_realtime.py DNFKITD [--channels 200] [--fs 1000] [--taps 100]
                          [--seconds 20] [--threads 0] [--float] [--no-record]
                          [--realtime-priority 0]

The daemon replays a recording with real_time = true: frame k is due at the
schedule origin it reports on stderr plus k / fs (CLOCK_MONOTONIC, the
clock of time.monotonic_ns here). The client stamps each recv(); every
frame in it gets that stamp (an upper bound on its arrival). Added latency
= stamp - due time: the source's wake-up, the chains, the recorder, the
stream and loopback TCP. The first 2 s (start-up, warm-up) are left out.
It first prints the host's own wake-up lateness for 2 s
(wakeup_jitter.py), the floor under any latency measured here. Exit
status 1 unless p99 < 2 ms and every frame arrives: the counters must run without a gap, and the
daemon must report no dropped frames.
"""
import atexit
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loopback import connect, free_ports  # noqa: E402
from wakeup_jitter import lateness_ms, summary  # noqa: E402

import numpy as np


def arg(name, default, kind=float):
    return kind(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


DNFKITD = os.path.abspath(sys.argv[1])
# The host's own floor first: the daemon's p99 cannot be read below it.
print("host before the run:", summary(lateness_ms(2.0)), flush=True)
channels, fs, taps = arg("--channels", 200, int), arg("--fs", 1000, int), arg("--taps", 100, int)
seconds, threads = arg("--seconds", 20.0), arg("--threads", 0, int)
priority = arg("--realtime-priority", 0, int)
work = tempfile.mkdtemp(prefix="dnfkitd-rt-")
os.chdir(work)
t = np.arange(fs * 30) / fs
np.savetxt("rt.tsv", np.column_stack([np.arange(len(t)), 1e-4 * np.sin(2 * np.pi * 10 * t) + 2e-5 * np.sin(2 * np.pi * 77 * t),
                                      5e-5 * np.sin(2 * np.pi * 77 * t)]),
           delimiter="\t", header="index\tinner\touter", comments="")
port, meta = free_ports(2)
chans = f"[dnf]\ntaps = {taps}\n" + "".join(f'[[channel]]\nlabel = "c{i}"\nsignal = "inner"\nreference = "outer"\n'
                                           for i in range(channels))
if "--float" in sys.argv:
    chans = chans.replace("[dnf]\n", "[dnf]\nfloat = true\n", 1)
with open("rt.toml", "w") as f:
    f.write(f'[source]\ntype = "replay"\nfile = "rt.tsv"\nfs = {fs}\nreal_time = true\nloop = true\n{chans}'
            f'[processing]\nthreads = {threads}\nrealtime_priority = {priority}\n'
            f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\nslow_client = "disconnect"\n'
            + ("" if "--no-record" in sys.argv else "[record]\nfile = \"rt.bdf\"\n"))
d = subprocess.Popen([DNFKITD, "--config", "rt.toml"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
origin = []


def read_stderr():
    for line in d.stderr:
        m = re.search(r"real-time schedule from steady clock (\d+) ns", line)
        if m:
            origin.append(int(m.group(1)))
        else:
            sys.stderr.write(line)  # the daemon's own errors and warnings


threading.Thread(target=read_stderr, daemon=True).start()
atexit.register(lambda: d.poll() is None and (d.kill(), d.wait()))  # no daemon left looping on any exit
try:
    d.wait(timeout=1)
    sys.exit(f"dnfkitd exited at once with status {d.returncode} (its error is above)")
except subprocess.TimeoutExpired:
    pass
c = connect(port)
frame = 8 + 8 * channels
buf = bytearray(c.recv(32, socket.MSG_WAITALL))
assert len(buf) == 32, "no preamble"
# The loop only stamps and keeps what arrives (parsing waits for the end),
# so that the client's own work delays the stamps as little as it can.
received = []
end = time.monotonic() + seconds
while time.monotonic() < end:
    data = c.recv(1 << 20)
    received.append((time.monotonic_ns(), data))
    if not data:
        sys.exit("the daemon closed the stream (a slow client is disconnected: the client fell behind)")
buf = bytearray()
counters, stamps = [], []
for now, data in received:
    buf += data
    whole = len(buf) // frame
    if whole:
        block = np.frombuffer(bytes(buf[:whole * frame]), dtype=np.uint8).reshape(whole, frame)
        counters.append(block[:, :8].copy().view("<u8").ravel())
        stamps.append(np.full(whole, now, dtype=np.int64))
        del buf[:whole * frame]
m = connect(meta)
m.sendall(b'{"request": "status"}\n')
status = json.loads(m.makefile().readline())
d.terminate()
d.wait()
if not origin:
    sys.exit("the daemon reported no schedule origin")
k = np.concatenate(counters).astype(np.int64)
stamp = np.concatenate(stamps)
missing = int(np.count_nonzero(np.diff(k) != 1))
due = origin[0] + np.round(k * 1e9 / fs).astype(np.int64)
keep = k >= 2 * fs
lat = (stamp[keep] - due[keep]) / 1e6
dropped = status.get("frames_dropped_for_slow_clients", 0)
# Where the late frames are: their positions within the second (a
# once-per-second cause, such as the recorder's record, shows as one peak).
late = k[keep][lat > 2.0]
if len(late):
    hist = np.bincount((late % fs) * 10 // fs, minlength=10)
    print("frames over 2 ms by tenth of the second:", " ".join(str(int(h)) for h in hist))
print(f"dnfkitd real time: {channels} channels x {taps}-tap DNF ({'float' if '--float' in sys.argv else 'double'}) at {fs} Hz, recording {'off' if '--no-record' in sys.argv else 'on'}, realtime priority {priority}, threads "
      f"{status.get('counters', {}).get('threads', '?')}: {len(k)} frames read, {missing} counter jumps, {dropped} dropped, "
      f"added latency p50 {np.percentile(lat, 50):.3f} ms, p99 {np.percentile(lat, 99):.3f} ms, "
      f"max {lat.max():.3f} ms (after the first 2 s)")
h = status.get("counters", {}).get("frame_handling_ms", {})
if h:
    # The daemon's own part (arrival at the source to the stream, whole run):
    # a tail here and not in it is scheduling or the network.
    print(f"the daemon's own handling per frame: p50 {h['p50']:.3f} ms, p99 {h['p99']:.3f} ms, "
          f"p99.9 {h['p999']:.3f} ms, max {h['max']:.3f} ms")
sys.exit(1 if missing or dropped or np.percentile(lat, 99) >= 2.0 else 0)
