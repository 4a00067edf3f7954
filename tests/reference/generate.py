#!/usr/bin/env python3
"""Golden vectors for the dsp tests, computed with Debian's scipy and MNE.

    generate.py [--out DIR]     write the JSON files (default: beside this script)
    generate.py --check DIR     recompute and compare with the files in DIR

Inputs are generated with splitmix64 (re-implemented in the C++ tests) so that
only small outputs need to be committed; long outputs are stored decimated.
Cases on a real recording are computed when ../shared/datasets is present.
"""
import argparse
import json
import math
import os
import sys

import numpy as np
import scipy
import scipy.signal as sig

HERE = os.path.dirname(os.path.abspath(__file__))
DATASETS = os.path.normpath(os.path.join(HERE, "..", "..", "..", "shared", "datasets"))
MASK64 = (1 << 64) - 1


def splitmix64(seed, n):
    """n uniform doubles in [-1, 1): (z >> 11) * 2^-53 * 2 - 1."""
    out = np.empty(n)
    state = seed & MASK64
    for i in range(n):
        state = (state + 0x9E3779B97F4A7C15) & MASK64
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        z ^= z >> 31
        out[i] = (z >> 11) * (1.0 / 9007199254740992.0) * 2.0 - 1.0
    return out


def butterworth_cases():
    cases = []
    def add(order, btype, fs, wn):
        sos = sig.butter(order, wn, btype, fs=fs, output="sos")
        cases.append({"order": order, "btype": btype, "fs": fs,
                      "wn": list(wn) if isinstance(wn, tuple) else wn, "sos": sos.tolist()})
    for fs in (250.0, 500.0, 1000.0):
        for order in range(1, 17):
            add(order, "lowpass", fs, 0.12 * fs)
            add(order, "highpass", fs, 5.0)
        for order in (1, 2, 3, 4, 6, 8, 12, 16):
            add(order, "highpass", fs, 0.5)
            add(order, "lowpass", fs, 40.0)
        for order in range(1, 9):
            add(order, "bandpass", fs, (8.0, 12.0))
            add(order, "bandpass", fs, (1.0, 0.4 * fs))
            add(order, "bandstop", fs, (48.75, 51.25))
            add(order, "bandstop", fs, (0.1 * fs, 0.3 * fs))
    return cases


def sosfilt_cases():
    n = 100_000
    x = splitmix64(12345, n)
    cases = []
    for order, btype, fs, wn in ((4, "lowpass", 250.0, 30.0), (2, "highpass", 250.0, 0.5),
                                 (8, "highpass", 500.0, 5.0), (2, "bandstop", 500.0, (48.75, 51.25)),
                                 (4, "bandpass", 1000.0, (8.0, 12.0)), (16, "lowpass", 1000.0, 100.0)):
        sos = sig.butter(order, wn, btype, fs=fs, output="sos")
        y = sig.sosfilt(sos, x)
        idx = list(range(0, n, 97)) + [n - 1]
        cases.append({"order": order, "btype": btype, "fs": fs,
                      "wn": list(wn) if isinstance(wn, tuple) else wn,
                      "seed": 12345, "length": n, "index": idx, "output": y[idx].tolist()})
    return cases


def window_arg(name, beta):
    return ("kaiser", beta) if name == "kaiser" else name


def firwin_cases():
    cases = []
    for fs in (250.0, 500.0):
        for numtaps in (1, 31, 101):
            for window, beta in (("hamming", 0), ("hann", 0), ("blackman", 0), ("kaiser", 8.6),
                                 ("kaiser", 2.5), ("boxcar", 0)):
                specs = [("lowpass", [0.1 * fs]), ("highpass", [0.2 * fs]),
                         ("bandpass", [0.05 * fs, 0.2 * fs]), ("bandstop", [0.1 * fs, 0.3 * fs])]
                for btype, cutoff in specs:
                    pass_zero = btype in ("lowpass", "bandstop")
                    if numtaps == 1 and btype != "lowpass":
                        continue
                    taps = sig.firwin(numtaps, cutoff, window=window_arg(window, beta),
                                      pass_zero=pass_zero, fs=fs)
                    cases.append({"numtaps": numtaps, "btype": btype, "fs": fs, "cutoff": cutoff,
                                  "window": window, "beta": beta, "taps": taps.tolist()})
        taps = sig.firwin(64, 0.1 * fs, fs=fs)  # even length, low-pass
        cases.append({"numtaps": 64, "btype": "lowpass", "fs": fs, "cutoff": [0.1 * fs],
                      "window": "hamming", "beta": 0, "taps": taps.tolist()})
    return cases


