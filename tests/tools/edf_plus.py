"""A minimal EDF+ writer written from the specification (edfplus.info,
"EDF+ specification", sections 2.1 and 2.2), for tests that need an EDF made
by something other than EDFlib, which dnfkit itself writes with. MNE reads
what it writes (tests/tools/clean_cli.sh checks both readers agree).

write_edf_plus(path, labels, units, data, fs, start, events): data in the
units given (one row per signal, whole seconds), 16-bit samples scaled per
signal from its own range, one 1 s data record after another, and the
events (onset s, text) as TALs of an "EDF Annotations" signal.
"""

import numpy as np

ANNOTATION_BYTES = 120  # per record: the time-keeping TAL and a few events


def _field(text, width):
    data = str(text).encode("ascii")
    assert len(data) <= width, (text, width)
    return data.ljust(width, b" ")


def _number(value, width):
    # Shortest text that fits the 8 characters of a numeric header field.
    for digits in range(12, 0, -1):
        text = f"{value:.{digits}g}"
        if len(text) <= width:
            return _field(text, width)
    raise ValueError(value)


def write_edf_plus(path, labels, units, data, fs, start, events):
    data = np.asarray(data, dtype=float)
    signals, samples = data.shape
    assert samples % fs == 0, "whole 1 s records"
    records = samples // fs
    ns = signals + 1
    header = bytearray()
    header += _field("0", 8)
    header += _field("X X X X", 80)
    header += _field("Startdate " + start.strftime("%d-%b-%Y").upper() + " X X X", 80)
    header += _field(start.strftime("%d.%m.%y"), 8)
    header += _field(start.strftime("%H.%M.%S"), 8)
    header += _field(256 * (ns + 1), 8)
    header += _field("EDF+C", 44)
    header += _field(records, 8)
    header += _field(1, 8)
    header += _field(ns, 4)
    lows = data.min(axis=1)
    highs = np.maximum(data.max(axis=1), lows + 1e-12)
    columns = {
        "label": (16, list(labels) + ["EDF Annotations"]),
        "transducer": (80, [""] * ns),
        "dimension": (8, list(units) + [""]),
        "physical_min": (8, [_number(v, 8).decode() for v in lows] + ["-1"]),
        "physical_max": (8, [_number(v, 8).decode() for v in highs] + ["1"]),
        "digital_min": (8, ["-32768"] * ns),
        "digital_max": (8, ["32767"] * ns),
        "prefiltering": (80, [""] * ns),
        "samples": (8, [fs] * signals + [ANNOTATION_BYTES // 2]),
        "reserved": (32, [""] * ns),
    }
    for width, values in columns.values():
        for v in values:
            header += _field(v, width)
    # Digital = (physical - low) / (high - low) * 65535 - 32768, rounded.
    lows_read = np.array([float(v) for v in columns["physical_min"][1][:signals]])
    highs_read = np.array([float(v) for v in columns["physical_max"][1][:signals]])
    digital = np.round((data - lows_read[:, None]) / (highs_read - lows_read)[:, None] * 65535 - 32768)
    digital = np.clip(digital, -32768, 32767).astype("<i2")
    by_record = {}
    for onset, text in events:
        by_record.setdefault(int(onset), []).append((onset, text))
    body = bytearray()
    for r in range(records):
        for s in range(signals):
            body += digital[s, r * fs:(r + 1) * fs].tobytes()
        tal = f"+{r}\x14\x14\x00".encode()
        for onset, text in by_record.get(r, []):
            tal += f"+{onset:g}\x14{text}\x14\x00".encode()
        assert len(tal) <= ANNOTATION_BYTES, "too many events in one second"
        body += tal.ljust(ANNOTATION_BYTES, b"\x00")
    with open(path, "wb") as f:
        f.write(header)
        f.write(body)
