"""XDF (issue 38): dnfkit's reader against libxdf (the reference reader) on files written per the
specification (xdf_writer.py): the same streams, labels and samples; the stream's clock offsets
applied, its jittered stamps fitted to the rate, a gap filled and bridged, the markers at their
nearest samples; cleaning it gives what cleaning the same data from a table gives."""

import json
import os
import subprocess

import numpy as np
import pytest

import dnfkit
import xdf_writer
from conftest import read_tsv, run_tool

FS = 250.0
N = int(FS * 20)
T0 = 1000.0
OFFSET = 0.25  # the recorder's clock minus the amplifier's, constant
MARKER_TIMES = [T0 + 2.0 + 1.5 * k for k in range(10)]


def session(path, fmt="double64", gap=None, seed=5):
    """An EEG stream (Cz, Ring in microvolts) with jittered stamps, every fifth sample unstamped,
    samples `gap` (a range) lost, clock offsets, and a marker stream. Returns the values written
    (samples x 2, as the format stores them) and the indices kept."""
    rng = np.random.default_rng(seed)
    ring = rng.standard_normal(N) * 20.0
    cz = rng.standard_normal(N) * 5.0 + 0.8 * ring
    values = np.vstack([cz, ring]).T
    if fmt.startswith("int"):
        values = np.round(values)
    elif fmt == "float32":
        values = values.astype(np.float32).astype(float)
    kept = np.array([i for i in range(N) if gap is None or i not in gap])
    truth = T0 + kept / FS
    stamps = truth + rng.uniform(0.0, 0.002, kept.size)  # up to 2 ms of jitter
    w = xdf_writer.Writer()
    w.header(1, xdf_writer.stream_header("amp", "EEG", 2, FS, fmt, ["Cz", "Ring"], ["microvolts", "microvolts"]))
    w.header(2, xdf_writer.stream_header("markers", "Markers", 1, 0, "string"))
    for first in range(0, kept.size, 50):
        part = slice(first, first + 50)
        w.samples(1, fmt, stamps[part], values[kept[part]], stamped=[(first + k) % 5 != 4 for k in range(len(kept[part]))])
        if first % 1000 == 0:
            for sid in (1, 2):
                w.clock_offset(sid, float(stamps[first]), OFFSET)
    w.samples(2, "string", MARKER_TIMES, ["target" if k % 3 == 0 else "standard" for k in range(10)])
    w.footer(1)
    w.footer(2)
    w.save(path)
    return values, kept


def libxdf(path, tmp_path):
    dump = os.environ.get("DNFKIT_XDF_DUMP")
    if not dump:
        pytest.skip("libxdf not found at configure time (libxdf-dev): the XDF reader is not checked against it")
    out = tmp_path / "libxdf.json"
    subprocess.run([dump, str(path), str(out)], check=True, capture_output=True)
    return json.loads(out.read_text())


@pytest.mark.parametrize("fmt", ["double64", "float32", "int16", "int32"])
def test_the_samples_libxdf_reads(tmp_path, fmt):
    path = tmp_path / "s.xdf"
    values, _ = session(path, fmt)
    ref = libxdf(path, tmp_path)
    amp = next(s for s in ref["streams"] if s["name"] == "amp")
    assert amp["channel_count"] == 2 and amp["labels"] == ["Cz", "Ring"] and amp["channel_format"] == fmt
    theirs = np.array(amp["time_series"], dtype=float)  # float32 in libxdf
    ours = dnfkit.read_recording(str(path))
    assert ours["fs"] == FS and ours["labels"] == ["Cz", "Ring"] and ours["units"] == ["V", "V"]
    assert ours["data"].shape == (2, N) and theirs.shape == (2, N)
    # libxdf keeps float32: agreement to its precision; dnfkit keeps the values whole.
    assert np.allclose(ours["data"] * 1e6, theirs, rtol=2 ** -23, atol=1e-30)
    assert np.array_equal(ours["data"], values.T * 1e-6)
    assert [e["text"] for e in ref["events"]] == [t for _, t in ours["events"]]


def test_stamps_offsets_and_markers(tmp_path):
    path = tmp_path / "s.xdf"
    session(path)
    rec = dnfkit.read_recording(str(path))
    # Each marker at the sample nearest its time: both streams carry the same offset, and the
    # fitted line lies 1 ms (the mean jitter) late, within half a sample (2 ms).
    want = [round((t - T0) * FS) for t in MARKER_TIMES]
    assert [s for s, _ in rec["events"]] == want
    assert [t for _, t in rec["events"]][:4] == ["target", "standard", "standard", "target"]


