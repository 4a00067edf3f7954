"""dnfkitd's saved chains ([record] chains, issue 24), with the real binary.

usage: saved_chains.py DNFKITD DNFKIT

1. a replay of part A, stopped at its end (the chains saved at shutdown),
   then a daemon started from them on part B: its recording of B holds the
   values of an uninterrupted replay of A + B (the C++ test
   Pipeline.SavedChainsContinueBitForBit checks the doubles; here the
   binary, the configuration and the recording: same 24-bit samples);
2. SIGHUP while running writes the file, every time, and streaming goes on;
3. a chains file that does not fit (other taps, another channel) is refused
   at start and by --check, naming the key and what differs.
"""
import atexit
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks  # noqa: E402
from loopback import free_ports  # noqa: E402

import mne  # noqa: E402
import numpy as np  # noqa: E402

check = Checks()
DNFKITD, DNFKIT = (os.path.abspath(p) for p in sys.argv[1:3])
work = tempfile.mkdtemp(prefix="dnfkitd-chains-")
atexit.register(shutil.rmtree, work, ignore_errors=True)
os.chdir(work)
mne.set_log_level("ERROR")

SECONDS_A, SECONDS_B, FS = 20, 16, 250


def config(name, data, record, chains=None, real_time=False, loop=False, taps=20, label="Cz"):
    port, meta = free_ports(2)
    text = (f'[source]\ntype = "replay"\nfile = "{data}"\nfs = {FS}\nreal_time = {str(real_time).lower()}\n'
            f'loop = {str(loop).lower()}\n'
            f'[[channel]]\nlabel = "{label}"\nsignal = "inner"\nreference = "outer"\n'
            f'[dnf]\ntaps = {taps}\n[baselines]\nlms = true\n'
            f'[stream]\nport = {port}\nmetadata_port = {meta}\ntrigger = "trigger"\n'
            f'[record]\nfile = "{record}"\n' + (f'chains = "{chains}"\n' if chains else ""))
    with open(name, "w") as f:
        f.write(text)
    return name


def run(cfg):
    return subprocess.run([DNFKITD, "--config", cfg], capture_output=True, text=True, timeout=120)


def cleaned(bdf, label="Cz"):
    raw = mne.io.read_raw_bdf(bdf, preload=True)
    return {name: raw.get_data(picks=[name])[0] for name in (label, label + "_lms")}


sim = subprocess.run([DNFKIT, "sim", "-o", "all.tsv", "--seconds", str(SECONDS_A + SECONDS_B)], capture_output=True, text=True)
check(sim.returncode == 0, f"simulated {SECONDS_A + SECONDS_B} s: {sim.stderr.strip()}")
with open("all.tsv") as f:
    lines = f.readlines()
cut = 1 + SECONDS_A * FS
# A replay's recording takes each channel's range from the file's peak, and
# the raw values are cleaned as recorded (quantised): both parts hold the
# whole file's peak of every channel (copied as text, so the same double),
# so that the three replays quantise alike.
rows = [line.rstrip("\n").split("\t") for line in lines]
for column in (1, 2):
    peak = max(rows[1:], key=lambda r: abs(float(r[column])))[column]
    for row in (100, cut + 100):
        rows[row][column] = peak
lines = ["\t".join(r) + "\n" for r in rows]
with open("all.tsv", "w") as f:
    f.writelines(lines)
with open("a.tsv", "w") as f:
    f.writelines(lines[:cut])
with open("b.tsv", "w") as f:
    f.writelines(lines[:1] + lines[cut:])

# 1. stop and continue.
whole = run(config("whole.toml", "all.tsv", "whole.bdf"))
first = run(config("a.toml", "a.tsv", "a.bdf", chains="chains.toml"))
check(first.returncode == 0 and "the chains start untrained" in first.stderr
      and "at shutdown: the chains saved to" in first.stderr and os.path.exists("chains.toml"),
      f"part A: untrained, saved at shutdown: {first.stderr.strip()[-400:]}")
second = run(config("b.toml", "b.tsv", "b.bdf", chains="chains.toml"))
check(second.returncode == 0 and "the chains continue from" in second.stderr and "(where they stopped)" in second.stderr,
      f"part B continues from the saved chains: {second.stderr.strip()[-400:]}")
fresh = run(config("fresh.toml", "b.tsv", "fresh.bdf"))
w, a, b, u = (cleaned(f) for f in ("whole.bdf", "a.bdf", "b.bdf", "fresh.bdf"))
n = SECONDS_A * FS
for name in ("Cz", "Cz_lms"):
    check(len(a[name]) == n and np.array_equal(a[name], w[name][:n]), f"{name}: part A is the whole replay's start")
    check(len(b[name]) == SECONDS_B * FS and np.array_equal(b[name], w[name][n:n + len(b[name])]),
          f"{name}: part B, continued from the saved chains, is the whole replay's rest (same 24-bit samples)")
    check(not np.array_equal(u[name], b[name]), f"{name}: ... which an untrained start of B is not")

# 2. SIGHUP while streaming.
os.remove("chains.toml")
d = subprocess.Popen([DNFKITD, "--config", config("live.toml", "a.tsv", "live.bdf", chains="chains.toml", real_time=True, loop=True)],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
time.sleep(2.0)
d.send_signal(signal.SIGHUP)
time.sleep(1.0)
saved_once = os.path.exists("chains.toml") and os.path.getmtime("chains.toml")
time.sleep(1.1)
d.send_signal(signal.SIGHUP)
time.sleep(1.0)
saved_twice = os.path.exists("chains.toml") and os.path.getmtime("chains.toml")
alive = d.poll() is None
d.send_signal(signal.SIGTERM)
out, err = d.communicate(timeout=20)
check(alive and saved_once and saved_twice and saved_twice > saved_once and err.count("SIGHUP: the chains saved to") == 2
      and "at shutdown: the chains saved to" in err and d.returncode == 0,
      f"SIGHUP saves the chains each time and the daemon goes on: {err.strip()[-500:]}")
load = subprocess.run([DNFKIT, "clean", "b.tsv", "--fs", str(FS), "--config", "live.toml",
                       "--load-chain", "chains.toml", "-o", "b-clean.tsv", "-q"], capture_output=True, text=True)
check(load.returncode == 0, f"dnfkit clean --load-chain takes the daemon's chains file: {load.stderr.strip()}")

# 3. what does not fit.
for name, kwargs, expect in (("taps.toml", {"taps": 30}, "dnf.taps = 30, the loaded chain has 20"),
                             ("label.toml", {"label": "Pz"}, "no chain for the channel 'Pz'")):
    cfg = config(name, "b.tsv", "x.bdf", chains="chains.toml", **kwargs)
    for args in ([], ["--check"]):
        out = subprocess.run([DNFKITD, "--config", cfg] + args, capture_output=True, text=True, timeout=60)
        check(out.returncode != 0 and f"{name}:21: record.chains" in out.stderr and expect in out.stderr,
              f"{' '.join(args) or 'start'}: a chains file that does not fit is refused: {out.stderr.strip()[-300:]}")
check(not os.path.exists("x.bdf"), "... and no recording is left by a refused start")
check.finish()
