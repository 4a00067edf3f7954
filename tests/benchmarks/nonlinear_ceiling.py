#!/usr/bin/python3
"""How much could any canceller gain over the linear ones on a compressing electrode?

A benchmark, not a test (a few seconds a family). It reads one benchmark
family's cases, written with their truth by

    dnfkit sim --family eeg-knee DIR --datasets ../shared/datasets
    python3 tests/benchmarks/nonlinear_ceiling.py DIR

and fits, per case, removers that know the truth (the part of the inner
channel that is added noise), each on 10 s blocks and applied to the next
block, as an adaptive filter with that memory would be, scored as `dnfkit
quality --families` scores (SI-SNR in 1-40 Hz over the inner channel on the
last 60 s, the gain kept):

- linear: an FIR of the DNF's window of the reference (fs / 5 taps, the
  output instant in its middle), fitted in 1-40 Hz; the same filter as the
  "ceiling" column of `dnfkit quality --families` (tools/quality.cpp,
  linear_ceiling), which this script cross-checks;
- Wiener model: the same window plus odd functions of the linear
  prediction p of the whole-band noise (tanh(p / (a RMS p)) for a in 0.25,
  0.5, 1, 2, and p |p| / RMS p), fitted in 1-40 Hz. A compressing electrode
  (inner noise k tanh(x / k) of a linearly filtered EMG x, datasets/
  eeg_emg.hpp) is exactly such a function of x, so this model holds what a
  net fed with the linear stage's prediction (the DNF's default design) can
  learn at best;
- Wiener model, whole-band: the same functions of p and the window's
  samples fitted to the whole-band noise, then scored in 1-40 Hz (what a
  net learning the whole band would reach).

The chain's pre-filters are applied first (signal: 2nd-order 0.5 Hz
high-pass; reference: 2nd-order 40 Hz high-pass; both the 50 Hz band-stop).
"""
import argparse
import pathlib
import re

import numpy as np
import scipy.signal as ss

# The chain's pre-filter, the window around the output instant, the ridge
# fit and the score, as the linear ceiling's benchmark has them.
from eeg_emg_ceiling import centred_window, prefilter, ridge_fit, si_snr


def block_causal(features, target, block):
    """Each block's remover from the weights fitted on the block before (0 in the first)."""
    n = len(target)
    remover = np.zeros(n)
    for start in range(block, n, block):
        w = ridge_fit(features[start - block:start], target[start - block:start])
        remover[start:start + block] = features[start:start + block] @ w
    return remover


def odd_functions(p):
    scale = np.sqrt(np.mean(p * p)) or 1.0
    return np.column_stack([np.tanh(p / (a * scale)) for a in (0.25, 0.5, 1.0, 2.0)] + [p * np.abs(p) / scale])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", type=pathlib.Path)
    parser.add_argument("--fs", type=float, default=250.0)
    parser.add_argument("--block", type=float, default=10.0, help="s")
    args = parser.parse_args()
    files = sorted(args.folder.glob("*.tsv"))
    if not files:
        raise SystemExit(f"{args.folder}: no .tsv files (write them with dnfkit sim --family NAME {args.folder})")
    fs, taps, block = args.fs, int(round(args.fs / 5)), int(args.block * args.fs)
    band = ss.butter(2, [1.0, 40.0], "bandpass", fs=fs, output="sos")
    members = {}
    for f in files:
        rows = np.loadtxt(f, skiprows=1)
        inner, outer, truth = rows[:, 1], rows[:, 2], rows[:, 3]
        # The chain delays its outputs by D; scoring aligned signals needs no delay here.
        s, t = prefilter(inner, fs, 0.5), prefilter(truth, fs, 0.5)
        window = centred_window(prefilter(outer, fs, 40.0), taps)
        noise = s - t
        n = len(s)
        scored = slice(n - min(n // 2, int(60 * fs)), n)  # tools/quality.cpp, scored_from
        s_band, t_band = ss.sosfiltfilt(band, s), ss.sosfiltfilt(band, t)
        base, base_gain = si_snr(s_band[scored], t_band[scored])

        def score(remover):
            snr, gain = si_snr(ss.sosfiltfilt(band, s - remover)[scored], t_band[scored])
            return snr - base, gain / base_gain

        window_band = ss.sosfiltfilt(band, window, axis=0)
        noise_band = ss.sosfiltfilt(band, noise)
        # Linear: fitted in band, applied to the whole-band window (the score band-passes).
        linear = np.zeros(n)
        for start in range(block, n, block):
            w = ridge_fit(window_band[start - block:start], noise_band[start - block:start])
            linear[start:start + block] = window[start:start + block] @ w
        # The linear prediction of the whole-band noise, block-causal too, and odd functions of it.
        p = block_causal(window, noise, block)
        features = np.column_stack([window, odd_functions(p)])
        features_band = ss.sosfiltfilt(band, features, axis=0)
        wiener = np.zeros(n)
        for start in range(block, n, block):
            w = ridge_fit(features_band[start - block:start], noise_band[start - block:start])
            wiener[start:start + block] = features[start:start + block] @ w
        whole = block_causal(features, noise, block)
        member = re.sub(r"-subject.*", "", f.stem)
        members.setdefault(member, []).append((score(linear), score(wiener), score(whole)))
    print(f"{len(files)} cases, {taps} taps, blocks of {args.block:g} s; truth-aware removers, mean change of SI-SNR "
          "1-40 Hz over the inner channel in dB (lowest gain kept)")
    print(f"  {'member':32s} {'n':>3s} {'linear':>15s} {'Wiener model':>15s} {'whole band':>15s}")
    for member, results in members.items():
        r = np.array(results)  # case x remover x (change, gain)
        cells = [f"{r[:, k, 0].mean():+7.2f} ({r[:, k, 1].min():.2f})" for k in range(3)]
        print(f"  {member:32s} {len(results):3d} {cells[0]:>15s} {cells[1]:>15s} {cells[2]:>15s}")


if __name__ == "__main__":
    main()
