"""dnfkitd keeps its recordings and its clients (issue 22), on loopback and ptys.

usage: recording_safety.py DNFKITD DNFKIT ATTYS_EMULATOR

1. a recording that fills its disk: a 200 kB tmpfs where this user may mount
   one, else a file-size limit (RLIMIT_FSIZE) on the daemon, named in the
   output. The recording stops and says why (log, status), the stream goes
   on without a lost or repeated frame and without a reconnect, the recording
   resumes in a new file once it can, and every file opens in MNE;
2. restarts: kill -9, start again, kill -9, start again, SIGTERM: no file is
   overwritten, each start says which name it took, a leftover FILE.part is
   kept beside and said so, and every recording opens in MNE; a time pattern
   in [record] file names the file by its start;
3. a link that never delivers a valid sample leaves no recording at all;
4. with a token: 100 silent or slow-talking peers keep connecting to each
   port while real clients always get in, and silent peers are closed after
   auth_seconds without holding a client slot;
5. configurations: keys of the other source type, a record path that is a
   directory or cannot be created, an fs that contradicts the file (key and
   values named), an unknown source channel or trigger (file:line), a
   mistyped rate (one prefix), a taken port (which one), a missing device
   path (refused at start, a warning in --check), a 1000 Hz replay
   checked at its own rate, and a replay of `dnfkit clean`'s output without
   fs (its time column gives the rate: --check checks at it, and it runs).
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
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks, kill_all, wait_for  # noqa: E402
from loopback import connect, free_ports  # noqa: E402

check = Checks()
DNFKITD, DNFKIT, EMULATOR = (os.path.abspath(p) for p in sys.argv[1:4])
work = tempfile.mkdtemp(prefix="dnfkitd-safety-")
os.chdir(work)
children = []
mounted = []


def cleanup():
    kill_all(children)
    for m in mounted:
        subprocess.run(["umount", "-l", m], capture_output=True)
    shutil.rmtree(work, ignore_errors=True)


atexit.register(cleanup)


def start(cmd, log, preexec=None):
    p = subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, preexec_fn=preexec)
    children.append(p)
    return p


def stop(p, sig=signal.SIGTERM):
    p.send_signal(sig)
    try:
        return p.wait(timeout=15)
    except subprocess.TimeoutExpired:
        p.kill()
        return None


def text(path):
    with open(path, errors="replace") as f:
        return f.read()


def request(port, what="status", token=None):
    m = connect(port)
    body = {"request": what}
    if token:
        body["token"] = token
    m.sendall((json.dumps(body) + "\n").encode())
    line = m.makefile().readline()
    m.close()
    return json.loads(line)


def emulator(name, extra=()):
    link = os.path.join(work, name + ".pty")
    start([EMULATOR, "--link", link, "--seconds", "60", "--seed", "5"] + list(extra), name + "-emu.log")
    wait_for(lambda: os.path.exists(link), 5)
    return link


def attys_config(name, link, record, stream=""):
    port, meta = free_ports(2)
    with open(name + ".toml", "w") as f:
        f.write(f'[source]\ntype = "attys"\ndevice = "{link}"\nrate = 250\n'
                f'[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n{stream}\n'
                + (f'[record]\nfile = "{record}"\n' if record else ""))
    return port, meta


class Reader(threading.Thread):
    """A data client reading frames with counters in the background."""

    def __init__(self, port, token=None):
        super().__init__(daemon=True)
        self.sock = connect(port)
        if token:
            self.sock.sendall((token + "\n").encode())
        self.buf = b""
        self.running = True
        self.start()

    def run(self):
        self.sock.settimeout(0.2)
        while self.running:
            try:
                data = self.sock.recv(1 << 16)
                if not data:
                    break
                self.buf += data
            except socket.timeout:
                pass
            except OSError:
                break

    def counters(self):
        self.running = False
        self.join(2)
        if len(self.buf) < 32:
            return []
        n = struct.unpack("<I", self.buf[12:16])[0]
        size = 8 + 8 * n
        body = self.buf[32:]
        return [struct.unpack("<Q", body[i * size:i * size + 8])[0] for i in range(len(body) // size)]


import mne  # noqa: E402

mne.set_log_level("ERROR")


def mne_seconds(path):
    try:
        raw = mne.io.read_raw_bdf(path, preload=True)
        return raw.n_times / raw.info["sfreq"]
    except Exception as e:  # noqa: BLE001
        print(f"  MNE cannot read {path}: {e}")
        return None


# --- 1. a full disk --------------------------------------------------------
def section_1():
    full = os.path.join(work, "full")
    os.mkdir(full)
    limit = None
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", full], capture_output=True).returncode == 0:
        mounted.append(full)
        how = "a 200 kB tmpfs"
        # About 4 s of recording (15 kB a second: 9 raw channels, 1 cleaned, the
        # notes) fit beside the filler; the filler's removal frees the disk.
        with open(os.path.join(full, "filler"), "wb") as f:
            f.write(b"\0" * (200 * 1024 - 3072 - 4 * 15000 - 8192))
    else:
        # Without mount rights: every file the daemon writes may grow to about
        # 4 s of recording (writes beyond fail with EFBIG, as on a full disk).
        limit = 3072 + 4 * 15000 + 1000
        how = f"a file-size limit of {limit} bytes (RLIMIT_FSIZE; mounting a tmpfs was refused)"
    print(f"disk full: {how}")
    link = emulator("full")
    port, meta = attys_config("full", link, os.path.join(full, "rec.bdf"))
    preexec = (lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))) if limit else None
    d = start([DNFKITD, "--config", "full.toml"], "full.log", preexec)
    reader = Reader(port)
    stopped = wait_for(lambda: "recording stopped: " in text("full.log"), 20)
    check(stopped, f"the full disk stops the recording and the log says so ({how})")
    status = request(meta)["counters"]["recording"]
    check(status["state"] == "stopped" and ("No space left" in status["error"] or "File too large" in status["error"])
          and status["failures"] >= 1 and "retry_in_seconds" in status,
          f"status: recording stopped, why, and when it retries ({status})")
    if not limit:
        os.remove(os.path.join(full, "filler"))
    resumed = wait_for(lambda: len(request(meta)["counters"]["recording"]["files"]) >= 2
                       and request(meta)["counters"]["recording"]["state"] == "recording", 15)
    status = request(meta)
    check(resumed, f"the recording resumes in a new file ({status['counters']['recording']['files']})")
    time.sleep(1.5)
    rc = stop(d)
    frames = reader.counters()
    log = text("full.log")
    check(rc == 0, f"SIGTERM after the failures: exit 0, no crash (got {rc}; {log[-300:]!r})")
    check(len(frames) > 1500 and frames == list(range(frames[0], frames[0] + len(frames))),
          f"the stream went on through the failure: {len(frames)} frames, none lost or repeated")
    check(status["counters"]["reconnects"] == 0 and "reconnecting" not in log,
          "the recorder's failure is not taken for a link fault (no reconnect)")
    files = status["counters"]["recording"]["files"]
    check(files[0].endswith("/rec.bdf") and files[1].endswith("/rec-2.bdf"), f"the new file has a new name ({files})")
    seconds = [mne_seconds(f) for f in files]
    check(all(s is not None and s >= 1 for s in seconds), f"MNE reads every file of the session ({seconds} s)")
    raw = mne.io.read_raw_bdf(files[1]) if seconds[1] else None
    note = raw.annotations.description[0] if raw is not None and len(raw.annotations) else ""
    check(note.startswith("continues stream sample "), f"the resumed file says where it continues ('{note}')")


# --- 2. restarts never overwrite ---------------------------------------------
def section_2():
    link = emulator("restart")
    rec = os.path.join(work, "rec.bdf")
    attys_config("restart", link, "rec.bdf")
    logs = []
    for k in range(3):
        d = start([DNFKITD, "--config", "restart.toml"], f"restart-{k}.log")
        logs.append(f"restart-{k}.log")
        time.sleep(3.5)
        if k < 2:
            d.kill()  # a crash; the unit restarts the daemon 2 s later
            d.wait()
        else:
            stop(d)
    names = ["rec.bdf", "rec-2.bdf", "rec-3.bdf"]
    check(all(os.path.exists(n) for n in names), f"three runs, three recordings ({sorted(os.listdir(work))})")
    seconds = [mne_seconds(n) for n in names if os.path.exists(n)]
    check(len(seconds) == 3 and all(s is not None and s >= 2 for s in seconds),
          f"crash, restart, crash, restart: every recording opens in MNE ({seconds} s)")
    check("rec.bdf exists and is kept; recording to " in text(logs[1]) and text(logs[1]).strip().count("rec-2.bdf") >= 1,
          "the restart says which name it took")
    # A crash before the first second is complete leaves FILE.part: kept beside.
    d = start([DNFKITD, "--config", "restart.toml"], "restart-3.log")
    wait_for(lambda: os.path.exists("rec-4.bdf.part"), 5)
    d.kill()
    d.wait()
    part = open("rec-4.bdf.part", "rb").read() if os.path.exists("rec-4.bdf.part") else None
    d = start([DNFKITD, "--config", "restart.toml"], "restart-4.log")
    time.sleep(2.5)
    stop(d)
    check(part is not None and open("rec-4.bdf.part", "rb").read() == part and os.path.exists("rec-5.bdf")
          and "kept " + os.path.join(work, "rec-4.bdf.part") + " beside" in text("restart-4.log"),
          "a crash's FILE.part is kept beside, the log says so, and the next name is used "
          f"({sorted(n for n in os.listdir(work) if n.startswith('rec'))}; {text('restart-4.log')[-400:]!r})")
    # A time pattern names the file by its start.
    with open("restart.toml") as f:
        config = f.read().replace('file = "rec.bdf"', 'file = "s-%Y%m%d-%H%M%S.bdf"')
    with open("pattern.toml", "w") as f:
        f.write(config)
    before = time.strftime("s-%Y%m%d-%H%M%S.bdf")
    d = start([DNFKITD, "--config", "pattern.toml"], "pattern.log")
    time.sleep(2.5)
    stop(d)
    after = time.strftime("s-%Y%m%d-%H%M%S.bdf")
    made = sorted(n for n in os.listdir(work) if n.startswith("s-") and n.endswith(".bdf"))
    check(len(made) == 1 and before <= made[0] <= after and mne_seconds(made[0]),
          f"[record] file = \"s-%Y%m%d-%H%M%S.bdf\" names the recording by its start ({made})")


# --- 3. no valid sample, no recording --------------------------------------------
def section_3():
    link = emulator("silent", ["--lf-only", "1"])
    attys_config("silent", link, "never.bdf")
    d = start([DNFKITD, "--config", "silent.toml"], "silent.log")
    time.sleep(4)
    rc = stop(d)
    check(rc == 0 and not os.path.exists("never.bdf") and not os.path.exists("never.bdf.part"),
          f"a link that never delivers a valid sample leaves no recording ({sorted(n for n in os.listdir(work) if 'never' in n)})")


# --- 4. the authentication deadline ---------------------------------------------
def section_4():
    TOKEN = "a-token-of-twenty-chars"
    link = emulator("auth")
    port, meta = attys_config("auth", link, None,
                              f'token = "{TOKEN}"\nmax_clients = 2\n')  # auth_seconds: its default, 2 s
    d = start([DNFKITD, "--config", "auth.toml"], "auth.log")
    connect(port).close()
    flooding = threading.Event()  # set: the flood stops (as it does when the daemon is gone)

    def flood(target, slow):
        """A peer that connects and says nothing (or a byte now and then, never a line), again and again."""
        while not flooding.is_set() and d.poll() is None:
            try:
                s = socket.create_connection(("127.0.0.1", target), timeout=5)
                s.settimeout(0.3)
                while not flooding.is_set():
                    if slow:
                        s.sendall(b"x")
                    try:
                        if s.recv(4096) == b"":
                            break
                    except socket.timeout:
                        pass
                s.close()
            except OSError:
                time.sleep(0.01)

    peers = [threading.Thread(target=flood, args=(p, k % 2 == 1), daemon=True) for p in (port, meta) for k in range(100)]
    for t in peers:
        t.start()
    time.sleep(1.5)
    resident = Reader(port, TOKEN)  # one client stays connected throughout
    got_in, answered = 0, 0
    for attempt in range(20):
        c = Reader(port, TOKEN)
        # Frames for 0.3 s, or up to 1.5 s when 200 peer threads slow this reader.
        wait_for(lambda: len(c.buf) >= 32 + 10 * 16, 1.5)
        got_in += len(c.counters()) >= 10
        c.sock.close()
        time.sleep(0.1)  # the daemon frees the slot when it sees the close
        try:
            answered += request(meta, "status", TOKEN).get("counters") is not None
        except (OSError, ValueError):
            pass
    # A silent peer's connection is closed by the daemon after auth_seconds.
    silent = socket.create_connection(("127.0.0.1", port), timeout=5)
    t0 = time.time()
    silent.settimeout(5)
    try:
        closed_after = time.time() - t0 if silent.recv(1) == b"" else None
    except OSError:
        closed_after = time.time() - t0
    flooding.set()
    status = request(meta, "metadata", TOKEN)
    resident_frames = resident.counters()
    stop(d)
    check(got_in == 20, f"with 200 peers flooding both ports a real client gets in every time ({got_in} of 20)")
    check(answered == 20, f"... and every metadata request with the token is answered ({answered} of 20)")
    check(len(resident_frames) > 1000 and resident_frames == list(range(resident_frames[0], resident_frames[0] + len(resident_frames))),
          f"the client that stayed lost nothing ({len(resident_frames)} frames)")
    check(closed_after is not None and 1.8 <= closed_after <= 3.5,
          f"a silent peer is closed after auth_seconds, 2 s by default ({closed_after} s)")
    conn = status.get("connections", {})
    check(conn.get("data", {}).get("timed_out", 0) > 50 and conn.get("metadata", {}).get("timed_out", 0) > 50
          and conn["data"]["waiting"] <= 128,
          f"status counts the connections closed for no token in time ({conn})")


# --- 5. configurations ---------------------------------------------------------------
def section_5():
    sim = subprocess.run([DNFKIT, "sim", "-o", "sim1k.tsv", "--seconds", "10", "--fs", "1000"], capture_output=True)
    subprocess.run([DNFKIT, "clean", "sim1k.tsv", "-o", "sim1k.edf", "--fs", "1000", "-q"], capture_output=True)
    open("sim.tsv", "w").write("".join(f"{k}\t0.0\t0.0\n" for k in range(500)))


    def refused(name, body, *expected, start_it=False):
        """dnfkitd --check (or a start) refuses the file, naming all of `expected`."""
        with open(name, "w") as f:
            f.write(body)
        cmd = [DNFKITD, "--config", name] + ([] if start_it else ["--check"])
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
        message = out.stderr.strip()
        ok = out.returncode != 0 and all(e in message for e in expected)
        return ok, message


    chan = '[[channel]]\nlabel = "Cz"\nsignal = "1"\nreference = "2"\n'
    replay = f'[source]\ntype = "replay"\nfile = "sim.tsv"\nfs = 250\n'
    for key, value in (("rate", "500"), ("gain", "[1, 1]"), ("device", '"/dev/ttyS0"')):
        ok, msg = refused("k.toml", replay + f"{key} = {value}\n" + chan, "k.toml:5: source." + key, 'a key of the "attys" source')
        check(ok, f"replay with the Attys key {key}: {msg}")
    ok, msg = refused("dir.toml", replay + chan + '[record]\nfile = "adir.bdf"\n', "dir.toml:10: record.file", "is a directory") \
        if os.mkdir("adir.bdf") is None else (False, "")
    check(ok, f"a record file that is a directory: {msg}")
    ok, msg = refused("ro.toml", replay + chan + '[record]\nfile = "/proc/rec.bdf"\n', "ro.toml:10: record.file",
                      "cannot create files in /proc")
    check(ok, f"a record folder where no file can be created: {msg}")
    ok, msg = refused("fs.toml", '[source]\ntype = "replay"\nfile = "sim1k.edf"\nfs = 250\n' + chan,
                      "fs.toml:4: source.fs", "250 Hz", "1000 Hz")
    check(ok, f"an fs that contradicts the file: {msg}")
    ok, msg = refused("ch.toml", replay + chan.replace('signal = "1"', 'signal = "ch9"'), "ch.toml:7: channel[0].signal",
                      "no source channel 'ch9'")
    check(ok, f"an unknown source channel: {msg}")
    ok, msg = refused("tr.toml", replay + chan + '[stream]\ntrigger = "din"\n', "tr.toml:10: stream.trigger",
                      "no source channel 'din'")
    check(ok, f"an unknown trigger channel: {msg}")
    ok, msg = refused("rate.toml", '[source]\ntype = "attys"\ndevice = "/dev/null"\nrate = "fast"\n' + chan,
                      "rate.toml:4: source.rate", "expected a number")
    check(ok and msg.count("rate.toml") == 1, f"a mistyped rate, its place named once: {msg}")
    port, meta = free_ports(2)
    taken = socket.socket()
    taken.bind(("127.0.0.1", meta))
    taken.listen()
    ok, msg = refused("port.toml", replay.replace("fs = 250", "fs = 250\nreal_time = false\nloop = true") + chan
                      + f"[stream]\nport = {port}\nmetadata_port = {meta}\n", "port.toml:13: stream.metadata_port",
                      f"cannot listen on 127.0.0.1:{meta}", start_it=True)
    check(ok and f":{port}" not in msg, f"a taken port, and which: {msg}")
    taken.close()
    missing = f'[source]\ntype = "attys"\ndevice = "/nonexistent/rfcomm9"\n' + chan
    t0 = time.time()
    ok, msg = refused("dev.toml", missing, "dev.toml:3: source.device", "/nonexistent/rfcomm9 does not exist", start_it=True)
    check(ok and time.time() - t0 < 10, f"a missing device path is refused at start: {msg}")
    out = subprocess.run([DNFKITD, "--config", "dev.toml", "--check"], capture_output=True, text=True)
    check(out.returncode == 0 and "warning: dev.toml:3: source.device" in out.stderr,
          f"... and --check warns of it: {out.stderr.strip()}")
    with open("edf.toml", "w") as f:
        f.write('[source]\ntype = "replay"\nfile = "sim1k.edf"\n' + chan + "[prefilter]\nreference_highpass = 200\n")
    out = subprocess.run([DNFKITD, "--config", "edf.toml", "--check"], capture_output=True, text=True)
    check(sim.returncode == 0 and out.returncode == 0,
          f"a 1000 Hz EDF with reference_highpass = 200 is checked at its own rate: {out.stdout.strip()} {out.stderr.strip()}")
    # dnfkit clean's TSV: the time column gives 1000 Hz, as for dnfkit psd.
    cleaned = subprocess.run([DNFKIT, "clean", "sim1k.tsv", "-o", "sim1k-clean.tsv", "--fs", "1000", "-q"], capture_output=True)
    tsv = '[source]\ntype = "replay"\nfile = "sim1k-clean.tsv"\nreal_time = false\n' \
          + chan.replace('"1"', '"inner"').replace('"2"', '"outer"')
    with open("tsv.toml", "w") as f:
        f.write(tsv + "[prefilter]\nreference_highpass = 200\n")
    out = subprocess.run([DNFKITD, "--config", "tsv.toml", "--check"], capture_output=True, text=True)
    check(cleaned.returncode == 0 and out.returncode == 0 and "configuration OK" in out.stdout,
          f"a replay of dnfkit clean's 1000 Hz TSV without fs passes --check at its rate: {out.stdout.strip()} {out.stderr.strip()}")
    ok, msg = refused("tsv-high.toml", tsv + "[prefilter]\nreference_highpass = 600\n", "tsv-high.toml:5: channel[0]",
                      "at the source's 1000 Hz")
    check(ok, f"... and is refused where a setting does not fit that rate: {msg}")
    port, meta = free_ports(2)
    with open("tsv-run.toml", "w") as f:
        f.write(tsv + f"[stream]\nport = {port}\nmetadata_port = {meta}\n")
    out = subprocess.run([DNFKITD, "--config", "tsv-run.toml"], capture_output=True, text=True, timeout=60)
    check(out.returncode == 0 and " at 1000 Hz;" in out.stdout and "the source ended" in out.stderr,
          f"... and it runs: {out.stdout.strip()} {out.stderr.strip()[-300:]}")


for section, title in ((section_1, "1. a full disk"), (section_2, "2. restarts never overwrite"), (section_3, "3. no valid sample, no recording"), (section_4, "4. the authentication deadline"), (section_5, "5. configurations")):
    # Each part on its own: a daemon that crashes in one does not hide the others.
    try:
        section()
    except Exception as e:  # noqa: BLE001
        check(False, f"{title}: {type(e).__name__}: {e}")
check.finish()