def test_markers_on_a_clock_behind(tool, tmp_path):
    """The issue's target: float32 microvolts, stamps with 0.2 ms jitter and most deduced (one in
    ten stamped), a Markers stream recorded on a clock 0.5 s behind (ClockOffset chunks of +0.5 s):
    cleaning equals cleaning the same float32 values from a table in volts, and each marker's
    trigger lies on its sample (+-1)."""
    rng = np.random.default_rng(9)
    values = (rng.standard_normal((N, 2)) * [5.0, 20.0]).astype(np.float32)
    values[:, 0] += (0.8 * values[:, 1]).astype(np.float32)
    stamps = T0 + np.arange(N) / FS + rng.uniform(0.0, 0.0002, N)
    w = xdf_writer.Writer()
    w.header(1, xdf_writer.stream_header("amp", "EEG", 2, FS, "float32", ["Cz", "Ring"], ["microvolts", "microvolts"]))
    w.header(2, xdf_writer.stream_header("markers", "Markers", 1, 0, "string"))
    for first in range(0, N, 250):
        w.samples(1, "float32", stamps[first:first + 250], values[first:first + 250],
                  stamped=[(first + k) % 10 == 0 for k in range(250)])
    behind = [t - 0.5 for t in MARKER_TIMES]
    for t in (T0, T0 + 10, T0 + 19):
        w.clock_offset(2, t - 0.5, 0.5)
    w.samples(2, "string", behind, [f"S {k}" for k in range(10)])
    path = tmp_path / "behind.xdf"
    w.save(path)
    table = tmp_path / "behind.tsv"
    with open(table, "w") as f:
        f.write("Cz\tRing\n")
        for a, b in values.astype(float) * 1e-6:
            f.write(f"{a!r}\t{b!r}\n")
    run_tool(tool, "clean", path, "-o", tmp_path / "a.tsv", "-q", "--signal-column", "Cz", "--reference-column", "Ring")
    run_tool(tool, "clean", table, "-o", tmp_path / "b.tsv", "-q", "--fs", FS, "--signal-column", "Cz",
             "--reference-column", "Ring", "--trigger-column", "0")
    a, b = read_tsv(tmp_path / "a.tsv"), read_tsv(tmp_path / "b.tsv")
    rms = np.sqrt(np.mean((a["Cz_dnf"] - b["Cz_dnf"]) ** 2) / np.mean(b["Cz_dnf"] ** 2))
    assert rms <= 1e-6, rms
    d = dnfkit.resolve_settings(FS)["dnf.delay"]
    rises = np.flatnonzero(a["trigger"])
    want = np.array([round((t - T0) * FS) + d for t in MARKER_TIMES])
    assert len(rises) == len(want) and np.max(np.abs(rises - want)) <= 1, (rises, want)


def test_a_gap_is_filled_and_bridged(tool, tmp_path):
    path = tmp_path / "g.xdf"
    session(path, gap=range(2000, 2050))  # 0.2 s lost
    rec = dnfkit.read_recording(str(path))
    assert rec["data"].shape == (2, N)
    assert np.all(np.isnan(rec["data"][:, 2000:2050])) and not np.any(np.isnan(rec["data"][:, :2000]))
    assert (2000, "gap 50 samples (xdf), bridged") in rec["events"]
    out = tmp_path / "g.tsv"
    run_tool(tool, "clean", path, "-o", out, "-q", "--signal-column", "Cz", "--reference-column", "Ring")
    cleaned = read_tsv(out)
    assert not np.any(np.isnan(cleaned["Cz_dnf"]))  # bridged as dnfkitd bridges a gap of its link


def test_cleaning_it_equals_cleaning_the_same_table(tool, tmp_path):
    path = tmp_path / "s.xdf"
    session(path)
    data = dnfkit.read_recording(str(path))["data"]
    table = tmp_path / "s.tsv"
    with open(table, "w") as f:
        f.write("Cz\tRing\n")
        for a, b in data.T:
            f.write(f"{a!r}\t{b!r}\n")
    run_tool(tool, "clean", path, "-o", tmp_path / "a.tsv", "-q", "--stream", "amp", "--signal-column", "Cz",
             "--reference-column", "Ring")
    run_tool(tool, "clean", table, "-o", tmp_path / "b.tsv", "-q", "--fs", FS, "--signal-column", "Cz",
             "--reference-column", "Ring", "--trigger-column", "0")
    a, b = read_tsv(tmp_path / "a.tsv"), read_tsv(tmp_path / "b.tsv")
    assert np.array_equal(a["Cz_dnf"], b["Cz_dnf"])
    assert np.count_nonzero(a["trigger"]) == len(MARKER_TIMES)


def test_streams_are_chosen_by_name(tool, tmp_path):
    path = tmp_path / "s.xdf"
    session(path)
    assert dnfkit.read_recording(str(path), stream="amp")["labels"] == ["Cz", "Ring"]
    with pytest.raises(RuntimeError, match="no stream named 'markerz'"):
        dnfkit.read_recording(str(path), stream="markerz")
    p = subprocess.run([tool, "clean", str(path), "-o", str(tmp_path / "x.tsv"), "--stream", "nope"],
                       capture_output=True, text=True)
    assert p.returncode == 1
    assert "s.xdf: no stream named 'nope' (the file has 'amp' (EEG), 'markers' (Markers))" in p.stderr
    with open(path, "r+b") as f:
        f.truncate(path.stat().st_size - 7)
    with pytest.raises(RuntimeError, match=r"s.xdf: byte \d+: a chunk of \d+ bytes where \d+ are left"):
        dnfkit.read_recording(str(path))


def test_dnfkitd_replays_a_stream_by_name(tmp_path):
    daemon = os.environ.get("DNFKITD")
    if not daemon:
        pytest.skip("dnfkitd is not built here: its replay of an XDF is not checked")
    path = tmp_path / "s.xdf"
    session(path)
    channel = '[[channel]]\nlabel = "Cz_clean"\nsignal = "Cz"\nreference = "Ring"\n'
    for stream, ok in (("amp", True), ("nope", False)):
        config = tmp_path / f"{stream}.toml"
        config.write_text(f'[source]\ntype = "replay"\nfile = "s.xdf"\nstream = "{stream}"\n' + channel)
        p = subprocess.run([daemon, "--config", str(config), "--check"], capture_output=True, text=True)
        if ok:
            assert p.returncode == 0 and "configuration OK" in p.stdout, p.stderr
        else:
            assert p.returncode != 0 and "no stream named 'nope' (the file has 'amp' (EEG), 'markers' (Markers))" in p.stderr
