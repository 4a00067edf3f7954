"""The dsp bindings: against scipy (to the tolerances of tests/dsp) and against the dnfkit tool (bit for bit)."""

import numpy as np
import pytest
import scipy.signal as ss

import dnfkit
from conftest import identical, run_json, run_tool


def near_relative(got, expected, rel, floor):
    """tests/support near_relative: |got - expected| <= rel * max(|expected|, floor), elementwise."""
    return np.all(np.abs(got - expected) <= rel * np.maximum(np.abs(expected), floor))


CASES = [(1, "lowpass", 30.0), (2, "highpass", 0.5), (4, "lowpass", 40.0), (8, "highpass", 5.0),
         (2, "bandstop", [48.75, 51.25]), (3, "bandpass", [8.0, 12.0]), (6, "bandpass", [5.0, 20.0]),
         (16, "lowpass", 100.0)]


@pytest.mark.parametrize("order, btype, cutoff", CASES)
def test_butter_equals_scipy(order, btype, cutoff):
    got = dnfkit.butter(order, cutoff, btype, fs=250.0)
    ref = ss.butter(order, cutoff, btype, fs=250.0, output="sos")
    assert got.shape == ref.shape and got.dtype == np.float64
    for row_got, row in zip(got, ref):  # 1e-9 of the largest coefficient of b and of a (test_butterworth.cpp)
        assert near_relative(row_got[:3], row[:3], 1e-9, np.max(np.abs(row[:3])))
        assert near_relative(row_got[3:], row[3:], 1e-9, np.max(np.abs(row[3:])))
    # scipy's normalised frequencies without fs, too
    assert near_relative(dnfkit.butter(2, 0.2), ss.butter(2, 0.2, output="sos"), 1e-9, 1.0)


@pytest.mark.parametrize("order, btype, cutoff", CASES)
def test_sosfilt_equals_scipy_and_chunks_equal_one_call(order, btype, cutoff):
    x = np.random.default_rng(order).uniform(-1, 1, 20000)
    sos = dnfkit.butter(order, cutoff, btype, fs=250.0)
    ref = ss.sosfilt(sos, x)
    rms = np.sqrt(np.mean(ref ** 2))
    y = dnfkit.sosfilt(sos, x)
    assert near_relative(y, ref, 1e-9, rms)  # 1e-9 of the output's RMS (test_butterworth.cpp)
    f = dnfkit.SosFilter(sos)
    parts = [f.filter(x[i:i + m]) for i, m in ((0, 1), (1, 31), (32, 1024), (1056, len(x)))]
    assert identical(np.concatenate(parts), y)
    # The state is scipy's zf layout.
    _, zf = ss.sosfilt(sos, x, zi=np.zeros((sos.shape[0], 2)))
    assert f.state.shape == zf.shape and near_relative(f.state, zf, 1e-9, np.max(np.abs(zf)))
    g = dnfkit.SosFilter(sos)
    g.state = f.state
    assert identical(g.filter(x[:100]), f.filter(x[:100]))
    assert near_relative(dnfkit.sosfilt_zi(sos), ss.sosfilt_zi(sos), 1e-9, 1.0)


def test_sosfiltfilt_and_float32():
    x = np.random.default_rng(7).standard_normal(3000)
    sos = dnfkit.butter(2, [5.0, 20.0], "bandpass", fs=250.0)
    ref = ss.sosfiltfilt(sos, x)
    assert near_relative(dnfkit.sosfiltfilt(sos, x), ref, 1e-9, np.sqrt(np.mean(ref ** 2)))
    f32 = dnfkit.SosFilter(sos, dtype=np.float32)
    y = f32.filter(x.astype(np.float32))
    assert y.dtype == np.float32 and f32.dtype == np.float32
    # float has 24-bit mantissas: within 1e-5 of double (test_biquad.cpp)
    assert np.max(np.abs(y - ss.sosfilt(sos, x))) < 1e-5
    g32 = dnfkit.SosFilter(sos, dtype=np.float32)
    assert identical(np.concatenate([g32.filter(x[:10].astype(np.float32)), g32.filter(x[10:].astype(np.float32))]), y)


WELCH_CASES = [
    dict(),
    dict(nperseg=250, scaling="spectrum"),
    dict(nperseg=128, noverlap=100, nfft=256, window="hamming"),
    dict(nperseg=200, window="blackman", average="median", detrend=False),
    dict(nperseg=64, window="boxcar"),
]


@pytest.mark.parametrize("kw", WELCH_CASES)
def test_welch_equals_scipy(kw):
    x = np.random.default_rng(11).standard_normal(5000) + np.sin(np.arange(5000) * 0.3)
    f, p = dnfkit.welch(x, fs=250.0, **kw)
    fr, pr = ss.welch(x, fs=250.0, **kw)
    assert np.array_equal(f, fr)
    # 1e-9 relative per bin, with 1e-3 of the largest bin as the floor (test_welch.cpp)
    assert near_relative(p, pr, 1e-9, 1e-3 * np.max(pr))


