"""A small raw BIDS EEG dataset for the tests of `dnfkit bids` (tests/tools/bids_cli.py,
tests/python/test_bids.py): three subjects, five recordings (EDF+ written per the
specification by edf_plus.py, one BrainVision by brainvision_writer.py), with the sidecars
BIDS asks for and one it inherits (the task's _eeg.json at the top).

write_dataset(root, seconds) -> the recordings' paths relative to root. Each recording: Cz
(EEG: a 10 Hz rhythm plus muscle-like noise), Ring (EMG: the noise through another path)
and ECG, at 250 Hz, with oddball events."""

import datetime
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "python"))
from edf_plus import write_edf_plus  # noqa: E402
import brainvision_writer  # noqa: E402

FS = 250
RECORDINGS = [
    ("sub-01", None, "oddball", "edf"),
    ("sub-02", "ses-1", "oddball", "edf"),
    ("sub-02", "ses-2", "oddball", "edf"),
    ("sub-03", None, "oddball", "vhdr"),
    ("sub-03", None, "rest", "edf"),
]

CONFIG = """# dnfkit bids test: one channel, Cz against its ring
[dnf]
taps = 25
[[channel]]
label = "Cz"
signal = "Cz"
reference = "Ring"
"""


def _signals(seed, seconds):
    rng = np.random.default_rng(seed)
    n = FS * seconds
    t = np.arange(n) / FS
    noise = np.convolve(rng.standard_normal(n), np.ones(3) / 3, mode="same") * 20
    cz = 8 * np.sin(2 * np.pi * 10 * t) + 0.8 * noise + rng.standard_normal(n)
    ring = noise + 0.5 * rng.standard_normal(n)
    ecg = 0.3 * np.sin(2 * np.pi * 1.2 * t)
    return np.vstack([cz, ring, ecg])


def _write_json(path, value):
    with open(path, "w") as f:
        json.dump(value, f, indent=2)


def write_dataset(root, seconds=30):
    os.makedirs(root, exist_ok=True)
    _write_json(os.path.join(root, "dataset_description.json"),
                {"Name": "dnfkit test study", "BIDSVersion": "1.8.0", "DatasetType": "raw",
                 "Authors": ["dnfkit tests"]})
    with open(os.path.join(root, "README"), "w") as f:
        f.write("A generated study for dnfkit's BIDS tests.\n")
    with open(os.path.join(root, "participants.tsv"), "w") as f:
        f.write("participant_id\tage\nsub-01\t30\nsub-02\t41\nsub-03\t25\n")
    for task in ("oddball", "rest"):
        _write_json(os.path.join(root, f"task-{task}_eeg.json"),
                    {"TaskName": task, "SamplingFrequency": FS, "PowerLineFrequency": 50, "EEGReference": "Fz",
                     "SoftwareFilters": "n/a", "EEGChannelCount": 1, "EMGChannelCount": 1, "ECGChannelCount": 1})
    paths = []
    for k, (sub, ses, task, ext) in enumerate(RECORDINGS):
        folder = os.path.join(root, sub, *( [ses] if ses else []), "eeg")
        os.makedirs(folder, exist_ok=True)
        stem = "_".join([sub] + ([ses] if ses else []) + [f"task-{task}"])
        data = _signals(k + 1, seconds)
        onsets = np.arange(2.0, seconds - 1.0, 1.7)
        events = [(float(t), "target" if i % 3 == 0 else "standard") for i, t in enumerate(onsets)]
        labels, units = ["Cz", "Ring", "ECG"], ["uV", "uV", "mV"]
        if ext == "edf":
            write_edf_plus(os.path.join(folder, f"{stem}_eeg.edf"), labels, units, data, FS,
                           datetime.datetime(2024, 3, 5, 10, 20, 30), events)
        else:
            brainvision_writer.write(os.path.join(folder, f"{stem}_eeg"), labels, ["µV", "µV", "mV"],
                                     [0.1, 0.1, 0.001], data, FS,
                                     markers=[("Stimulus", "S  1" if d == "target" else "S  2", int(t * FS))
                                              for t, d in events])
        with open(os.path.join(folder, f"{stem}_channels.tsv"), "w") as f:
            f.write("name\ttype\tunits\nCz\tEEG\tµV\nRing\tEMG\tµV\nECG\tECG\tmV\n")
        with open(os.path.join(folder, f"{stem}_events.tsv"), "w") as f:
            f.write("onset\tduration\ttrial_type\n")
            for t, d in events:
                f.write(f"{t:.3f}\t0\t{d}\n")
        if sub == "sub-01":  # the recording's own sidecar overrides the task's
            _write_json(os.path.join(folder, f"{stem}_eeg.json"), {"EEGReference": "linked mastoids", "Manufacturer": "X"})
        paths.append(os.path.relpath(os.path.join(folder, f"{stem}_eeg.{ext}"), root))
    return paths


if __name__ == "__main__":
    print("\n".join(write_dataset(sys.argv[1])))
