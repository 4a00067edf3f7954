"""dnfkitd soak and chaos run (issue 12), on loopback and ptys only.

usage: soak.py DNFKITD DNFKIT ATTYS_EMULATOR [--minutes M] [--kills K] [--seed S]

The run is a sequence of rounds. Each round starts an emulator with random
faults (line drops, truncated lines, garbage, LF-only lines -- some rounds in
bursts of them -- and at random a stall and a disconnect) and a daemon that
records to a file of its own, with two fast clients that read every frame and
random clients that connect, read, stall and leave (at most four at once).
K rounds end with kill -9 at a random instant, the rest with SIGTERM. Device
time is real time (the Attys emulator plays at the device's pace).

Pass, in every round:
- the daemon's resident memory and open file descriptors stay flat (after a
  5 s start-up: RSS within 4 MiB of its level then, descriptors besides the
  random readers' within 5: the link's pty and I/O context come and go with
  reconnections, and a metadata request holds one);
- the gaps the recording notes as "samples lost on the link" add up to the
  lines the emulator dropped, truncated, garbled or ended with LF only
  (within 1 % and 3 lines, for lines hit by two faults at once; after a
  kill -9 at most those; with a stall or a disconnect at most those, and
  with the outage's gaps -- "the link was silent", a watchdog's or a
  reconnection's -- at least those);
- both fast clients get every frame: their counters skip only the instants
  of the recorded gaps that restarted the chains;
- the recording opens in MNE and through EDFlib (`dnfkit clean`), holding at
  least every instant up to one second before the last status seen.
Prints one line per round and a summary; exit 1 on any failure.
"""
import argparse
import json
import os
import random
import re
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
from checks import Checks  # noqa: E402
from loopback import connect, free_ports  # noqa: E402

FS = 250
parser = argparse.ArgumentParser()
parser.add_argument("dnfkitd")
parser.add_argument("dnfkit")
parser.add_argument("emulator")
parser.add_argument("--minutes", type=float, default=30.0)
parser.add_argument("--kills", type=int, default=20)
parser.add_argument("--seed", type=int, default=1)
args = parser.parse_args()
args.dnfkitd, args.dnfkit, args.emulator = (os.path.abspath(p) for p in (args.dnfkitd, args.dnfkit, args.emulator))
rng = random.Random(args.seed)
check = Checks()
work = tempfile.mkdtemp(prefix="dnfkitd-soak-")
os.chdir(work)


def rss_and_fds(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            rss = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))
        return rss, len(os.listdir(f"/proc/{pid}/fd"))
    except (OSError, AttributeError):
        return None


