"""`dnfkit psd`, `p300` and `snr` against scipy, MNE and numpy.

usage: analysis_check.py DNFKIT

Simulates three recordings, cleans them with `dnfkit clean`, then compares
the commands' JSON output with the reference implementations on the very
same columns, and checks the bad-input messages. Exit status 1 on any
mismatch.
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks  # noqa: E402

check = Checks()
import warnings

import numpy as np
from scipy import signal, stats

DNFKIT = os.path.abspath(sys.argv[1])



def run(*args, expect_ok=True):
    p = subprocess.run([DNFKIT, *map(str, args)], capture_output=True, text=True)
    if expect_ok and p.returncode != 0:
        raise SystemExit(f"dnfkit {' '.join(map(str, args))} failed: {p.stderr}")
    return p


def read_tsv(path):
    with open(path) as f:
        header = f.readline().rstrip("\n").split("\t")
    data = np.loadtxt(path, skiprows=1)
    # clean names the columns by the signal's label (inner, inner_dnf, ...):
    # here by the chain's names (signal, dnf, ...).
    roles = [h[len("inner_"):] if h.startswith("inner_") else "signal" if h == "inner" else h for h in header]
    return {h: data[:, i] for i, h in enumerate(roles)}


def max_relative(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return math.inf
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


import atexit, shutil  # noqa: E402
work = tempfile.mkdtemp(prefix="dnfkit-analysis-")
atexit.register(shutil.rmtree, work, ignore_errors=True)
os.chdir(work)
fs = 250.0
files = []
for seed in (3, 4, 5):
    run("sim", "-o", f"sim{seed}.tsv", "--seconds", 60, "--seed", seed)
    run("clean", f"sim{seed}.tsv", "-o", f"clean{seed}.tsv", "--fs", fs, "-q")
    files.append(f"clean{seed}.tsv")
rec = read_tsv(files[0])
x = rec["dnf"]

# --- psd vs scipy.signal.welch -------------------------------------------
# Tolerance 1e-9 relative to the spectrum's peak: the bins are sums of
# about 1e4 products, whose rounding is ~1e-13; bins that are analytically
# zero (DC after detrending) cannot be compared relatively.
grid = [
    dict(), dict(nperseg=250), dict(nperseg=250, scaling="spectrum"), dict(nperseg=64, noverlap=0),
    dict(nperseg=100, noverlap=75, nfft=256), dict(nperseg=512, window="hamming"),
    dict(nperseg=128, window="boxcar", average="median"), dict(nperseg=256, average="median", scaling="spectrum"),
    dict(nperseg=1000, noverlap=999 - 499, window="blackman"), dict(nperseg=250, detrend="none"),
    dict(nperseg=333, nfft=1000, window="hamming", average="median"), dict(nperseg=250, noverlap=249),
]
worst = 0.0
for opts in grid:
    args = ["psd", files[0], "--fs", fs, "--column", "dnf", "--json"]
    for k, v in opts.items():
        args += [f"--{k}", v]
    got = json.loads(run(*args).stdout)
    kw = dict(fs=fs, nperseg=opts.get("nperseg", 256), window=opts.get("window", "hann"),
              noverlap=opts.get("noverlap"), nfft=opts.get("nfft"), scaling=opts.get("scaling", "density"),
              average=opts.get("average", "mean"), detrend=False if opts.get("detrend") == "none" else "constant")
    f, p = signal.welch(x, **kw)
    worst = max(worst, max_relative(got["freq"], f) if len(f) > 1 else 0.0, max_relative(got["psd"], p))
check(worst < 1e-9, f"psd equals scipy.signal.welch over {len(grid)} option sets (worst {worst:.1e} of the peak)")

# --- p300 --mode mne vs MNE Epochs(...).average() ------------------------
import mne  # noqa: E402

mne.set_log_level("ERROR")
trig = rec["trigger"]
events = np.flatnonzero((trig > 0.5) & (np.concatenate([[0.0], trig[:-1]]) <= 0.5))
raw = mne.io.RawArray(x[np.newaxis, :], mne.create_info(["Cz"], fs, ["eeg"]))
mne_cases = [
    ([], dict(tmin=-0.2, tmax=0.5, baseline=(None, 0))),
    (["--baseline", "none", "--tmin", -0.1, "--tmax", 0.8], dict(tmin=-0.1, tmax=0.8, baseline=None)),
    (["--baseline", "-0.1:0", "--tmin", -0.25, "--tmax", 0.75], dict(tmin=-0.25, tmax=0.75, baseline=(-0.1, 0))),
]
# A rejection threshold between the epochs' peak-to-peak values, so that
# some are kept and some rejected.
ep = mne.Epochs(raw, np.c_[events, np.zeros_like(events), np.ones_like(events)], tmin=-0.2, tmax=0.5,
                baseline=(None, 0), preload=True)
ptp = np.sort(np.ptp(ep.get_data()[:, 0, :], axis=1))
threshold = float(0.5 * (ptp[len(ptp) // 2] + ptp[len(ptp) // 2 - 1]))
mne_cases.append((["--reject", repr(threshold)], dict(tmin=-0.2, tmax=0.5, baseline=(None, 0), reject={"eeg": threshold})))
worst, counts_ok = 0.0, True
for args, kw in mne_cases:
    got = json.loads(run("p300", files[0], "--fs", fs, "--column", "dnf", "--mode", "mne", "--json", *args).stdout)
    epochs = mne.Epochs(raw, np.c_[events, np.zeros_like(events), np.ones_like(events)], preload=True, proj=False, **kw)
    evoked = epochs.average()
    # 1e-12 of the amplitude: both add the same epochs in the same order.
    worst = max(worst, max_relative(got["average"], evoked.data[0]), max_relative(got["times"], epochs.times))
    counts_ok &= got["epochs_used"] == len(epochs) and got["epochs_rejected"] == len(events) - len(epochs)
check(worst < 1e-12, f"p300 --mode mne equals MNE Epochs.average() in {len(mne_cases)} configurations (worst {worst:.1e})")
check(counts_ok and len(ep) > 0, "p300 --mode mne: epochs used and rejected as MNE counts them")


# --- p300 --mode paper vs numpy --------------------------------------------
def paper_vep(x, trig, fs, start):
    n = int(fs)
    windows = [x[i:i + n] for i in range(int(start * fs), len(x)) if trig[i] > 0.5 and i + n <= len(x)]
    return np.mean(windows, axis=0), len(windows)


worst = 0.0
for start in (0, 12.5):
    got = json.loads(run("p300", files[0], "--fs", fs, "--column", "dnf", "--start", start, "--json").stdout)
    vep, used = paper_vep(x, trig, fs, start)
    worst = max(worst, max_relative(got["average"], vep))
    check(got["epochs_used"] == used, f"p300 --mode paper --start {start}: {used} epochs")
check(worst < 1e-12, f"p300 --mode paper equals the numpy form (worst {worst:.1e})")


# --- snr vs numpy/scipy of eq. 7.19 ------------------------------------------
def eq_7_19(x, trig, fs, start, low, high):
    vep, _ = paper_vep(x, trig, fs, start)
    sig = np.median(vep[int(0.3 * fs):int(0.5 * fs)] ** 2)
    f, p = signal.welch(x[int(start * fs):], fs=fs, nperseg=int(fs), scaling="spectrum")
    noise = p[(f >= low) & (f <= min(high, fs / 2))].sum()
    return 10 * np.log10(sig / noise)


# Without --start, snr skips what report skips (issue 35: the same file gave
# +12.10 and +11.02 dB): the default chain's warm-up in whole seconds (7 s at
# 250 Hz: 3 fs / 0.5 Hz + taps).
default = json.loads(run("snr", *files, "--fs", fs, "--json").stdout)
seven = json.loads(run("snr", *files, "--fs", fs, "--start", 7, "--json").stdout)
zero = json.loads(run("snr", *files, "--fs", fs, "--start", 0, "--json").stdout)
check(default["recordings"] == seven["recordings"] and default["recordings"] != zero["recordings"],
      "snr starts where report does by default (7 s at 250 Hz)")

columns = ["signal", "dnf", "lms", "laplace"]
for band, start in (("5:125", 10.0), ("5:100", 6.0)):
    low, high = map(float, band.split(":"))
    got = json.loads(run("snr", *files, "--fs", fs, "--band", band, "--start", start, "--json").stdout)
    snr = {c: [] for c in columns}
    worst = 0.0
    for r, path in zip(got["recordings"], files):
        d = read_tsv(path)
        for c in columns:
            ref = eq_7_19(d[c], d["trigger"], fs, start, low, high)
            snr[c].append(ref)
            worst = max(worst, abs(r["snr_db"][c] - ref))
    check(worst < 1e-9, f"snr --band {band} --start {start} equals numpy/scipy eq. 7.19 (worst {worst:.1e} dB)")
    check(got["band"] == [low, high], f"snr states the band {band} it used")
    ok = True
    for c in columns[1:]:
        imp = np.array(snr[c]) - np.array(snr["signal"])
        ok &= abs(got["summary"][c]["mean"] - imp.mean()) < 1e-9
        ok &= abs(got["summary"][c]["sd"] - imp.std(ddof=1)) < 1e-9
    for t in got["tests"]:
        a, b = np.array(snr[t["a"]]), np.array(snr[t["b"]])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            w, tt = stats.wilcoxon(a, b), stats.ttest_rel(a, b)
        ok &= math.isclose(t["wilcoxon"]["p"], w.pvalue, rel_tol=1e-9)
        ok &= math.isclose(t["t"]["p"], tt.pvalue, rel_tol=1e-9)
        ok &= math.isclose(t["t"]["statistic"], tt.statistic, rel_tol=1e-9)
    check(ok and len(got["tests"]) == 6, "snr: mean +- sd of the improvements, Wilcoxon and paired t equal scipy")


# --- bad input ---------------------------------------------------------------
def expect_error(args, text, what):
    p = run(*args, expect_ok=False)
    check(p.returncode != 0 and text in p.stderr and p.stdout == "", f"{what}: '{text}' (got: {p.stderr.strip()})")


d = read_tsv(files[0])
header = "\t".join(d.keys())


def write(path, columns):
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter="\t", header="\t".join(columns), comments="")


constant = dict(d, trigger=np.zeros_like(d["trigger"]))
write("constant.tsv", constant)
expect_error(["snr", "constant.tsv", "--fs", fs], "is constant", "constant trigger column")
expect_error(["p300", "constant.tsv", "--fs", fs, "--column", "dnf"], "is constant", "p300: constant trigger")
notrigger = {k: v for k, v in d.items() if k != "trigger"}
write("notrigger.tsv", notrigger)
expect_error(["snr", "notrigger.tsv", "--fs", fs], "no trigger", "missing trigger column")
expect_error(["snr", files[0], "--fs", fs, "--trigger-column", "stim"], "no trigger column 'stim'", "unknown trigger column")
late = dict(d, trigger=np.where(np.arange(len(x)) == len(x) - 30, 0.3, 0.0))
write("noevent.tsv", late)
expect_error(["snr", "noevent.tsv", "--fs", fs], "no trigger sample above 0.5", "no events")
end = d["trigger"].copy()
end[len(x) - 30] = 1.0
write("end.tsv", dict(d, trigger=end))
expect_error(["snr", "end.tsv", "--fs", fs], "--drop-incomplete", "epoch past the end")
p = run("snr", "end.tsv", "--fs", fs, "--drop-incomplete", "--json", expect_ok=False)
check(p.returncode == 0, "--drop-incomplete leaves the incomplete epoch out")
expect_error(["snr", files[0], "--fs", fs, "--band", "130:140"], "is empty", "empty band")
expect_error(["snr", files[0], "--fs", fs, "--band", "9:5"], "LOW < HIGH", "inverted band")
with open(files[0]) as f:
    lines = f.readlines()
cells = lines[501].split("\t")
cells[2] = "nan"
lines[501] = "\t".join(cells)
with open("nan.tsv", "w") as f:
    f.writelines(lines)
expect_error(["snr", "nan.tsv", "--fs", fs], "nan.tsv:502: output column 'inner_dnf' holds nan", "NaN in a column")
expect_error(["psd", "nan.tsv", "--fs", fs, "--column", "dnf"], "nan.tsv:502", "psd: NaN")
expect_error(["psd", files[0], "--fs", fs, "--column", "eeg"], "no PSD column 'eeg'", "psd: unknown column")
expect_error(["p300", files[0], "--fs", fs, "--column", "dnf", "--mode", "mne", "--tmin", -20],
             "--drop-incomplete", "mne epochs before the start")
check(not any(n.startswith(".") and "tmp" in n for n in os.listdir(".")), "no temporary files left behind")

check.finish()