def read_recording(relative, column):
    path = os.path.join(DATASETS, relative)
    with open(path, "rb") as f:
        text = f.read().decode("ascii").replace("\r\n", "\n").replace("\r", "\n")
    rows = [line.split() for line in text.split("\n") if line.strip()]
    return np.array([float(r[column]) for r in rows])


def welch_cases(include_recordings):
    options = [
        dict(window="hann", nperseg=256, noverlap=None, nfft=None, detrend="constant",
             scaling="density", average="mean"),
        dict(window="hamming", nperseg=250, noverlap=125, nfft=512, detrend="constant",
             scaling="spectrum", average="mean"),
        dict(window="boxcar", nperseg=100, noverlap=0, nfft=None, detrend=False,
             scaling="density", average="median"),
        dict(window="hann", nperseg=333, noverlap=300, nfft=None, detrend="constant",
             scaling="spectrum", average="median"),
        dict(window="hamming", nperseg=127, noverlap=13, nfft=201, detrend=False,
             scaling="density", average="mean"),
        dict(window="boxcar", nperseg=64, noverlap=63, nfft=64, detrend="constant",
             scaling="spectrum", average="median"),
    ]
    inputs = [{"kind": "uniform", "seed": 7, "length": 1000, "fs": 250.0},
              {"kind": "uniform", "seed": 8, "length": 4099, "fs": 500.0},
              {"kind": "uniform", "seed": 9, "length": 1237, "fs": 1000.0},
              {"kind": "uniform", "seed": 10, "length": 333, "fs": 250.0}]
    if include_recordings:
        inputs.append({"kind": "recording", "file": "ring-eeg/subject1-eyes-open.tsv",
                       "column": 1, "start": 1000, "length": 7777, "fs": 250.0})
        inputs.append({"kind": "recording", "file": "ecg-emg/recording1.tsv",
                       "column": 2, "start": 0, "length": 5003, "fs": 250.0})
    cases = []
    for inp in inputs:
        if inp["kind"] == "uniform":
            x = splitmix64(inp["seed"], inp["length"])
        else:
            x = read_recording(inp["file"], inp["column"])[inp["start"]:inp["start"] + inp["length"]]
        for opt in options:
            if opt["nperseg"] > len(x):
                continue
            f, p = sig.welch(x, fs=inp["fs"], window=opt["window"], nperseg=opt["nperseg"],
                             noverlap=opt["noverlap"], nfft=opt["nfft"], detrend=opt["detrend"],
                             scaling=opt["scaling"], average=opt["average"])
            o = dict(opt)
            o["detrend"] = "none" if opt["detrend"] is False else opt["detrend"]
            cases.append({"input": inp, "options": o, "freq": f.tolist(), "psd": p.tolist()})
    return cases


def epochs_cases():
    import warnings
    import mne
    mne.set_log_level("ERROR")
    # MNE's baseline step warns about the empty windows of events it drops.
    warnings.filterwarnings("ignore", message="Mean of empty slice")
    warnings.filterwarnings("ignore", message="invalid value encountered in divide")
    fs, n = 250.0, 6000
    data = np.vstack([20e-6 * splitmix64(21, n), 15e-6 * splitmix64(22, n) + 5e-6])
    # A few large artefacts so that peak-to-peak rejection has work to do.
    data[0, 2000:2010] += 60e-6
    data[1, 4100:4105] -= 80e-6
    events = [3, 40, 260, 777, 1000, 1500, 1990, 2600, 3333, 4000, 4090, 5000, 5800, 5990]
    raw = mne.io.RawArray(data, mne.create_info(["C1", "C2"], fs, ["eeg", "eeg"]))
    ev = np.array([[s, 0, 1] for s in events])
    configs = [
        dict(tmin=-0.2, tmax=0.5, baseline=[None, 0.0], reject=None),
        dict(tmin=-0.1, tmax=0.8, baseline=None, reject=None),
        dict(tmin=-0.25, tmax=0.75, baseline=[-0.1, 0.0], reject=None),
        dict(tmin=-0.2, tmax=0.6, baseline=[None, 0.0], reject=40e-6),
        dict(tmin=0.0, tmax=1.0, baseline=[0.1, None], reject=75e-6),
    ]
    cases = []
    for c in configs:
        epochs = mne.Epochs(raw, ev, event_id=1, tmin=c["tmin"], tmax=c["tmax"],
                            baseline=None if c["baseline"] is None else tuple(c["baseline"]),
                            reject=None if c["reject"] is None else {"eeg": c["reject"]},
                            preload=True, proj=False)
        evoked = epochs.average()
        reasons = [r for r in epochs.drop_log if r]
        out_of_range = sum(1 for r in reasons if "NO_DATA" in r or "TOO_SHORT" in r)
        cases.append({**c, "times": epochs.times.tolist(), "average": evoked.data.tolist(),
                      "used": len(epochs), "rejected": len(reasons) - out_of_range,
                      "out_of_range": out_of_range})
    return {"fs": fs, "length": n, "seeds": [21, 22], "scales": [20e-6, 15e-6],
            "offsets": [0.0, 5e-6], "artefacts": [[0, 2000, 2010, 60e-6], [1, 4100, 4105, -80e-6]],
            "events": events, "cases": cases}


