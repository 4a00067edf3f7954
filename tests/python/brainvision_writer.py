"""A BrainVision writer made from the specification (Brain Products, "BrainVision Core Data Format
1.0"), for tests that need files written by something other than dnfkit: binary INT_16, INT_32 or
IEEE_FLOAT_32, MULTIPLEXED or VECTORIZED, a resolution and unit per channel, markers with a New
Segment date. MNE reads what it writes (tests/python/test_brainvision.py checks that first)."""

import numpy as np

DTYPES = {"INT_16": "<i2", "INT_32": "<i4", "IEEE_FLOAT_32": "<f4"}


def write(stem, labels, units, resolutions, data, fs, markers=(), binary="INT_16", orientation="MULTIPLEXED",
          start="20240305102030123456"):
    """stem: path without extension. data: channels x samples in `units` (uV, mV, ...); each
    channel is stored as round(data / resolution) (floats as data / resolution). markers:
    (type, description, 0-based sample). Returns the three paths."""
    data = np.asarray(data, dtype=float)
    stored = data / np.asarray(resolutions, dtype=float)[:, None]
    if binary != "IEEE_FLOAT_32":
        stored = np.round(stored)
    raw = stored.astype(DTYPES[binary])
    body = raw.T.tobytes() if orientation == "MULTIPLEXED" else raw.tobytes()
    header, marker, eeg = (f"{stem}.vhdr", f"{stem}.vmrk", f"{stem}.eeg")
    name = stem.split("/")[-1]
    with open(eeg, "wb") as f:
        f.write(body)
    with open(marker, "w", encoding="utf-8") as f:
        f.write("Brain Vision Data Exchange Marker File, Version 1.0\n\n[Common Infos]\nCodepage=UTF-8\n"
                f"DataFile={name}.eeg\n\n[Marker Infos]\n")
        f.write(f"Mk1=New Segment,,1,1,0,{start}\n")
        for k, (kind, description, sample) in enumerate(markers, start=2):
            f.write(f"Mk{k}={kind},{description.replace(',', chr(92) + '1')},{sample + 1},1,0\n")
    with open(header, "w", encoding="utf-8") as f:
        f.write("Brain Vision Data Exchange Header File Version 1.0\n; a test file\n\n[Common Infos]\n"
                f"Codepage=UTF-8\nDataFile={name}.eeg\nMarkerFile={name}.vmrk\nDataFormat=BINARY\n"
                f"DataOrientation={orientation}\nNumberOfChannels={len(labels)}\nSamplingInterval={1e6 / fs:g}\n\n"
                f"[Binary Infos]\nBinaryFormat={binary}\n\n[Channel Infos]\n")
        for k, (label, unit, resolution) in enumerate(zip(labels, units, resolutions), start=1):
            f.write(f"Ch{k}={label},,{resolution:g},{unit}\n")
        f.write("\n[Comment]\nfree text = not a key\n")
    return header, marker, eeg
