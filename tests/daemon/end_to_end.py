"""dnfkitd end to end, on loopback and ptys only.

usage: end_to_end.py DNFKITD DNFKIT ATTYS_EMULATOR [quick]

quick: parts 1 and 5 only (the sanitizer build runs these).

1. emulator -> daemon -> client: the client's values are bit-identical to
   `dnfkit clean` run on the raw recording the daemon wrote;
2. faults (drops, truncated and LF-only lines, garbage, a stall, a
   disconnect): counters and gap events, recovery, no silent holes;
3. a slow client and nine fast ones: the fast ones get every sample;
4. kill -9 while recording: the file opens and holds all but the last second;
5. bad configurations and bad client requests.
"""
import atexit
import json
import os
import resource
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks, kill_all  # noqa: E402
from loopback import connect, free_ports  # noqa: E402

check = Checks()
import time

import numpy as np

DNFKITD, DNFKIT, EMULATOR = (os.path.abspath(p) for p in sys.argv[1:4])
QUICK = "quick" in sys.argv[4:]
work = tempfile.mkdtemp(prefix="dnfkitd-test-")
atexit.register(shutil.rmtree, work, ignore_errors=True)
os.chdir(work)
children = []
atexit.register(kill_all, children)  # before the rmtree above: atexit runs last first


def start(cmd, log):
    p = subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT)
    children.append(p)
    return p


def write_config(name, source, extra_stream="", record="rec.bdf", channels=None):
    port, meta = free_ports(2)
    chans = channels or '[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n'
    rec = f'[record]\nfile = "{record}"\n' if record else ""
    with open(name, "w") as f:
        f.write(f"{source}\n{chans}\n[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n{extra_stream}\n{rec}")
    return port, meta


