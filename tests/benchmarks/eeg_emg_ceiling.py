#!/usr/bin/python3
"""How far can any linear remover go on the semi-synthetic EEG with real EMG?

A benchmark, not a test (about 5 s). It reads the set that `dnfkit
quality` scores, written with its truth by

    dnfkit sim --eeg-emg DIR [--mix-snr DB]     (needs ../shared/datasets)
    python3 tests/benchmarks/eeg_emg_ceiling.py DIR

and fits, per file, a remover of TAPS reference taps centred on the output
instant (the DNF's window at its defaults, fs / 5 taps) in the scored band
(1-40 Hz), by least squares with a small ridge. Two objectives:

- power-minimising: the remover that minimises the output's power, which
  is what LMS, NLMS and the DNF descend towards;
- truth-aware: the remover that best predicts the added inner noise, which
  no filter without the truth can know. It bounds what a signal-preserving
  linear canceller of this structure can reach.

Each is fitted on blocks of about BLOCK seconds, and applied either to the
next block (causal, as an adaptive filter with that memory would be, but
for the zero-phase band-pass, whose few samples of reach across a block edge
are negligible at these lengths) or to the same block (in-sample, an
optimistic bound). The score is the chain's: SI-SNR in 1-40 Hz against the
truth over the last 60 s (or the second half, if shorter), as a change from
the inner channel, with the gain kept.

The inner channel and the truth get the chain's signal pre-filter (2nd-order
0.5 Hz high-pass, mains band-stop 48.75-51.25 Hz). The reference gets the
band-stop and a high-pass: the default (2nd order, 40 Hz), or a sharp one
(8th order, 20 Hz; only this high-pass is sharp, unlike the chain's
`[prefilter] order`, which sets every section). Two more references show
what limits the rest: the ring's added noise alone, and that noise plus the
15 % of the EEG that the mix leaks into the ring, both as if the ring
electrode recorded nothing of its own.
"""
import argparse
import pathlib

import numpy as np
import scipy.signal as ss

LEAK = 0.15  # datasets/eeg_emg.hpp, EegEmgConfig::leak


def read(path):
    rows = np.loadtxt(path, skiprows=1)
    # inner, outer, truth (the recorded inner channel), the ring's added noise
    return rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 5]


def prefilter(x, fs, highpass, order=2):
    x = ss.sosfilt(ss.butter(order, highpass, "highpass", fs=fs, output="sos"), x)
    return ss.sosfilt(ss.butter(2, [48.75, 51.25], "bandstop", fs=fs, output="sos"), x)


def centred_window(x, taps):
    """Columns x[n + lag] for lag in -(taps/2 - 1) .. taps/2: the DNF's window around its output instant n."""
    half = taps // 2
    out = np.zeros((len(x), taps))
    for column, lag in enumerate(range(-half + 1, half + 1)):
        if lag >= 0:
            out[: len(x) - lag, column] = x[lag:]
        else:
            out[-lag:, column] = x[: len(x) + lag]
    return out


def ridge_fit(x, y):
    # A loading of 1e-4 of the mean eigenvalue: the band-limited lags are
    # nearly collinear, and an unloaded fit amplifies what lies outside it.
    gram = x.T @ x
    gram += 1e-4 * np.trace(gram) / len(gram) * np.eye(len(gram))
    return np.linalg.solve(gram, x.T @ y)


def si_snr(y, truth):
    gain = (y @ truth) / (truth @ truth)
    e = y - gain * truth
    return 10 * np.log10(gain * gain * (truth @ truth) / (e @ e)), gain


def block_edges(n, block):
    # Blocks of at least `block` samples: a short last block would be
    # over-fitted in-sample, and it lies in the scored stretch.
    count = max(1, n // block)
    return [round(k * n / count) for k in range(count + 1)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--fs", type=float, default=250.0)
    p.add_argument("--taps", type=int, default=50, help="even")
    p.add_argument("--block", type=float, default=10.0, help="s")
    args = p.parse_args()
    if args.taps < 2 or args.taps % 2:
        p.error(f"--taps {args.taps}: give an even number of at least 2")
    files = sorted(args.folder.glob("*.tsv"))
    if not files:
        raise SystemExit(f"{args.folder}: no .tsv files (write them with dnfkit sim --eeg-emg {args.folder})")
    band = ss.butter(2, [1.0, 40.0], "bandpass", fs=args.fs, output="sos")
    block = int(args.block * args.fs)
    data = [read(f) for f in files]
    print(f"{len(files)} files, {args.taps} taps, blocks of {args.block:g} s; mean change of SI-SNR 1-40 Hz over the "
          "inner channel in dB (lowest gain kept)")
    print(f"  {'reference':36s} {'objective':17s} {'causal':>16s} {'in-sample':>16s}")
    references = (
        ("recorded ring, 2nd-order 40 Hz", 40.0, 2, lambda outer, truth, noise: outer),
        ("recorded ring, 8th-order 20 Hz", 20.0, 8, lambda outer, truth, noise: outer),
        ("added noise alone, 40 Hz", 40.0, 2, lambda outer, truth, noise: noise),
        ("added noise + EEG leak, 40 Hz", 40.0, 2, lambda outer, truth, noise: noise + LEAK * (truth - truth.mean())),
    )
    for label, highpass, order, reference in references:
        results = {}
        for inner, outer, truth, noise in data:
            inner_f = prefilter(inner, args.fs, 0.5)
            truth_f = prefilter(truth, args.fs, 0.5)
            window = centred_window(prefilter(reference(outer, truth, noise), args.fs, highpass, order), args.taps)
            window = ss.sosfiltfilt(band, window, axis=0)
            inner_band, truth_band = ss.sosfiltfilt(band, inner_f), ss.sosfiltfilt(band, truth_f)
            n = len(inner_band)
            scored = slice(n - min(n // 2, int(60 * args.fs)), n)  # tools/quality.cpp, scored_from
            base, _ = si_snr(inner_band[scored], truth_band[scored])
            edges = block_edges(n, block)
            for objective, target in (("power-minimising", inner_band), ("truth-aware", inner_band - truth_band)):
                causal, same = np.zeros(n), np.zeros(n)
                weights = np.zeros(args.taps)
                for start, stop in zip(edges[:-1], edges[1:]):
                    s = slice(start, stop)
                    causal[s] = window[s] @ weights
                    weights = ridge_fit(window[s], target[s])
                    same[s] = window[s] @ weights
                for mode, remover in (("causal", causal), ("in-sample", same)):
                    snr, gain = si_snr((inner_band - remover)[scored], truth_band[scored])
                    results.setdefault((objective, mode), []).append((snr - base, gain))
        for objective in ("power-minimising", "truth-aware"):
            cells = []
            for mode in ("causal", "in-sample"):
                r = np.array(results[(objective, mode)])
                cells.append(f"{r[:, 0].mean():+7.2f} ({r[:, 1].min():.2f})")
            print(f"  {label:36s} {objective:17s} {cells[0]:>16s} {cells[1]:>16s}")


if __name__ == "__main__":
    main()