def test_welch_kaiser():
    x = np.random.default_rng(12).standard_normal(2000)
    _, p = dnfkit.welch(x, fs=100.0, window=("kaiser", 8.0), nperseg=100)
    _, pr = ss.welch(x, fs=100.0, window=("kaiser", 8.0), nperseg=100)
    assert near_relative(p, pr, 1e-9, 1e-3 * np.max(pr))


def test_welch_equals_the_psd_command(tool, sim):
    path, rec = sim
    j = run_json(tool, "psd", path, "--fs", 250, "--column", "inner", "--nperseg", 500, "--window", "hamming",
                 "--scaling", "spectrum", "--json")
    f, p = dnfkit.welch(rec["inner"], fs=250.0, nperseg=500, window="hamming", scaling="spectrum")
    assert identical(f, np.array(j["freq"])) and identical(p, np.array(j["psd"]))


def test_lms_matches_a_numpy_reference_and_chunks():
    rng = np.random.default_rng(5)
    x = rng.standard_normal(3000)
    d = np.convolve(x, [0.5, -0.3, 0.2])[:3000] + 0.01 * rng.standard_normal(3000)
    for normalised, step in ((False, 0.01), (True, 0.5)):
        f = dnfkit.LmsFilter(taps=8, step=step, normalised=normalised)
        e = f.adapt(x, d)
        w, line, ref = np.zeros(8), np.zeros(8), np.empty(3000)
        for n in range(3000):
            line = np.concatenate([[x[n]], line[:-1]])
            ref[n] = d[n] - w @ line
            mu = step / (1e-15 + line @ line) if normalised else step
            w = w + mu * ref[n] * line
        # The C++ inner product may sum in another order: rounding-level agreement.
        assert np.max(np.abs(e - ref)) < 1e-9 and np.max(np.abs(f.weights - w)) < 1e-9
        assert np.allclose(f.weights[:3], [0.5, -0.3, 0.2], atol=0.02)
        g = dnfkit.LmsFilter(taps=8, step=step, normalised=normalised)
        assert identical(np.concatenate([g.adapt(x[:1], d[:1]), g.adapt(x[1:33], d[1:33]), g.adapt(x[33:], d[33:])]), e)
    h = dnfkit.LmsFilter(taps=3, dtype=np.float32)
    h.weights = np.array([1, 2, 3], dtype=np.float32)
    assert h.filter(np.array([1, 0, 0, 0], dtype=np.float32)).tolist() == [1, 2, 3, 0]


def test_paper_evoked_and_snr_equal_the_cli(tool, sim, tmp_path):
    path, rec = sim
    j = run_json(tool, "p300", path, "--fs", 250, "--column", "inner", "--trigger-column", "trigger", "--json",
                 "--start", 2, "--drop-incomplete")
    e = dnfkit.paper_evoked(rec["inner"], rec["trigger"], 250.0, start=2.0, drop_incomplete=True)
    assert identical(e["average"], np.array(j["average"])) and identical(e["times"], np.array(j["times"]))
    assert e["used"] == j["epochs_used"] and e["incomplete"] == j["epochs_incomplete"]
    j = run_json(tool, "p300", path, "--fs", 250, "--column", "outer", "--trigger-column", "trigger", "--mode", "mne",
                 "--json", "--drop-incomplete", "--reject", 1e-4)
    events = np.array(j["events"], dtype=np.int64)
    m = dnfkit.average_epochs(rec["outer"], events, 250.0, reject=1e-4)
    assert identical(m["average"], np.array(j["average"])) and m["used"] == j["epochs_used"]
    assert m["rejected"] == j["epochs_rejected"]
    two = dnfkit.average_epochs(np.vstack([rec["outer"], rec["inner"]]), events, 250.0, baseline=None)
    assert two["average"].shape == (2, len(two["times"]))

    out = tmp_path / "clean.tsv"
    run_tool(tool, "clean", path, "-o", out, "--fs", 250, "-q")
    j = run_json(tool, "snr", out, "--start", 10, "--band", "5:100", "--json")
    cleaned = dnfkit.clean(rec["inner"], rec["outer"], 250.0, rec["trigger"])
    for column in ("signal", "dnf", "lms", "laplace"):
        s = dnfkit.paper_snr(cleaned[column], cleaned["trigger"], 250.0, band=(5.0, 100.0), start=10.0)
        r = j["recordings"][0]
        assert s["snr_db"] == r["snr_db"][column] and s["noise_power"] == r["noise_power"][column]
        assert s["signal_power"] == r["signal_power"][column] and s["band"] == (5.0, 100.0)