class Client:
    def __init__(self, port, rcvbuf=None):
        if rcvbuf:
            self.sock = socket.socket()
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
            deadline = time.time() + 10
            while True:
                try:
                    self.sock.connect(("127.0.0.1", port))
                    break
                except OSError:
                    if time.time() > deadline:
                        raise
                    time.sleep(0.05)
        else:
            self.sock = connect(port)
        self.buf = b""
        self.preamble = None
        self.n = None

    def read_for(self, seconds):
        self.sock.settimeout(0.2)
        end = time.time() + seconds
        while time.time() < end:
            try:
                data = self.sock.recv(1 << 16)
                if not data:
                    break
                self.buf += data
            except socket.timeout:
                pass
        return self.frames()

    def frames(self):
        if len(self.buf) < 32:
            return []
        self.preamble = self.buf[:32]
        self.n = struct.unpack("<I", self.preamble[12:16])[0]
        size = 8 + 8 * self.n
        body = self.buf[32:]
        return [struct.unpack(f"<Q{self.n}d", body[i * size:(i + 1) * size]) for i in range(len(body) // size)]


def metadata(port, request=b'{"request": "metadata"}\n'):
    m = connect(port)
    m.sendall(request)
    line = m.makefile().readline()
    m.close()
    return json.loads(line)


def stop(p, sig=signal.SIGTERM):
    p.send_signal(sig)
    try:
        return p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        return None


def clean_recording(path, config=None):
    extra = ["--config", config] if config else []
    out = subprocess.run([DNFKIT, "clean", path, "-o", "clean.tsv", "--signal-column", "1", "--reference-column", "2",
                          "--trigger-column", "3", "-q"] + extra, capture_output=True, text=True)
    if out.returncode != 0:
        return None
    with open("clean.tsv") as f:
        header = f.readline().rstrip("\n").split("\t")
    data = np.loadtxt("clean.tsv", skiprows=1, ndmin=2)
    # By the chain's names: clean labels the columns by the signal's (S, S_dnf, S_lms ...).
    signal = header[1]
    names = ["signal" if h == signal else h[len(signal) + 1:] if h.startswith(signal + "_") else h for h in header]
    return {h: data[:, i] for i, h in enumerate(names)}


attys_source = '[source]\ntype = "attys"\ndevice = "{link}"\nrate = 250\n'

# --- 1. bit-identical to dnfkit clean on the daemon's raw recording ---------
link = os.path.join(work, "attys")
emu = start([EMULATOR, "--link", link, "--seconds", "60", "--seed", "3"], "emu.log")
time.sleep(0.3)
# One file for both programs: dnfkitd runs it, and `dnfkit clean --config`
# reads the same chain sections (non-default values, an LMS baseline) to
# reproduce the stream from the recording.
chain_sections = ('[dnf]\ntaps = 40\nlearning_rate = 0.02\n[prefilter]\nreference_highpass = 15.0\nmains = 60\n'
                  '[baselines]\nlms = true\n')
port, meta = write_config("d.toml", chain_sections + attys_source.format(link=link), 'trigger = "din"')
d = start([DNFKITD, "--config", "d.toml"], "d.log")
c = Client(port)
frames = c.read_for(4.0)
m = metadata(meta)
rc = stop(d)
check(rc == 0, f"SIGTERM: exit 0 (got {rc})")
check(c.preamble is not None and struct.unpack(">II", c.preamble[:8]) == (1, 1)
      and struct.unpack("<III", c.preamble[8:20]) == (250, 3, 1), "preamble: version 1, LE, 250 Hz, 3 channels, 1 sample")
check(len(frames) > 700, f"about 4 s of frames ({len(frames)})")
counters = [f[0] for f in frames]
check(counters == list(range(counters[0], counters[0] + len(counters))), "sample counters contiguous")
check(m["stream_id"].startswith("dnfkit-") and m["fs"] == 250
      and [ch["label"] for ch in m["channels"]] == ["Cz", "Cz_lms", "din"] and m["channels"][0]["unit"] == "V"
      and m["channels"][0]["filter"]["taps"] == 40 and m["channels"][0]["filter"]["reference_highpass_hz"] == 15
      and m["channels"][0]["filter"]["baselines"] == ["lms"], f"metadata: id, rate, labels, units, filter {m['channels']}")
check(m["counters"]["samples_lost"] == 0 and m["counters"]["lines_malformed"] == 0 and len(m["clients"]) == 1,
      "metadata: counters and clients")
# The daemon's own handling time per frame (arrival at the source to the
# stream): every frame so far counted, quantiles in order, a 40-tap chain at
# 250 Hz far below a frame's 4 ms.
handling = m["counters"].get("frame_handling_ms", {})
check(handling.get("frames", 0) >= len(frames) and 0 < handling["p50"] <= handling["p99"] <= handling["p999"]
      <= handling["max"] and handling["p50"] < 4.0, f"metadata: frame handling time {handling}")
# The do-no-harm guard: reference high-pass 15 Hz -> its signal band lies below 15 Hz.
harm = m["counters"].get("do_no_harm", {}).get("Cz", {})
check(harm.get("below_hz") == 15 and harm.get("guard") is True and isinstance(harm.get("warning"), bool)
      and 0.0 <= harm.get("applied", -1) <= 1.0 and isinstance(harm.get("signal_band_snr_db"), float),
      f"metadata: do-no-harm guard {harm}")
# The whole-band rule live (issue 34): the octave where the output gains most over the input.
# Nothing before the warm-up ends (1540 samples here: 6.2 s, the run is 4 s).
band = harm.get("worst_band")
warm = m["counters"]["samples_received"] > m["channels"][0]["filter"]["warmup_samples"]
check((band is None and not warm) or (band is not None and 1.0 <= band["low_hz"] < band["high_hz"] <= 125.0
                                      and isinstance(band["change_db"], float)),
      f"metadata: the worst octave band only after the warm-up {band}")
# Its SNR as said: a capped reading in words, never "+99 dB" (issue 35).
snr = harm.get("signal_band_snr", "")
check(snr in ("no noise found yet", "noise everywhere: estimate capped")
      or (snr.endswith(" dB") and abs(float(snr[:-3])) < 99 and abs(harm["signal_band_snr_db"]) < 99),
      f"metadata: the guard's SNR said {snr!r}")
ref = clean_recording("rec.bdf", "d.toml")
check(ref is not None, "dnfkit clean reads the daemon's recording with the daemon's configuration")
if ref is not None and frames:
    got = np.array([f[1] for f in frames])
    got_lms = np.array([f[2] for f in frames])
    trig = np.array([f[3] for f in frames])
    idx = np.array(counters)
    same = len(ref["dnf"]) > idx[-1] and np.array_equal(got.view(np.uint64), ref["dnf"][idx].view(np.uint64)) \
        and np.array_equal(got_lms.view(np.uint64), ref["lms"][idx].view(np.uint64)) \
        and np.array_equal(trig, ref["trigger"][idx])
    check(same, f"client values (DNF and LMS) bit-identical to `dnfkit clean --config` of the same file on the "
                f"recording ({len(idx)} samples)")
    default = clean_recording("rec.bdf")
    check(default is not None and not np.array_equal(default["dnf"][idx], ref["dnf"][idx]),
          "the file's chain settings took effect (defaults give another output)")
import mne  # noqa: E402
mne.set_log_level("ERROR")
raw = mne.io.read_raw_bdf("rec.bdf", preload=True)
check(raw.info["sfreq"] == 250 and "Cz" in raw.ch_names and "ch1" in raw.ch_names, "MNE reads the recording")
# The daemon's stream id is stable across restarts.
d = start([DNFKITD, "--config", "d.toml"], "d2.log")
m2 = metadata(meta)
stop(d)
check(m2["stream_id"] == m["stream_id"], "stream id stable across restarts")
stop(emu)

# --- the digital input's events as annotations (issue 35) ---------------------
# The emulator plays a file whose trigger pulses every 0.4 s on DIN0; each
# change of the DIN to a non-zero value is an annotation at its sample.
tt = np.arange(250 * 10) / 250
trig = ((np.arange(len(tt)) % 100) < 5).astype(float)
np.savetxt("din.tsv", np.column_stack([np.arange(len(tt)), 1e-5 * np.sin(2 * np.pi * 10 * tt),
                                       1e-5 * np.cos(2 * np.pi * 70 * tt), trig]), delimiter="\t", fmt="%.9g")
din_link = os.path.join(work, "attys-din")
emu = start([EMULATOR, "--link", din_link, "--file", "din.tsv"], "emu-din.log")
time.sleep(0.3)
port, meta = write_config("din.toml", attys_source.format(link=din_link), record="din.bdf")
d = start([DNFKITD, "--config", "din.toml"], "din.log")
Client(port).read_for(3.0)
stop(d)
stop(emu)
raw = mne.io.read_raw_bdf("din.bdf", preload=True, infer_types=True)
# Types where MNE looks for them: volts EEG, the digital input the "Status"
# channel (stim, MNE's default name for it), the sensors misc by their
# "MISC " prefix, in their own units (not volts).
types = dict(zip(raw.ch_names, raw.get_channel_types()))
check(types.get("ch1") == "eeg" and types.get("Status") == "stim" and types.get("accel_x") == "misc"
      and types.get("mag_z") == "misc" and "din" not in types, f"MNE's channel types of the recording: {types}")
with open("din.bdf", "rb") as f:
    head = f.read(256 * 12)
ns = int(head[252:256])
transducers = [head[256 + 16 * ns + 80 * k:256 + 16 * ns + 80 * (k + 1)].decode().strip() for k in range(ns)]
dimensions = [head[256 + 96 * ns + 8 * k:256 + 96 * ns + 8 * (k + 1)].decode().strip() for k in range(ns)]
# MNE 1.3 keeps "T" but shows "m/s^2", outside its list of BIDS units, as "n/a": the header says it.
check(dimensions[3] == "m/s^2" and raw._orig_units.get("mag_x") == "T",
      f"the sensors in their units: {dimensions[:6]}, MNE {raw._orig_units}")
check(transducers[2] == "digital input din" and transducers[3] == "source channel accel_x",
      f"the source's labels kept in the transducer field: {transducers[:4]}")
din = raw.get_data(picks=["Status"])[0]
changes = [i for i in range(len(din)) if din[i] != 0 and (i == 0 or din[i] != din[i - 1])]
din_notes = [a for a in raw.annotations if a["description"].startswith("din ")]
onsets = [int(round(a["onset"] * 250)) for a in din_notes]
check(len(changes) >= 5 and onsets == changes,
      f"the DIN's events are annotated at their samples ({len(din_notes)} annotations, {len(changes)} changes)")
events, ids = mne.events_from_annotations(raw)
din_ids = {v for k, v in ids.items() if k.startswith("din ")}
check(sum(e[2] in din_ids for e in events) == len(changes), f"MNE reads them as events ({ids})")
found = mne.find_events(raw, shortest_event=1)
check([int(e[0]) for e in found] == changes, f"mne.find_events finds the DIN's events on its own ({len(found)})")

fs = 1000
t = np.arange(fs * 30) / fs
sig = np.column_stack([np.arange(len(t)), 1e-4 * np.sin(2 * np.pi * 10 * t), 5e-5 * np.sin(2 * np.pi * 60 * t)])
np.savetxt("fast.tsv", sig, delimiter="\t", header="index\tinner\touter", comments="")
replay_channel = '[[channel]]\nlabel = "Cz"\nsignal = "inner"\nreference = "outer"\n'
if not QUICK:
    # --- 2. faults -----------------------------------------------------------------
    emu = start([EMULATOR, "--link", link, "--seconds", "60", "--drop", "0.01", "--truncate", "0.01", "--lf-only", "0.01",
                 "--garbage", "0.01", "--stall-at", "3", "--stall-seconds", "3", "--disconnect-at", "9"], "emu2.log")
    time.sleep(0.3)
    port, meta = write_config("f.toml", attys_source.format(link=link), record="faults.bdf")
    d = start([DNFKITD, "--config", "f.toml"], "f.log")
    c = Client(port)
    frames = c.read_for(13.0)
    m = metadata(meta)
    stop(d)
    stop(emu)
    k = m["counters"]
    check(k["samples_lost"] > 750 and k["lines_malformed"] > 5 and k["reconnects"] >= 2,
          f"fault counters: lost {k['samples_lost']}, malformed {k['lines_malformed']}, reconnects {k['reconnects']}")
    gaps = k["gaps"]
    check(len(gaps) > 5 and any("reconnect" in g["reason"] for g in gaps), f"gap events ({len(gaps)}), a reconnect among them")
    counters = [f[0] for f in frames]
    # With sample counters the stream skips the instants of long gaps (the
    # chains restarted) and carries the bridged ones: every jump is a run of
    # reported gaps too long to bridge (an outage is reported in parts: when
    # the watchdog fires, and when samples flow again), and nothing else is
    # missing.
    jumps = {a + 1: b - a - 1 for a, b in zip(counters, counters[1:]) if b != a + 1}
    restarted = {}
    bridge_limit = 0.5 * 250  # the default [source] bridge_seconds at 250 Hz
    for g in sorted((g for g in gaps if g["count"] > bridge_limit), key=lambda g: g["first"]):
        run = next((f for f, n in restarted.items() if f + n == g["first"]), None)
        if run is None:
            restarted[g["first"]] = g["count"]
        else:
            restarted[run] += g["count"]
    check(jumps and jumps == {f: n for f, n in restarted.items() if f > counters[0]},
          f"every jump in the counters is a run of unbridged gaps ({jumps} against {restarted})")
    check(any(g["count"] <= bridge_limit for g in gaps), "short gaps were reported (and bridged)")
    check(counters[-1] > 12 * 250 - 100, "streaming recovered after the stall and the disconnect")
    r = subprocess.run([DNFKIT, "clean", "faults.bdf", "-o", "faults.tsv", "--signal-column", "1", "--reference-column", "2",
                        "-q"], capture_output=True, text=True)
    raw = mne.io.read_raw_bdf("faults.bdf", preload=True)
    annotated = sum(int(a["description"].split()[1]) for a in raw.annotations if a["description"].startswith("gap"))
    check(r.returncode == 0 and raw.n_times >= k["last_sample"] + 1,
          f"the recording has a row for every instant ({raw.n_times} rows, last sample {k['last_sample']}; "
          f"dnfkit clean: {r.stderr.strip()})")
    check(annotated == k["samples_lost"], f"every lost sample is annotated in the recording ({annotated} of {k['samples_lost']})")

    # --- 3. a slow client and nine fast ones ------------------------------------------
    chans = "".join(f'[[channel]]\nlabel = "c{i}"\nsignal = "inner"\nreference = "outer"\n' for i in range(4))
    for policy in ("drop_oldest", "disconnect"):
        port, meta = write_config("s.toml", f'[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = {fs}\n',
                                  f'queue_seconds = 0.2\nslow_client = "{policy}"\nstuck_client_seconds = 60', record=None, channels=chans)
        d = start([DNFKITD, "--config", "s.toml"], "s.log")
        slow = Client(port, rcvbuf=2048)
        fast = [Client(port) for _ in range(9)]
        end = time.time() + 6
        while time.time() < end:
            for f in fast:
                f.read_for(0.02)
        mid = metadata(meta)
        stop(d)
        complete = True
        for f in fast:
            fr = f.frames()
            cs = [x[0] for x in fr]
            complete &= len(cs) > 4000 and cs == list(range(cs[0], cs[0] + len(cs)))
        check(complete, f"{policy}: the nine fast clients got every sample")
        if policy == "drop_oldest":
            slow_stats = [c for c in mid["clients"] if c["dropped"] > 0]
            check(len(slow_stats) == 1 and mid["frames_dropped_for_slow_clients"] > 0,
                  f"drop_oldest: the slow client lost frames, counted ({mid['frames_dropped_for_slow_clients']})")
        else:
            check(len(mid["clients"]) == 9, f"disconnect: the slow client was dropped ({len(mid['clients'])} clients left)")

    # --- 4. kill -9 while recording -------------------------------------------------------
    port, meta = write_config("k.toml", f'[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = {fs}\n', record="killed.bdf",
                              channels=replay_channel)
    d = start([DNFKITD, "--config", "k.toml"], "k.log")
    c = Client(port)
    c.read_for(3.5)
    last = c.frames()[-1][0]
    d.kill()
    d.wait()
    raw = mne.io.read_raw_bdf("killed.bdf", preload=True)
    check(raw.n_times >= last + 1 - fs and raw.n_times % fs == 0,
          f"kill -9: MNE opens the file, {raw.n_times} samples of the {last + 1} streamed (at most 1 s lost)")
    r = subprocess.run([DNFKIT, "clean", "killed.bdf", "-o", "killed.tsv", "--signal-column", "1", "--reference-column", "2",
                        "-q"], capture_output=True, text=True)
    check(r.returncode == 0, f"kill -9: dnfkit clean (EDFlib) opens the file too {r.stderr.strip()}")

# --- 5. bad configurations and bad requests ----------------------------------------
bad = {
    "unknown key": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\nspeed = 2\n', "source.speed: unknown key"),
    "no source": ('[[channel]]\nsignal = "a"\nreference = "b"\n', "source: missing"),
    "bad type": ('[source]\ntype = "usb"\n', "source.type"),
    "gain not a number": ('[source]\ntype = "attys"\ndevice = "/dev/null"\ngain = ["a", {}]\n[[channel]]\nsignal = "ch1"\n'
                          'reference = "ch2"\n', 'bad.toml:4: source.gain: gain 1: expected a number'),
    "gain not offered": ('[source]\ntype = "attys"\ndevice = "/dev/null"\ngain = [1, 5]\n[[channel]]\nsignal = "ch1"\n'
                         'reference = "ch2"\n', 'bad.toml:4: source.gain: Attys: no gain x5 (1, 2'),
    "missing channel": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n', "channel: missing"),
    "no token": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\nreference = "outer"\n'
                 '[stream]\naddress = "0.0.0.0"\n', "stream.token"),
    "bad port": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\nreference = "outer"\n'
                 '[stream]\nport = 70000\n', "stream.port"),
    "unknown source channel": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "Fz"\n'
                               'reference = "outer"\n', "channel[0].signal: no source channel 'Fz'"),
    "bad taps": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\nreference = "outer"\n'
                 '[channel.dnf]\ntaps = "many"\n', 'bad.toml:9: channel[0].dnf.taps: expected a whole number >= 1, got the string "many"'),
    "bad normalise": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[dnf]\nnormalise = 3\n[[channel]]\nsignal = "inner"\n'
                      'reference = "outer"\n', "bad.toml:6: dnf.normalise: expected true or false, got the integer 3"),
    "old inline chain key": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\n'
                             'reference = "outer"\ntaps = 20\n', "bad.toml:8: channel[0].taps: unknown key"),
    "bad threads": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\nreference = "outer"\n'
                    '[processing]\nthreads = 1000\n', "bad.toml:9: processing.threads: must be 0 (automatic) .. 256"),
    "bad realtime priority": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1000\n[[channel]]\nsignal = "inner"\n'
                              'reference = "outer"\n[processing]\nrealtime_priority = 100\n',
                              "bad.toml:9: processing.realtime_priority: must be 0 (off) .. 99"),
    "TOML syntax": ('[source\n', "bad.toml:1"),
    "absurd rate": ('[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = 1e308\n[[channel]]\nsignal = "inner"\n'
                    'reference = "outer"\n', "bad.toml:4: source.fs: must be above 0 and at most 100000 Hz"),
}
for what, (text, expect) in bad.items():
    with open("bad.toml", "w") as f:
        f.write(text)
    r = subprocess.run([DNFKITD, "--config", "bad.toml"], capture_output=True, text=True, timeout=20)
    # Bad usage, exit 2, as a bad flag (issue 35).
    check(r.returncode == 2 and expect in r.stderr,
          f"bad config ({what}): exit 2 and '{expect}' (exit {r.returncode}: {r.stderr.strip()})")