def stats_cases():
    from scipy import stats
    cases = []
    def add(name, a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        t = stats.ttest_rel(a, b)
        w = stats.wilcoxon(a, b)
        cases.append({"name": name, "a": a.tolist(), "b": b.tolist(),
                      "t": {"statistic": float(t.statistic), "p": float(t.pvalue)},
                      "wilcoxon": {"statistic": float(w.statistic), "p": float(w.pvalue)},
                      "mean": float(np.mean(a)), "sd": float(np.std(a, ddof=1)), "median": float(np.median(a)),
                      "quartiles": [float(np.quantile(a, 0.25)), float(np.quantile(a, 0.75))]})
    import warnings
    warnings.filterwarnings("ignore", message="Exact p-value calculation does not work")
    warnings.filterwarnings("ignore", message="Sample size too small for normal approximation")
    u = splitmix64(31, 200)
    add("twelve subjects", 4.1 + 2.8 * u[:12], 1.8 + 1.3 * u[12:24])
    add("three", u[24:27], u[27:30])
    add("twenty", 1.0 + u[30:50], u[50:70])
    add("fifty exact", u[70:120] + 0.1, u[120:170])
    add("sixty approximate", np.concatenate([u[:60]]) + 0.05, u[100:160])
    add("ties", [1, 2, 3, 4, 5, 6, 7, 8], [0, 1, 1, 2, 5.5, 6.5, 5, 7.5])
    add("zeros", [1, 2, 3, 4, 5, 6, 7, 8, 9], [1, 1, 3, 2, 6, 4, 6, 9, 5])
    add("centre", [1, 2, 3, 4], [2, 0, 5, 0])
    return cases


def synthetic_ecg(n, fs):
    """Gaussian beats every 0.8 s (1 mV, 12 ms wide) under splitmix64 noise:
    an input column and a 'cleaned' one with less noise and 90 % of the beat."""
    i = np.arange(n)
    ecg = np.zeros(n)
    for t in range(37, n, int(0.8 * fs)):
        ecg += 1e-3 * np.exp(-((i - t) / 3.0) ** 2)
    noise = 4e-4 * splitmix64(99, n)
    return ecg + noise, 0.9 * ecg + 0.5 * noise


def beat_snr_reference(inp, col, fs):
    """The beat-locked SNR of the benchmark notes, in numpy/scipy."""
    det = sig.sosfiltfilt(sig.butter(2, [5, 20], "band", fs=fs, output="sos"), inp)
    if np.percentile(-det, 99.5) > np.percentile(det, 99.5):
        det = -det
    peaks, _ = sig.find_peaks(det, height=0.4 * np.percentile(det, 99), distance=0.33 * fs)
    bp = sig.butter(2, [0.5, 45], "band", fs=fs, output="sos")
    before, after, first = int(np.floor(0.25 * fs)), int(np.floor(0.45 * fs)), int(np.ceil(30 * fs))

    def epochs(x):
        y = sig.sosfiltfilt(bp, x)
        return np.array([y[p - before:p + after + 1] for p in peaks
                         if p >= before and p - before >= first and p + after < len(y)])
    e = epochs(col)
    t = e.mean(0)
    t_in = epochs(inp).mean(0)
    return {"peaks": peaks.tolist(), "snr_db": float(10 * np.log10(np.mean((t - t.mean()) ** 2) / np.mean((e - t) ** 2))),
            "beat_kept": float(t @ t_in / (t_in @ t_in)), "beats": int(len(e))}


def zero_phase_cases():
    n = 5000
    x = splitmix64(777, n) + 0.3
    filtfilt = []
    for order, btype, fs, wn in ((2, "bandpass", 250.0, (5.0, 20.0)), (2, "bandpass", 250.0, (0.5, 45.0)),
                                 (4, "lowpass", 250.0, 30.0), (1, "highpass", 500.0, 2.0)):
        y = sig.sosfiltfilt(sig.butter(order, wn, btype, fs=fs, output="sos"), x)
        idx = list(range(0, n, 37)) + [n - 1]
        filtfilt.append({"order": order, "btype": btype, "fs": fs, "wn": list(wn) if isinstance(wn, tuple) else wn,
                         "seed": 777, "offset": 0.3, "length": n, "index": idx, "output": y[idx].tolist()})
    noise = splitmix64(778, 2000)
    peaks = [{"seed": 778, "length": 2000, "height": 0.5, "distance": 7.5,
              "peaks": sig.find_peaks(noise, height=0.5, distance=7.5)[0].tolist()},
             {"values": [0, 1, 1, 1, 0, 2, 2, 0, 3, 0, 3, 3, 3, 3, 1], "height": 0.0, "distance": 1.0,
              "peaks": sig.find_peaks([0, 1, 1, 1, 0, 2, 2, 0, 3, 0, 3, 3, 3, 3, 1], height=0.0)[0].tolist()}]
    fs = 250.0
    inp, col = synthetic_ecg(int(60 * fs), fs)
    return {"sosfiltfilt": filtfilt, "find_peaks": peaks,
            "beat_snr": {"fs": fs, "seconds": 60, "input": beat_snr_reference(inp, inp, fs),
                         "column": beat_snr_reference(inp, col, fs)}}


def generate():
    have = os.path.isdir(DATASETS)
    meta = {"scipy": scipy.__version__, "numpy": np.__version__}
    return {
        "splitmix64.json": {"seed": 42, "values": splitmix64(42, 16).tolist()},
        "butterworth.json": {"meta": meta, "cases": butterworth_cases()},
        "sosfilt.json": {"meta": meta, "cases": sosfilt_cases()},
        "firwin.json": {"meta": meta, "cases": firwin_cases()},
        "welch.json": {"meta": meta, "cases": welch_cases(have)},
        "epochs.json": epochs_cases(),
        "stats.json": {"meta": meta, "cases": stats_cases()},
        "zero_phase.json": {"meta": meta, **zero_phase_cases()},
    }


def close(a, b, path="$"):
    """Structural equality with a 1e-12 relative tolerance on numbers."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return f"{path}: keys differ"
        for k in a:
            r = close(a[k], b[k], f"{path}.{k}")
            if r:
                return r
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            r = close(x, y, f"{path}[{i}]")
            if r:
                return r
        return None
    if isinstance(a, float) or isinstance(b, float):
        if not math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300):
            return f"{path}: {a!r} != {b!r}"
        return None
    return None if a == b else f"{path}: {a!r} != {b!r}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=HERE)
    ap.add_argument("--check", metavar="DIR")
    args = ap.parse_args()
    files = generate()
    if args.check:
        if not os.path.isdir(DATASETS):
            print(f"note: {DATASETS} is missing: recording cases are not recomputed")
        bad = 0
        for name, content in files.items():
            with open(os.path.join(args.check, name)) as f:
                committed = json.load(f)
            if name == "welch.json" and not os.path.isdir(DATASETS):
                committed["cases"] = [c for c in committed["cases"] if c["input"]["kind"] != "recording"]
            problem = close(content, committed)
            print(f"{name}: {'OK' if problem is None else 'DIFFERS ' + problem}")
            bad += problem is not None
        return 1 if bad else 0
    for name, content in files.items():
        with open(os.path.join(args.out, name), "w") as f:
            json.dump(content, f, separators=(",", ":"))
            f.write("\n")
    print(f"wrote {len(files)} files to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