def test_average_epochs_equals_mne():
    mne = pytest.importorskip("mne")
    rng = np.random.default_rng(8)
    data = rng.standard_normal((2, 5000)) * 1e-5
    events = np.array([300, 1000, 1800, 2500, 4000])
    ours = dnfkit.average_epochs(data, events, 250.0, tmin=-0.2, tmax=0.5, baseline=(None, 0.0))
    info = mne.create_info(["a", "b"], 250.0, "eeg")
    raw = mne.io.RawArray(data, info, verbose=False)
    ev = np.column_stack([events, np.zeros(5, int), np.ones(5, int)])
    evoked = mne.Epochs(raw, ev, tmin=-0.2, tmax=0.5, baseline=(None, 0), verbose=False, preload=True).average()
    assert np.allclose(ours["average"], evoked.data, rtol=1e-9, atol=1e-18)
    assert np.allclose(ours["times"], evoked.times, rtol=0, atol=1e-12)


def synthetic_ecg(fs, seconds, rng):
    t = np.arange(int(fs * seconds)) / fs
    beats = np.arange(0.5, seconds, 0.8)
    ecg = sum(1e-3 * np.exp(-0.5 * ((t - b) / 0.012) ** 2) for b in beats)
    return ecg + 2e-5 * rng.standard_normal(t.size), beats


def test_beat_snr_follows_its_definition():
    fs = 250.0
    rng = np.random.default_rng(4)
    ecg, beats = synthetic_ecg(fs, 90, rng)
    peaks = dnfkit.find_r_peaks(ecg, fs)
    assert peaks.dtype == np.int64 and len(peaks) == len(beats)
    assert np.all(np.abs(peaks / fs - beats) < 0.02)
    # The definition in beat_snr.hpp with scipy: band-pass 0.5-45 Hz zero-phase, epochs after 30 s.
    noisy = ecg + 1e-4 * rng.standard_normal(ecg.size)
    sos = ss.butter(2, [0.5, 45.0], "bandpass", fs=fs, output="sos")
    col, inp = ss.sosfiltfilt(sos, noisy), ss.sosfiltfilt(sos, ecg)
    before, after = int(np.floor(0.25 * fs)), int(np.floor(0.45 * fs))
    kept = [p for p in peaks if p - before >= 30 * fs and p + after < len(ecg)]
    ep = np.array([col[p - before:p + after + 1] for p in kept])
    ref = np.array([inp[p - before:p + after + 1] for p in kept])
    mean_beat, mean_in = ep.mean(axis=0), ref.mean(axis=0)
    snr = 10 * np.log10(np.mean((mean_beat - mean_beat.mean()) ** 2) / np.mean((ep - mean_beat) ** 2))
    s = dnfkit.beat_locked_snr(noisy, ecg, peaks, fs)
    assert s["beats"] == len(kept)
    assert abs(s["snr_db"] - snr) < 1e-6
    assert abs(s["beat_kept"] - (mean_beat @ mean_in) / (mean_in @ mean_in)) < 1e-9


def test_quality_measures():
    rng = np.random.default_rng(6)
    clean = rng.standard_normal(1000)
    out = 0.9 * clean + 0.1 * rng.standard_normal(1000)
    assert abs(dnfkit.snr_db(out, clean) - 10 * np.log10(np.sum(clean ** 2) / np.sum((out - clean) ** 2))) < 1e-9
    g = (out @ clean) / (clean @ clean)
    assert abs(dnfkit.best_fit_gain(out, clean) - g) < 1e-12
    x = rng.standard_normal(2500)
    _, p = ss.welch(x, fs=250.0, nperseg=250, scaling="spectrum")
    f = np.arange(p.size) * 1.0
    assert abs(dnfkit.noise_band_power(x, 250.0, 5.0, 100.0) - p[(f >= 5) & (f <= 100)].sum()) < 1e-9 * p.sum()


def test_recordings_and_the_simulator(tool, sim, tmp_path):
    path, rec = sim
    # The simulator equals `dnfkit sim`.
    s = dnfkit.simulate(seconds=40, seed=3)
    for name in ("inner", "outer", "trigger", "clean", "noise"):
        assert identical(s[name], rec[name]), name
    r = dnfkit.read_recording(path)
    assert r["labels"] == ["sample", "inner", "outer", "trigger", "clean", "noise"]
    assert identical(r["data"][1], rec["inner"])
    dnfkit.write_recording(tmp_path / "x.edf", {"Cz": rec["inner"], "Ring": rec["outer"]}, 250.0,
                           events=[(100, "stim")])
    e = dnfkit.read_recording(tmp_path / "x.edf")
    assert e["labels"] == ["Cz", "Ring"] and e["fs"] == 250.0 and e["events"] == [(100, "stim")]
    assert np.max(np.abs(e["data"][0] - rec["inner"])) < 1e-3 * np.max(np.abs(rec["inner"]))
    run_tool(tool, "clean", tmp_path / "x.edf", "-o", tmp_path / "x-clean.tsv", "-q")
