#!/usr/bin/python3
"""How far can any linear remover go on the semi-synthetic EEG with real EMG?

A benchmark, not a test (about a minute). It reads the set that `dnfkit
quality` scores, written with its truth by

    dnfkit sim --eeg-emg DIR        (needs ../shared/datasets)
    python3 tests/benchmarks/eeg_emg_ceiling.py DIR

and fits, per file, a remover of TAPS reference taps centred on the output
instant (the DNF's window at its defaults, fs / 5 taps) by least squares in
the scored band (1-40 Hz). Two objectives:

- power-minimising: the remover that minimises the output's power, which
  is what LMS, NLMS and the DNF descend towards;
- truth-aware: the remover that best predicts the added inner noise, which
  no filter without the truth can know. It bounds what a signal-preserving
  linear canceller of this structure can reach.

Each is fitted on blocks of BLOCK seconds, either applied to the next block
(causal, as an adaptive filter with that memory would be) or to the same
block (in-sample, an optimistic bound). The score is the chain's: SI-SNR in
1-40 Hz against the truth over the last 60 s, as a change from the inner
channel, with the gain kept. Two reference pre-filters: the default
(2nd-order Butterworth high-pass at 40 Hz) and a sharp one (8th order at
20 Hz); and, to show what limits the rest, the default pre-filter on the
ring's added noise alone (what the reference would be if the ring electrode
recorded nothing of its own). Both channels get the signal pre-filter (0.5 Hz high-pass, mains
band-stop 48.75-51.25 Hz) as in the chain.
"""
import argparse
import pathlib

import numpy as np
import scipy.signal as ss


def read(path):
    rows = np.loadtxt(path, skiprows=1)
    return rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 5]  # inner, outer, truth, the ring's added noise


def prefilter(x, fs, highpass, order=2):
    x = ss.sosfilt(ss.butter(order, highpass, "highpass", fs=fs, output="sos"), x)
    return ss.sosfilt(ss.butter(2, [48.75, 51.25], "bandstop", fs=fs, output="sos"), x)


def lags(x, taps):
    """Columns x[n + l] for l in -(taps/2 - 1) .. taps/2: the window centred on n."""
    half = taps // 2
    out = np.zeros((len(x), 2 * half))
    for j, lag in enumerate(range(-half + 1, half + 1)):
        if lag >= 0:
            out[: len(x) - lag, j] = x[lag:]
        else:
            out[-lag:, j] = x[: len(x) + lag]
    return out


def ridge_fit(x, y):
    # A loading of 1e-4 of the mean eigenvalue: the band-limited lags are
    # nearly collinear, and an unloaded fit amplifies what lies outside it.
    a = x.T @ x
    a += 1e-4 * np.trace(a) / len(a) * np.eye(len(a))
    return np.linalg.solve(a, x.T @ y)


def si_snr(y, truth):
    gain = (y @ truth) / (truth @ truth)
    e = y - gain * truth
    return 10 * np.log10(gain * gain * (truth @ truth) / (e @ e)), gain


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--fs", type=float, default=250.0)
    p.add_argument("--taps", type=int, default=50)
    p.add_argument("--block", type=float, default=10.0, help="s")
    a = p.parse_args()
    files = sorted(a.folder.glob("*.tsv"))
    if not files:
        raise SystemExit(f"{a.folder}: no .tsv files (write them with dnfkit sim --eeg-emg {a.folder})")
    band = ss.butter(2, [1.0, 40.0], "bandpass", fs=a.fs, output="sos")
    block, scored = int(a.block * a.fs), int(60 * a.fs)
    data = [read(f) for f in files]
    print(f"{len(files)} files, {a.taps} taps, blocks of {a.block:g} s; mean change of SI-SNR 1-40 Hz over the inner "
          "channel in dB (lowest gain kept)")
    print(f"  {'reference pre-filter':32s} {'objective':17s} {'causal':>16s} {'in-sample':>16s}")
    for label, highpass, order, noise_only in (("2nd-order 40 Hz (default)", 40.0, 2, False),
                                               ("8th-order 20 Hz", 20.0, 8, False),
                                               ("40 Hz, ring's added noise only", 40.0, 2, True)):
        results = {}
        for inner, outer, truth, ring_noise in data:
            i = prefilter(inner, a.fs, 0.5)
            t = prefilter(truth, a.fs, 0.5)
            x = ss.sosfiltfilt(band, lags(prefilter(ring_noise if noise_only else outer, a.fs, highpass, order), a.taps), axis=0)
            ib, tb = ss.sosfiltfilt(band, i), ss.sosfiltfilt(band, t)
            base, _ = si_snr(ib[-scored:], tb[-scored:])
            for objective, target in (("power-minimising", ib), ("truth-aware", ib - tb)):
                causal, same = np.zeros_like(ib), np.zeros_like(ib)
                w = np.zeros(x.shape[1])
                for start in range(0, len(ib), block):
                    s = slice(start, min(start + block, len(ib)))
                    causal[s] = x[s] @ w
                    w = ridge_fit(x[s], target[s])
                    same[s] = x[s] @ w
                for mode, remover in (("causal", causal), ("in-sample", same)):
                    snr, gain = si_snr((ib - remover)[-scored:], tb[-scored:])
                    results.setdefault((objective, mode), []).append((snr - base, gain))
        for objective in ("power-minimising", "truth-aware"):
            cells = []
            for mode in ("causal", "in-sample"):
                r = np.array(results[(objective, mode)])
                cells.append(f"{r[:, 0].mean():+7.2f} ({r[:, 1].min():.2f})")
            print(f"  {label:32s} {objective:17s} {cells[0]:>16s} {cells[1]:>16s}")


if __name__ == "__main__":
    main()