port, meta = write_config("g.toml", f'[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = {fs}\n', record=None,
                          channels=replay_channel)
d = start([DNFKITD, "--config", "g.toml"], "g.log")
for req, expect in ((b"hello\n", "not a JSON object"), (b'{"request": "shutdown"}\n', "unknown request"),
                    (b"[1,2]\n", "expected"), (b"x" * 5000 + b"\n", "longer than 4096")):
    try:
        reply = metadata(meta, req)
        check(expect in reply.get("error", ""), f"bad request answered with an error: {reply}")
    except Exception as e:  # noqa: BLE001
        check(False, f"bad request {req[:20]!r}: {e}")
g = connect(port)
g.sendall(os.urandom(20000))  # garbage to the data port: ignored
time.sleep(0.5)
g.close()
check(d.poll() is None and metadata(meta)["fs"] == fs, "garbage from clients: the daemon runs on")
stop(d)

# [processing] realtime_priority: every thread under SCHED_FIFO, or (without
# CAP_SYS_NICE) an error that says what is missing.
port, meta = write_config("rt.toml", f'[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = {fs}\n'
                          '[processing]\nrealtime_priority = 5\n', record=None, channels=replay_channel)
d = start([DNFKITD, "--config", "rt.toml"], "rt.log")
try:
    d.wait(timeout=2)  # a refused priority ends the daemon at once
