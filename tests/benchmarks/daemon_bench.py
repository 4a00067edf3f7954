"""dnfkitd benchmarks (not a test): end-to-end latency and channel capacity.

usage: daemon_bench.py DNFKITD ATTYS_EMULATOR [--seconds 30]

Latency: the emulator logs when it writes each line that sets DIN0
(CLOCK_MONOTONIC); the client notes when the frame of that sample arrives
(its trigger channel, which the chain delays by D samples, so D / fs is
taken off: the filter's inherent delay is not latency). p50 / p99.

Capacity: the daemon replays a 1 kHz recording as fast as it can with N
cleaned channels (100-tap DNF each, recording on, one client); samples per
second x N / fs is how many channels it keeps up with in real time at fs,
on the one core its acquisition thread uses.
"""
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from loopback import connect, free_ports  # noqa: E402
import time

import numpy as np

DNFKITD, EMULATOR = (os.path.abspath(p) for p in sys.argv[1:3])
seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 30.0
work = tempfile.mkdtemp(prefix="dnfkitd-bench-")
os.chdir(work)


# --- latency ---------------------------------------------------------------
fs = 250
rng = np.random.default_rng(1)
n = int(fs * 120)
trigger = np.zeros(n)
k = 50
while k < n:
    trigger[k] = 1
    k += int(rng.integers(20, 40))
t = np.arange(n) / fs
np.savetxt("lat.tsv", np.column_stack([np.arange(n), 1e-4 * np.sin(2 * np.pi * 10 * t), 5e-5 * np.sin(60 * t), trigger]),
           delimiter="\t", header="index\tinner\touter\ttrigger", comments="")
link = os.path.join(work, "attys")
emu = subprocess.Popen([EMULATOR, "--link", link, "--file", "lat.tsv", "--emit-log", "emits.tsv"], stdout=subprocess.DEVNULL)
time.sleep(0.3)
port, meta = free_ports(2)
with open("lat.toml", "w") as f:
    f.write(f'[source]\ntype = "attys"\ndevice = "{link}"\nrate = {fs}\n[[channel]]\nlabel = "Cz"\nsignal = "ch1"\n'
            f'reference = "ch2"\n[channel.dnf]\ntaps = 100\n[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n'
            f'trigger = "din"\n[record]\nfile = "lat.bdf"\n')
d = subprocess.Popen([DNFKITD, "--config", "lat.toml"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
c = connect(port)
m = connect(meta)
m.sendall(b'{"request": "metadata"}\n')
delay = json.loads(m.makefile().readline())["channels"][0]["filter"]["delay_samples"]
buf = b""
edges = []  # (counter, receive time ns)
last = 0.0
end = time.time() + seconds
size = 8 + 16
while time.time() < end:
    data = c.recv(1 << 16)
    now = time.monotonic_ns()
    buf += data
    whole = (len(buf) - 32) // size if len(buf) >= 32 else 0
    for i in range(whole):
        counter, _, trig = struct.unpack("<Qdd", buf[32 + i * size:32 + (i + 1) * size])
        if trig > 0.5 and last <= 0.5:
            edges.append((counter, now))
        last = trig
    buf = buf[:32] + buf[32 + whole * size:]
d.terminate()
d.wait()
emu.terminate()
emu.wait()
emits = np.loadtxt("emits.tsv", ndmin=2)
emitted = {int(s): int(ns) for s, ns in emits}
# Align the emulator's sample index with the stream's counter: the offset
# that matches the most edges (the pulse intervals are irregular).
cands = {}
for s in list(emitted)[:400]:
    o = s - (edges[0][0] - delay)
    cands[o] = sum(1 for cnt, _ in edges if (cnt - delay + o) in emitted)
offset = max(cands, key=cands.get)
lat = np.array([(ns - emitted[cnt - delay + offset]) / 1e6 - delay / fs * 1e3 for cnt, ns in edges
                if (cnt - delay + offset) in emitted])
print(f"latency emulator write -> client receive, excluding the DNF delay ({delay} samples): "
      f"p50 {np.percentile(lat, 50):.2f} ms, p99 {np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms "
      f"over {len(lat)} triggers (fs {fs} Hz, 100-tap DNF, recording on)")

# --- capacity --------------------------------------------------------------
for rate in (500, 1000):
    tt = np.arange(rate * 60) / rate
    np.savetxt("cap.tsv", np.column_stack([np.arange(len(tt)), 1e-4 * np.sin(2 * np.pi * 10 * tt), 5e-5 * np.sin(60 * tt)]),
               delimiter="\t", header="index\tinner\touter", comments="")
    for channels in (4, 16):
        port, meta = free_ports(2)
        chans = "[dnf]\ntaps = 100\n" + "".join(f'[[channel]]\nlabel = "c{i}"\nsignal = "inner"\nreference = "outer"\n'
                                                  for i in range(channels))
        with open("cap.toml", "w") as f:
            f.write(f'[source]\ntype = "replay"\nfile = "cap.tsv"\nfs = {rate}\nreal_time = false\nloop = true\n{chans}'
                    f'[stream]\nport = {port}\nmetadata_port = {meta}\nqueue_seconds = 5\n[record]\nfile = "cap.bdf"\n')
        d = subprocess.Popen([DNFKITD, "--config", "cap.toml"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        c = connect(port)
        c.settimeout(0.05)

        def last_sample():
            mm = connect(meta)
            mm.sendall(b'{"request": "status"}\n')
            s = json.loads(mm.makefile().readline())["counters"]["last_sample"]
            mm.close()
            return s

        def drain(sec):
            end = time.time() + sec
            while time.time() < end:
                try:
                    c.recv(1 << 20)
                except socket.timeout:
                    pass

        drain(1.0)
        s0, t0 = last_sample(), time.time()
        drain(4.0)
        s1, t1 = last_sample(), time.time()
        d.terminate()
        d.wait()
        per_second = (s1 - s0) / (t1 - t0)
        print(f"capacity at {rate} Hz with {channels} channels: {per_second:.0f} samples/s = "
              f"{per_second / rate:.1f}x real time -> about {int(channels * per_second / rate)} channels in real time")