class Reader(threading.Thread):
    """A client: reads for `seconds` (all of it when fast), stalling at random when not."""

    def __init__(self, port, seconds, fast):
        super().__init__(daemon=True)
        self.port, self.seconds, self.fast = port, seconds, fast
        self.buf = bytearray()

    def run(self):
        try:
            s = connect(self.port)
            s.settimeout(0.2)
            end = time.time() + self.seconds
            while time.time() < end:
                if not self.fast and rng.random() < 0.02:
                    time.sleep(rng.uniform(0.5, 4.0))  # a stall: the queue fills
                try:
                    data = s.recv(1 << 16)
                    if not data:
                        break
                    self.buf += data
                except socket.timeout:
                    pass
                except OSError:
                    break
            s.close()
        except OSError:
            pass

    def counters(self):
        if len(self.buf) < 32:
            return []
        n = struct.unpack("<I", self.buf[12:16])[0]
        size = 8 + 8 * n
        body = self.buf[32:]
        return [struct.unpack_from("<Q", body, i * size)[0] for i in range(len(body) // size)]


def status(meta):
    try:
        m = connect(meta, timeout=2)
        m.sendall(b'{"request": "metadata"}\n')
        line = m.makefile().readline()
        m.close()
        return json.loads(line)
    except (OSError, ValueError):
        return None


def recording_gaps(path):
    import mne
    mne.set_log_level("ERROR")
    raw = mne.io.read_raw_bdf(path)
    notes = []
    for a in raw.annotations:
        words = a["description"].split()
        if words[0] == "gap":
            notes.append((round(a["onset"] * FS), int(words[1]), a["description"]))
    return raw.n_times, notes


round_seconds = 15.0 if args.minutes <= 2 else 90.0
rounds = max(args.kills + 1, int(args.minutes * 60 / round_seconds))
kill_rounds = set(rng.sample(range(rounds), min(args.kills, rounds)))
totals = {"frames": 0, "lost": 0, "kills": 0}
started = time.time()
for k in range(rounds):
    link = os.path.join(work, f"attys{k}")
    faults = ["--drop", f"{rng.uniform(0, 0.02):.4f}", "--truncate", f"{rng.uniform(0, 0.005):.4f}",
              "--garbage", f"{rng.uniform(0, 0.005):.4f}",
              "--lf-only", f"{rng.choice([0.0, 0.002, 0.3]):.4f}"]  # 0.3: bursts of bad lines
    if rng.random() < 0.5:
        faults += ["--stall-at", f"{rng.uniform(3, round_seconds - 6):.1f}", "--stall-seconds",
                   f"{rng.uniform(0.3, 4):.1f}"]
    if rng.random() < 0.3:
        faults += ["--disconnect-at", f"{rng.uniform(3, round_seconds - 4):.1f}"]
    emu = subprocess.Popen([args.emulator, "--link", link, "--seconds", "60", "--seed", str(k)] + faults,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(0.3)
    port, meta = free_ports(2)
    rec = f"rec{k}.bdf"
    with open(f"d{k}.toml", "w") as f:
        f.write(f'[source]\ntype = "attys"\ndevice = "{link}"\nrate = {FS}\n'
                f'[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\nqueue_seconds = 4.0\n'
                f'[record]\nfile = "{rec}"\n')
    daemon = subprocess.Popen([args.dnfkitd, "--config", f"d{k}.toml"], stdout=open(f"d{k}.log", "w"),
                              stderr=subprocess.STDOUT)
    killed = k in kill_rounds
    length = rng.uniform(round_seconds * 0.5, round_seconds) if killed else round_seconds
    fast = [Reader(port, length + 5, True) for _ in range(2)]
    for r in fast:
        r.start()
    others, samples, last, fd_dump = [], [], None, None
    t0 = time.time()
    while time.time() - t0 < length:
        if len([r for r in others if r.is_alive()]) < 4 and rng.random() < 0.05:
            r = Reader(port, rng.uniform(0.5, 6), False)
            r.start()
            others.append(r)
        use = rss_and_fds(daemon.pid)
        if use and time.time() - t0 > 5:
            # Each connected reader holds a descriptor: count them apart.
            samples.append((use[0], use[1] - len([r for r in others if r.is_alive()])))
            if samples[-1][1] > samples[0][1] + 2 and not fd_dump:
                fd_dump = sorted(os.readlink(f"/proc/{daemon.pid}/fd/{d}") for d in os.listdir(f"/proc/{daemon.pid}/fd"))
        last = status(meta) or last
        time.sleep(0.5)
    if killed:
        daemon.kill()
        totals["kills"] += 1
        daemon.wait(timeout=15)
    # The emulator stops first on SIGTERM rounds, so that the daemon has seen
    # every line it spoiled (the silence after it is an outage, not a loss
    # on the link).
    emu.send_signal(signal.SIGTERM)
    summary = emu.communicate(timeout=15)[0]
    if not killed:
        time.sleep(0.5)
        daemon.send_signal(signal.SIGTERM)
        daemon.wait(timeout=15)
    for r in fast + others:
        r.join(timeout=10)
    how = "kill -9" if killed else "SIGTERM"
    m = re.search(r"(\d+) lines, (\d+) dropped, (\d+) truncated, (\d+) LF only, (\d+) garbage", summary)
    bad_lines = sum(int(x) for x in m.groups()[1:]) if m else -1
    rss = [s[0] for s in samples]
    fds = [s[1] for s in samples]
    # The link's pty and its I/O context (4 descriptors) come and go with
    # reconnections, a metadata request holds one: a leak grows past that.
    flat = bool(samples) and max(rss) - rss[0] <= 4096 and max(fds) - min(fds) <= 5
    check(flat, f"round {k} ({how}): memory and descriptors flat (RSS {rss[0] if rss else 0}-{max(rss, default=0)} kB, "
                f"descriptors besides the random readers' {fds[0] if fds else 0}-{max(fds, default=0)}"
                f"{'; at the most: ' + str(fd_dump) if fd_dump else ''})")
    opened = os.path.exists(rec)
    check(opened, f"round {k}: the recording exists")
    if not opened or last is None:
        continue
    rows, notes = recording_gaps(rec)
    link_lost = sum(n for _, n, what in notes if "lost on the link" in what)
    # After a kill -9 the emulator went on spoiling lines nobody read, and the
    # recording lost its last second: the count can only be lower. Lines it
    # spoiled during a stall or a disconnect fall into that outage's gap.
    outage = sum(n for _, n, what in notes if "lost on the link" not in what)
    if killed:
        agrees = link_lost <= bad_lines + 3
    elif outage:
        agrees = link_lost <= bad_lines + 3 and link_lost + outage >= bad_lines - 3
    else:
        agrees = abs(link_lost - bad_lines) <= 0.01 * bad_lines + 3
    check(agrees, f"round {k}: lost on the link {link_lost} samples, the emulator spoiled {bad_lines} lines")
    # A kill -9 loses the last second of the recording, its notes with it:
    # the last status's gap list fills in what the file no longer says.
    noted = {first for first, _, _ in notes}
    notes += [(g["first"], g["count"], "status: " + ("restarted" if g["count"] > FS / 2 else "bridged"))
              for g in last["counters"]["gaps"] if g["first"] not in noted]
    restarted = {}
    for first, n, what in sorted(notes):
        if what.endswith("restarted"):
            run = next((f for f, c in restarted.items() if f + c == first), None)
            if run is None:
                restarted[first] = n
            else:
                restarted[run] += n
    complete, unexplained = True, {}
    for r in fast:
        cs = r.counters()
        jumps = {a + 1: b - a - 1 for a, b in zip(cs, cs[1:]) if b != a + 1}
        unexplained.update({f: n for f, n in jumps.items() if restarted.get(f) != n})
        complete &= bool(cs) and not unexplained
        totals["frames"] += len(cs)
    check(complete, f"round {k}: both fast clients got every frame but the restarted gaps' ({len(restarted)} runs; "
                    f"unexplained jumps {unexplained}, restarted {restarted})")
    seen = last["counters"]["last_sample"]
    clean = subprocess.run([args.dnfkit, "clean", rec, "-o", f"c{k}.tsv", "--config", f"d{k}.toml",
                            "--signal-column", "1", "--reference-column", "2", "-q"], capture_output=True, text=True)
    check(clean.returncode == 0 and rows >= seen + 1 - FS,
          f"round {k}: opens in MNE and EDFlib with {rows} rows, status had seen {seen + 1} ({clean.stderr.strip()})")
    totals["lost"] += last["counters"]["samples_lost"]
    print(f"round {k}: {how} after {length:.1f} s, faults {' '.join(faults)}", flush=True)
print(f"soak: {rounds} rounds, {time.time() - started:.0f} s of device time, {totals['kills']} kill -9, "
      f"{totals['frames']} frames read by the fast clients, {totals['lost']} samples lost and counted")
shutil.rmtree(work, ignore_errors=True)
check.finish()
