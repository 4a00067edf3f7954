"""dnfkitd on a lossy link (issue 12), on loopback and ptys only.

usage: live_gaps.py DNFKITD DNFKIT ATTYS_EMULATOR

Scenarios run two at a time (each is an emulator and a daemon in real time):
1. one line in 50 lost, against the same link without losses: the cleaned
   stream stays within 2x the clean link's RMS after the warm-up, with no run
   of zeros, and `dnfkit clean` on the recording reproduces it bit for bit;
2. a 4 s stall: counted as the 4 s it was, the recording in step with real
   time, the stream bit-identical to `dnfkit clean` on the recording, and a
   fast client without counters (queue 1 s, slow clients disconnected) gets
   every frame and keeps its connection;
3. a link that delivers only LF-terminated lines: the watchdog reports it
   (reconnects, lost samples), and no recording without data is left;
4. SIGTERM: the padding of the last record is annotated;
5. a client that stops reading is disconnected after stuck_client_seconds.
"""
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import atexit

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks  # noqa: E402
from loopback import connect, free_ports  # noqa: E402
import json  # noqa: E402
import numpy as np  # noqa: E402

check = Checks()
DNFKITD, DNFKIT, EMULATOR = (os.path.abspath(p) for p in sys.argv[1:4])
work = tempfile.mkdtemp(prefix="dnfkitd-gaps-")
atexit.register(shutil.rmtree, work, ignore_errors=True)
os.chdir(work)
children = []
atexit.register(lambda: [p.kill() for p in children if p.poll() is None])
FS = 250
WARMUP = 3 * FS / 0.5 + FS / 5  # the default warm-up: pre-filter settling + taps


def start(cmd, log):
    p = subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT)
    children.append(p)
    return p


def stop(p):
    p.send_signal(signal.SIGTERM)
    try:
        return p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        return None