except subprocess.TimeoutExpired:
    pass
refused = d.poll() is not None
if refused:
    log = open("rt.log").read()
    check(d.returncode != 0 and "rt.toml: processing.realtime_priority = 5: cannot run under SCHED_FIFO" in log and
          "CAP_SYS_NICE" in log, f"realtime_priority without the capability: a clear error ({log.strip()})")
else:
    try:
        said = metadata(meta, b'{"request": "status"}\n').get("counters", {}).get("realtime_priority")
        tasks = [int(t) for t in os.listdir(f"/proc/{d.pid}/task")]
        policies = {t: (os.sched_getscheduler(t), os.sched_getparam(t).sched_priority) for t in tasks}
        check(said == 5 and len(tasks) >= 2 and all(p == (os.SCHED_FIFO, 5) for p in policies.values()),
              f"realtime_priority: the status says {said}, every thread is SCHED_FIFO at 5 {policies}")
    finally:
        stop(d)
# And the refusal itself, where the capability can be dropped here (when the
# run above was refused, it has been checked already).
if not refused:
    if shutil.which("setpriv") and resource.getrlimit(resource.RLIMIT_RTPRIO)[0] < 5:
        r = subprocess.run(["setpriv", "--bounding-set", "-sys_nice", "--inh-caps", "-sys_nice", DNFKITD, "--config",
                            "rt.toml"], capture_output=True, text=True, timeout=20)
        check(r.returncode == 1 and "rt.toml: processing.realtime_priority = 5: cannot run under SCHED_FIFO" in r.stderr
              and "CAP_SYS_NICE" in r.stderr, f"realtime_priority without CAP_SYS_NICE: a clear error ({r.stderr.strip()})")

# Beyond loopback a shared token is required, first, as a line.
token = "0123456789abcdef-token"
port, meta = write_config("t.toml", f'[source]\ntype = "replay"\nfile = "fast.tsv"\nfs = {fs}\n',
                          f'address = "0.0.0.0"\ntoken = "{token}"', record=None, channels=replay_channel)
d = start([DNFKITD, "--config", "t.toml"], "t.log")
wrong = connect(port)
wrong.sendall(b"guess\n")
wrong.settimeout(3)
try:
    got = wrong.recv(64)
except OSError:
    got = b""
right = connect(port)
right.sendall(token.encode() + b"\n")
right.settimeout(3)
pre = b""
while len(pre) < 32:
    chunk = right.recv(32 - len(pre))
    if not chunk:
        break
    pre += chunk
no_token = metadata(meta)
with_token = metadata(meta, json.dumps({"request": "metadata", "token": token}).encode() + b"\n")
stop(d)
check(got == b"" and len(pre) == 32, "token: a wrong one is disconnected unanswered, the right one gets the stream")
check(no_token.get("error") == "token required" and with_token.get("fs") == fs, "token: the metadata port asks for it too")

check.finish()
