#!/usr/bin/env python3
"""Clean an EEG channel of an EDF file with the Deep Neuronal Filter, in MNE-Python.

    PYTHONPATH=build/python python3 examples/clean_with_mne.py REC.edf --signal Cz --reference Ring --plot psd.png

Reads the EDF with MNE, adds the cleaned channel with dnfkit.mne.clean_raw (delay-compensated, the
warm-up annotated BAD_dnf_warmup), prints the noise-band power before and after, and plots both PSDs
(matplotlib, when installed; the Agg backend when there is no display). Without REC.edf it simulates
a two-minute ring-electrode recording (dnfkit.simulate; --seconds) and writes it to sim.edf first.
"""

import argparse
import os
import sys

import mne
import numpy as np

import dnfkit
import dnfkit.mne


def simulated_edf(path, seconds):
    sim = dnfkit.simulate(seconds=seconds, seed=1)
    events = [(int(i), "P300") for i in np.flatnonzero(sim["trigger"] > 0.5)]
    dnfkit.write_recording(path, {"Cz": sim["inner"], "Ring": sim["outer"]}, sim["fs"], events=events)
    return path


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("edf", nargs="?", help="EDF/EDF+ recording (default: simulate one into sim.edf)")
    p.add_argument("--signal", default="Cz", help="the channel to clean (default Cz)")
    p.add_argument("--reference", default="Ring", help="the noise reference channel (default Ring)")
    p.add_argument("--mains", type=float, default=50.0, help="mains frequency in Hz (default 50)")
    p.add_argument("--plot", default="psd.png", help="where to save the PSD figure (default psd.png)")
    p.add_argument("--seconds", type=float, default=120.0, help="length of the simulated recording (default 120)")
    a = p.parse_args(argv)

    edf = a.edf or simulated_edf("sim.edf", a.seconds)
    raw = mne.io.read_raw_edf(edf, preload=True, verbose=False)
    cleaned = dnfkit.mne.clean_raw(raw, signal=a.signal, reference=a.reference, mains=a.mains)
    name = f"{a.signal}_dnf"
    # The warm-up and the last D samples are annotated BAD_: MNE's PSD leaves them out.
    # The noise band of `dnfkit clean`'s summary: 5-125 Hz (up to Nyquist).
    top = min(125.0, raw.info["sfreq"] / 2)
    psd = cleaned.compute_psd(picks=[a.signal, name], fmin=1.0, fmax=top, verbose=False)
    power, freqs = psd.get_data(return_freqs=True)
    band = (freqs >= 5) & (freqs <= top)
    before, after = power[:, band].sum(axis=1)
    print(f"{edf}: {raw.n_times} samples at {raw.info['sfreq']:g} Hz, DNF delay {cleaned.dnfkit.delay} samples "
          f"(compensated); noise band 5-{top:g} Hz: {10 * np.log10(after / before):+.1f} dB after the DNF")

    try:
        import matplotlib
        if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return 0
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(freqs, power[0], label=f"{a.signal} (before)")
    ax.semilogy(freqs, power[1], label=f"{name} (after the DNF)")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD (V²/Hz)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.plot)
    print(f"wrote {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