class Run:
    """An emulator with `faults` and a daemon recording to NAME.bdf, with a reader."""

    def __init__(self, name, faults, counter=True, stream=""):
        self.name = name
        self.link = os.path.join(work, name + ".pty")
        self.emu = start([EMULATOR, "--link", self.link, "--seconds", "60", "--seed", "7"] + faults, name + "-emu.log")
        time.sleep(0.3)
        self.port, self.meta = free_ports(2)
        with open(name + ".toml", "w") as f:
            f.write(f'[source]\ntype = "attys"\ndevice = "{self.link}"\nrate = {FS}\n'
                    f'[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n'
                    f'[stream]\nport = {self.port}\nmetadata_port = {self.meta}\ncounter = {str(counter).lower()}\n'
                    f'{stream}\n[record]\nfile = "{name}.bdf"\n')
        self.daemon = start([DNFKITD, "--config", name + ".toml"], name + ".log")
        self.sock = connect(self.port)
        self.sock.settimeout(0.2)
        self.buf = b""
        self.counter = counter
        self.started = time.time()

    def read(self):
        try:
            data = self.sock.recv(1 << 16)
            self.buf += data
            return bool(data)
        except socket.timeout:
            return True

    def metadata(self):
        m = connect(self.meta)
        m.sendall(b'{"request": "metadata"}\n')
        line = m.makefile().readline()
        m.close()
        return json.loads(line)

    def finish(self):
        self.meta_all = self.metadata()
        self.status = self.meta_all["counters"]
        self.rc = stop(self.daemon)
        stop(self.emu)
        n = struct.unpack("<I", self.buf[12:16])[0]
        size = 8 * n + (8 if self.counter else 0)
        body = self.buf[32:]
        fmt = f"<{'Q' if self.counter else ''}{n}d"
        self.frames = [struct.unpack(fmt, body[i * size:(i + 1) * size]) for i in range(len(body) // size)]


def read_together(runs, seconds):
    end = time.time() + seconds
    while time.time() < end:
        for r in runs:
            r.read()
    for r in runs:
        r.finish()


def cleaned_by_tool(run):
    """`dnfkit clean` on the run's recording with its configuration: the DNF column."""
    out = subprocess.run([DNFKIT, "clean", run.name + ".bdf", "-o", run.name + ".tsv", "--config", run.name + ".toml",
                          "--signal-column", "1", "--reference-column", "2", "--trigger-column", "3", "-q"],
                         capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stderr)
        return None
    with open(run.name + ".tsv") as f:
        header = f.readline().rstrip("\n").split("\t")
    return np.loadtxt(run.name + ".tsv", skiprows=1, ndmin=2)[:, header.index(header[1] + "_dnf")]  # the signal's label, then _dnf


def bit_identical(run, ref, name):
    idx = np.array([f[0] for f in run.frames])
    got = np.array([f[1] for f in run.frames])
    ok = ref is not None and len(ref) > idx[-1] and np.array_equal(got.view(np.uint64), ref[idx].view(np.uint64))
    differ = -1 if ref is None or len(ref) <= idx[-1] else int(np.sum(got.view(np.uint64) != ref[idx].view(np.uint64)))
    check(ok, f"{name}: the stream equals `dnfkit clean` on the recording bit for bit "
              f"({len(idx)} frames, {differ} differ)")


def longest_zero_run(x):
    best = cur = 0
    for v in x:
        cur = cur + 1 if v == 0.0 else 0
        best = max(best, cur)
    return best


# --- 1. one line in 50 lost, against a clean link ------------------------------
clean = Run("clean", [], stream="stuck_client_seconds = 1.0")
lossy = Run("lossy", ["--drop", "0.02"])
# A reader that takes nothing: a small receive buffer, never read.
stuck = socket.socket()
stuck.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
stuck.connect(("127.0.0.1", clean.port))
read_together([clean, lossy], 16.0)
check(len(clean.meta_all["clients"]) == 1 and clean.meta_all["clients"][0]["sent"] > 3000,
      f"a client that takes nothing is disconnected after 1 s stuck, the reading one stays ({clean.meta_all['clients']})")
stuck.close()
after = lambda run: np.array([f[1] for f in run.frames if f[0] > WARMUP])  # noqa: E731
rms_clean, rms_lossy = np.sqrt(np.mean(after(clean) ** 2)), np.sqrt(np.mean(after(lossy) ** 2))
lost = lossy.status["samples_lost"]
check(lost > 0.01 * (lossy.status["last_sample"] + 1), f"the lossy link lost samples ({lost})")
check(np.all(np.isfinite(after(lossy))) and rms_lossy < 2 * rms_clean,
      f"2 % lost: cleaned RMS {rms_lossy:.3g} V within 2x the clean link's {rms_clean:.3g} V after the warm-up")
check(longest_zero_run(after(lossy)) < 3, "2 % lost: no run of zeros in the cleaned stream after the warm-up")
bridged = [g for g in lossy.status["gaps"] if g["count"] <= FS / 2]
check(bridged and len(bridged) == len(lossy.status["gaps"]), f"every short gap was bridged ({len(bridged)})")
bit_identical(lossy, cleaned_by_tool(lossy), "2 % lost")
bit_identical(clean, cleaned_by_tool(clean), "clean link")

# --- 2. a 4 s stall, and 3. a link of LF-only lines ------------------------------
stall = Run("stall", ["--stall-at", "3", "--stall-seconds", "4"])
plain = Run("plain", ["--stall-at", "3", "--stall-seconds", "4"], counter=False,
            stream='queue_seconds = 1.0\nslow_client = "disconnect"')
lf = Run("lf", ["--lf-only", "1.0"])
read_together([stall, plain, lf], 12.0)
gaps = stall.status["gaps"]
counted = sum(g["count"] for g in gaps)
# The watchdog (1 s) reports the loss so far, the first sample after the
# reconnection the rest: together the 4 s the link was silent.
check(abs(counted - 4 * FS) <= 0.05 * FS, f"a 4 s stall counts as {4 * FS} samples within 50 ms ({counted}: {gaps})")
elapsed_samples = (time.time() - stall.started) * FS
check(stall.status["last_sample"] > elapsed_samples - 1.5 * FS,
      f"the sample clock keeps real time after the stall ({stall.status['last_sample']} of about {elapsed_samples:.0f})")
bit_identical(stall, cleaned_by_tool(stall), "4 s stall")
values = np.array([f[0] for f in plain.frames])
nan_run = max((len(r) for r in "".join("n" if np.isnan(v) else "." for v in values).split(".")), default=0)
plain_lost = sum(g["count"] for g in plain.status["gaps"])
check(plain_lost > 3.5 * FS and nan_run == plain_lost,
      f"without counters the fast client got a NaN frame for every instant of the stall ({nan_run} of {plain_lost})")
check(plain.meta_all["frames_dropped_for_slow_clients"] == 0 and len(plain.meta_all["clients"]) == 1,
      "no frame dropped for the fast client, and it is still connected")
check(lf.status["reconnects"] >= 2 and lf.status["samples_lost"] > 0 and lf.status["samples_received"] == 0,
      f"LF-only link: the watchdog reconnects and counts the loss ({lf.status['reconnects']} reconnects, "
      f"{lf.status['samples_lost']} lost)")
import mne  # noqa: E402
mne.set_log_level("ERROR")
if os.path.exists("lf.bdf"):
    # The outage is recorded as what it was: rows of gaps, each annotated.
    lf_raw = mne.io.read_raw_bdf("lf.bdf")
    lf_gaps = sum(int(a["description"].split()[1]) for a in lf_raw.annotations if a["description"].startswith("gap"))
    check(lf_gaps == lf.status["last_sample"] + 1, f"LF-only link: the recording opens and every row of it is an "
                                                   f"annotated gap ({lf_gaps} of {lf.status['last_sample'] + 1})")
check(not os.path.exists("lf.bdf.part"), "LF-only link: no partial recording is left behind")
log = open("lf.log").read()
check("no valid sample" in log, "LF-only link: the log says no valid sample arrived")

# --- 4. SIGTERM: the padding of the last record is annotated -----------------------
raw = mne.io.read_raw_bdf("clean.bdf")
pad = [a for a in raw.annotations if a["description"].startswith("no data")]
data_seconds = (clean.status["last_sample"] + 1) / FS
check(len(pad) == 1 and abs(pad[0]["onset"] - data_seconds) < 0.05 and
      abs(pad[0]["onset"] + pad[0]["duration"] - raw.n_times / FS) < 1e-6,
      f"SIGTERM: the padding after {data_seconds:.2f} s of data is annotated ({pad})")
check(all(r.rc == 0 for r in (clean, lossy, stall, plain, lf)), "every daemon exits 0 on SIGTERM")
check.finish()
