#!/usr/bin/env python3
"""dnfkit's LSL outlet and inlet against the real liblsl (issue 25).

    interop.py build --vendor DIR --cache DIR --partner-source DIR
    interop.py run SCENARIO --vendor DIR --cache DIR --partner-source DIR --peer PATH

`build` builds liblsl from DIR/liblsl-1.16.2.tar.gz (../shared/vendor/README.md's
recipe) into the cache once (CACHE/install, stamped with the tarball's
SHA-256), then the partner programs (tests/lsl/partner/) against it. `run`
does the same if needed, then runs one scenario between dnfkit's peer
(tests/lsl/peer.cpp) and liblsl's partner, in a network namespace of its own
with only `lo` when it can make one (root and unshare), else on the host's
loopback; LSLAPICFG points both at a loopback configuration. Without the
tarball it prints why and exits 77 (ctest: skipped).

Scenarios: outlet_to_liblsl, outlet_float32, liblsl_to_inlet, inlet_recovers,
liblsl_recovers, slow_inlet, list_streams (with --tool, `dnfkit lsl list` too),
markers_one_process, lan_multicast and loopback_only (in a network namespace only);
daemon_outlet (with --daemon and --tool: dnfkitd's [lsl] outlets read by liblsl beside a TCP client),
daemon_inlet (with --daemon and --tool: a liblsl outlet feeds dnfkitd's [source] type = "lsl"),
daemon_gaps (with --daemon and --emulator: dnfkitd on a lossy Attys link, its outlets read by liblsl),
daemon_restart (with --daemon and --tool: dnfkitd killed and started again, a liblsl inlet recovers it),
daemon_inlet_recovers (with --daemon and --tool: the amplifier's liblsl outlet killed and started again).
"""

import argparse
import fcntl
import json
import hashlib
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tarfile
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from loopback import connect, free_ports  # noqa: E402

TARBALL = "liblsl-1.16.2.tar.gz"
SKIP = 77

LOOPBACK_CFG = """; dnfkit's interoperability tests: this machine's loopback only
[ports]
IPv6 = disable
[multicast]
ResolveScope = machine
AddressesOverride = {127.0.0.1}
Interfaces = {127.0.0.1}
; liblsl reads KnownPeers from [lab] (api_config.cpp), not [multicast]
[lab]
KnownPeers = {127.0.0.1}
[log]
level = -2
"""


def log(*parts):
    print("interop:", *parts, flush=True)


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def run_step(cmd):
    """Runs a build step quietly; its output when it fails."""
    log("$", " ".join(cmd))
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
    if done.returncode != 0:
        print(done.stdout[-20000:])
        raise RuntimeError(f"failed ({done.returncode}): {' '.join(cmd)}")


def ensure_built(vendor, cache, partner_source):
    """liblsl and the partner, built once per tarball; returns the partner's path."""
    tarball = os.path.join(vendor, TARBALL)
    os.makedirs(cache, exist_ok=True)
    with open(os.path.join(cache, "lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one build at a time (ctest -j)
        stamp = os.path.join(cache, "stamp")
        digest = sha256(tarball)
        install = os.path.join(cache, "install")
        if not (os.path.exists(stamp) and open(stamp).read().strip() == digest
                and os.path.exists(os.path.join(install, "lib", "cmake", "LSL", "LSLConfig.cmake"))):
            log("building liblsl from", tarball, "into", cache, "(about 2 minutes, once)")
            for d in ("src", "build", "install", "partner-build"):
                shutil.rmtree(os.path.join(cache, d), ignore_errors=True)
            if os.path.exists(stamp):
                os.remove(stamp)
            with tarfile.open(tarball) as t:
                t.extractall(os.path.join(cache, "src"))
            source = os.path.join(cache, "src", "liblsl-1.16.2")
            run_step(["cmake", "-S", source, "-B", os.path.join(cache, "build"), "-G", "Ninja",
                      "-DCMAKE_BUILD_TYPE=Release", "-DLSL_BUNDLED_BOOST=ON", "-DLSL_BUNDLED_PUGIXML=ON",
                      "-DLSL_BUILD_EXAMPLES=OFF", "-DLSL_UNITTESTS=OFF", "-DCMAKE_INSTALL_PREFIX=" + install])
            run_step(["cmake", "--build", os.path.join(cache, "build")])
            run_step(["cmake", "--install", os.path.join(cache, "build")])
            with open(stamp, "w") as f:
                f.write(digest + "\n")
        partner_build = os.path.join(cache, "partner-build")
        if not os.path.exists(os.path.join(partner_build, "CMakeCache.txt")):
            run_step(["cmake", "-S", partner_source, "-B", partner_build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                      "-DCMAKE_PREFIX_PATH=" + install])
        run_step(["cmake", "--build", partner_build])
        return os.path.join(partner_build, "partner")


class Process:
    """A peer or partner: its output collected line by line."""

    def __init__(self, name, cmd, env):
        self.name = name
        self.lines = []
        self.eof = False
        self.cond = threading.Condition()
        log("start", name + ":", " ".join(cmd))
        self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     errors="replace")
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            with self.cond:
                self.lines.append(line.rstrip("\n"))
                self.cond.notify_all()
        with self.cond:
            self.eof = True
            self.cond.notify_all()

    def wait_line(self, prefix, timeout):
        """The first line starting with `prefix`; an AssertionError at a 'fail' line, at the
        end of the output or after `timeout` s."""
        end = time.monotonic() + timeout
        with self.cond:
            while True:
                for line in self.lines:
                    if line.startswith(prefix):
                        return line
                    if line.startswith("fail"):
                        raise AssertionError(f"{self.name}: {line}")
                if self.eof:
                    raise AssertionError(f"{self.name}: ended without a '{prefix}' line")
                left = end - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"{self.name}: no '{prefix}' line within {timeout} s")
                self.cond.wait(min(left, 0.2))

    def finish(self, timeout):
        """Waits for the exit; the 'ok' line, or an AssertionError with the 'fail' line."""
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"{self.name}: still running after {timeout} s")
        with self.cond:
            while not self.eof:
                self.cond.wait(0.2)
            lines = list(self.lines)
        ok = [l for l in lines if l.startswith("ok")]
        if code != 0 or not ok:
            failure = [l for l in lines if l.startswith("fail")]
            raise AssertionError(f"{self.name}: exit {code}: {failure[-1] if failure else '(no ok line)'}")
        return ok[-1]

    def kill(self, sig=signal.SIGKILL):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            if sig == signal.SIGKILL:
                self.proc.wait()

    def dump(self):
        with self.cond:
            for line in self.lines:
                print(f"  {self.name}| {line}")


def fields(line):
    return dict(part.split("=", 1) for part in line.split()[1:] if "=" in part)


# Scenarios ------------------------------------------------------------------------


def outlet_to_liblsl(peer, partner, env, processes, fmt="double64", channels=8, rate=1000, samples=3000):
    """A liblsl inlet resolves dnfkit's outlet by name, another by type, at once; both read it
    bit for bit with its timestamps, the labels, units and DNF settings from the fullinfo, and
    a time_correction() near 0 (one host)."""
    name = f"dnfkit-{fmt}"
    out = Process("dnfkit-outlet", [peer, "outlet", "--name", name, "--type", "EEG", "--channels", str(channels),
                                    "--rate", str(rate), "--format", fmt, "--source-id", name + "-src",
                                    "--samples", str(samples), "--wait-inlets", "2", "--t0", "5000"], env)
    processes.append(out)
    out.wait_line("ready", 10)
    common = ["--samples", str(samples), "--channels", str(channels), "--rate", str(rate), "--format", fmt, "--t0", "5000"]
    by_name = Process("liblsl-inlet-by-name", [partner, "inlet", "--by", "name", "--value", name] + common, env)
    by_type = Process("liblsl-inlet-by-type", [partner, "inlet", "--by", "type", "--value", "EEG", "--name", name] + common, env)
    processes += [by_name, by_type]
    for p in (by_name, by_type):
        p.finish(60)
    result = fields(out.finish(60))
    assert int(result["inlets_connected"]) >= 2, result
    assert int(result["samples_dropped"]) == 0, result
    assert int(result["time_probes"]) >= 12, result  # both inlets' time waves were answered
    log("dnfkit outlet:", result)


def liblsl_to_inlet(peer, partner, env, processes):
    """A liblsl outlet feeds lsl::LslInletSource: samples exact (microvolts in volts), the
    timestamps exact when pushed one by one and deduced within 1e-9 s in chunks."""
    out = Process("liblsl-outlet", [partner, "outlet", "--name", "liblsl-b", "--source-id", "liblsl-b-src", "--channels", "6",
                                    "--rate", "500", "--samples", "2500", "--t0", "7000", "--chunk", "10"], env)
    processes.append(out)
    out.wait_line("ready", 10)
    inlet = Process("dnfkit-inlet", [peer, "inlet", "--query", "name='liblsl-b'", "--samples", "2500", "--rate", "500",
                                     "--channels", "6", "--t0", "7000", "--chunk", "10"], env)
    processes.append(inlet)
    log("dnfkit inlet:", inlet.finish(60))
    partner_outlet_finish(out, 30)


def partner_outlet_finish(out, timeout):
    """A liblsl partner outlet's end: its 'ok' line; or, once it said it pushed every sample
    (and dnfkit's side checked them all), a crash by a signal is liblsl 1.16's own, logged and
    not failed: it segfaults now and then while an inlet disconnects or the outlet is torn down
    (sccn/liblsl#220 and #259; seen once in this project's clean-clone runs)."""
    try:
        return out.finish(timeout)
    except AssertionError:
        code = out.proc.poll()
        with out.cond:
            pushed = any(l.startswith("info pushed") for l in out.lines)
        if code is None or code >= 0 or not pushed:
            raise
        log(f"{out.name}: liblsl crashed (signal {-code}) after pushing every sample; dnfkit's inlet had them all")
        return None


def inlet_recovers(peer, partner, env, processes):
    """A liblsl outlet killed (-9) and started again with the same source_id: the inlet
    reports one gap, then receives the new outlet's samples from its first."""
    cmd = [partner, "outlet", "--name", "liblsl-c", "--source-id", "liblsl-c-src", "--channels", "4", "--rate", "250",
           "--samples", "0"]
    first = Process("liblsl-outlet-1", cmd + ["--run", "0"], env)
    processes.append(first)
    first.wait_line("ready", 10)
    inlet = Process("dnfkit-inlet", [peer, "inlet", "--query", "name='liblsl-c'", "--samples", "1000", "--rate", "250",
                                     "--channels", "4", "--gaps", "1", "--timeout", "60"], env)
    processes.append(inlet)
    inlet.wait_line("ready", 30)
    time.sleep(2.0)
    first.kill()
    time.sleep(1.0)
    second = Process("liblsl-outlet-2", cmd + ["--run", "1"], env)
    processes.append(second)
    result = inlet.finish(60)
    gap = inlet.wait_line("gap", 1)
    count = int(fields(gap)["count"])
    # About 1 s of outage plus the restart, at 250 Hz (bounds: an outage, not the whole run).
    assert 100 <= count <= 2500, gap
    log("dnfkit inlet:", result, "|", gap)
    second.kill()


def liblsl_recovers(peer, partner, env, processes):
    """dnfkit's outlet killed (-9) and started again with the same source_id: a liblsl inlet
    recovers by itself (a new uid, found by source_id) and reads the new run exactly."""
    cmd = [peer, "outlet", "--name", "dnfkit-c", "--source-id", "dnfkit-c-src", "--channels", "4", "--rate", "250",
           "--samples", "0", "--wait-inlets", "1"]
    first = Process("dnfkit-outlet-1", cmd + ["--run", "0"], env)
    processes.append(first)
    first.wait_line("ready", 10)
    inlet = Process("liblsl-inlet", [partner, "inlet", "--by", "name", "--value", "dnfkit-c", "--channels", "4",
                                     "--rate", "250", "--runs", "2", "--samples", "250"], env)
    processes.append(inlet)
    inlet.wait_line("ready", 30)
    time.sleep(2.0)
    first.kill()
    time.sleep(1.0)
    second = Process("dnfkit-outlet-2", cmd + ["--run", "1"], env)
    processes.append(second)
    inlet.finish(60)
    log("liblsl inlet:", inlet.wait_line("info run 0 ended", 1))
    second.kill()


def slow_inlet(peer, partner, env, processes):
    """A stopped liblsl inlet (SIGSTOP) and a raw client that never reads: the outlet's pushes
    go on at 1 kHz, a live liblsl inlet gets every sample exactly, and both stalled ones are
    closed once their writes make no progress for a second."""
    out = Process("dnfkit-outlet", [peer, "outlet", "--name", "dnfkit-d", "--channels", "64", "--rate", "1000",
                                    "--samples", "6000", "--wait-inlets", "3", "--t0", "9000", "--stuck", "1",
                                    "--source-id", "dnfkit-d-src"], env)
    processes.append(out)
    ready = fields(out.wait_line("ready", 10))
    stalled = Process("liblsl-stalled", [partner, "stall", "--by", "name", "--value", "dnfkit-d"], env)
    processes.append(stalled)
    stalled.wait_line("ready", 30)
    stalled.kill(signal.SIGSTOP)
    raw = socket.create_connection(("127.0.0.1", int(ready["data_port"])))
    raw.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    raw.sendall(("LSL:streamfeed/110 " + ready["uid"] + "\r\nNative-Byte-Order: 1234\r\nValue-Size: 8\r\n"
                 "Max-Buffer-Length: 1000\r\n\r\n").encode())
    live = Process("liblsl-inlet", [partner, "inlet", "--by", "name", "--value", "dnfkit-d", "--samples", "6000",
                                    "--channels", "64", "--rate", "1000", "--t0", "9000"], env)
    processes.append(live)
    live.finish(60)
    result = fields(out.finish(60))
    log("dnfkit outlet:", result)
    assert int(result["inlets_disconnected"]) >= 2, result
    assert int(result["pushed"]) == 6000, result
    raw.close()
    stalled.kill(signal.SIGCONT)
    stalled.kill()


def idle_feeds(peer, partner, env, processes):
    """200 feed requests that never read (a small receive buffer) and 40 that ask for a zero
    buffer, all open on dnfkit's outlet at 1 kHz: a liblsl inlet started after them gets its
    samples every time, none later than a second after its push (three inlets in turn)."""
    out = Process("dnfkit-outlet", [peer, "outlet", "--name", "dnfkit-idle", "--channels", "8", "--rate", "1000",
                                    "--samples", "0", "--wait-inlets", "0", "--stuck", "1"], env)
    processes.append(out)
    ready = fields(out.wait_line("ready", 10))
    idle = []
    for k in range(240):
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connecting: the window stays small
        s.connect(("127.0.0.1", int(ready["data_port"])))
        buffer = 0 if k >= 200 else 1000
        s.sendall(("LSL:streamfeed/110 " + ready["uid"] + "\r\nNative-Byte-Order: 1234\r\nValue-Size: 8\r\n"
                   f"Max-Buffer-Length: {buffer}\r\n\r\n").encode())
        idle.append(s)
    # The never-reading ones are feeds indeed: each was answered 200 (11 bytes read, no more).
    for s in idle[:200]:
        s.settimeout(10)
        head = b""
        while len(head) < 11:
            part = s.recv(11 - len(head))
            assert part, "an idle feed was closed before its answer"
            head += part
        assert head == b"LSL/110 200", head
    for attempt in range(3):
        inlet = Process(f"liblsl-inlet-{attempt}", [partner, "latency", "--by", "name", "--value", "dnfkit-idle",
                                                    "--samples", "2000"], env)
        processes.append(inlet)
        result = fields(inlet.finish(60))
        log(f"liblsl inlet {attempt} beside {len(idle)} idle feeds:", result)
        assert float(result["max_ms"]) < 1000, result
    for s in idle:
        s.close()
    out.kill()


def list_streams(peer, partner, env, processes, tool=None):
    """Two dnfkit outlets and a liblsl outlet on one host: liblsl's resolve_streams finds both
    dnfkit outlets (one answers on 16571, the other through KnownPeers), and `dnfkit lsl list`
    finds all three."""
    for name in ("dnfkit-list-1", "dnfkit-list-2"):
        p = Process(name, [peer, "outlet", "--name", name, "--channels", "3", "--rate", "100", "--samples", "0",
                           "--wait-inlets", "0", "--source-id", name + "-src"], env)
        processes.append(p)
        p.wait_line("ready", 10)
    amp = Process("liblsl-outlet", [partner, "outlet", "--name", "liblsl-list", "--source-id", "amp-1", "--channels", "5",
                                    "--rate", "250", "--samples", "0"], env)
    processes.append(amp)
    amp.wait_line("ready", 10)
    lister = Process("liblsl-list", [partner, "list", "--wait", "2"], env)
    processes.append(lister)
    lister.finish(30)
    with lister.cond:
        found = {fields(l)["name"] for l in lister.lines if l.startswith("stream")}
    assert {"dnfkit-list-1", "dnfkit-list-2", "liblsl-list"} <= found, found
    if tool:
        import json
        listed = subprocess.run([tool, "lsl", "list", "--json"], env=env, capture_output=True, text=True, timeout=30)
        assert listed.returncode == 0, listed.stderr
        streams = {s["name"]: s for s in json.loads(listed.stdout)}
        assert {"dnfkit-list-1", "dnfkit-list-2", "liblsl-list"} <= set(streams), listed.stdout
        assert streams["liblsl-list"]["channel_count"] == 5 and streams["liblsl-list"]["source_id"] == "amp-1", listed.stdout
        table = subprocess.run([tool, "lsl", "list"], env=env, capture_output=True, text=True, timeout=30).stdout
        log("dnfkit lsl list:\n" + table)
        assert "liblsl-list" in table and "3 streams" in table, table


def markers_one_process(peer, partner, env, processes, tool=None):
    """dnfkitd's two outlets in one process (data and Markers) with a configuration without
    KnownPeers: liblsl's resolver, whose unicast query reaches one of the two sockets on the
    discovery port, still finds both; a liblsl inlet reads the markers (strings, irregular
    rate) with their timestamps while another reads the data."""
    if os.environ.get("DNFKIT_LSL_NETNS") != "1":
        raise Skip("markers_one_process needs a network namespace of its own: on a shared loopback the newest socket "
                   "on the discovery port may be another program's")
    env = dict(env, LSLAPICFG=env["LSLAPICFG"] + ".no-peers")
    with open(env["LSLAPICFG"], "w") as f:
        f.write(LOOPBACK_CFG.replace("KnownPeers = {127.0.0.1}", ""))
    out = Process("dnfkit-outlets", [peer, "outlet", "--name", "dnfkit-m", "--channels", "4", "--rate", "250", "--samples",
                                     "1000", "--markers", "1", "--wait-inlets", "1", "--t0", "3000",
                                     "--source-id", "dnfkit-m-src"], env)
    processes.append(out)
    out.wait_line("ready", 10)
    lister = Process("liblsl-list", [partner, "list", "--wait", "1.5"], env)
    processes.append(lister)
    lister.finish(30)
    with lister.cond:
        found = {fields(l)["name"] for l in lister.lines if l.startswith("stream")}
    assert {"dnfkit-m", "dnfkit-m-markers"} <= found, found
    markers = Process("liblsl-markers", [partner, "markers", "--by", "name", "--value", "dnfkit-m-markers", "--count", "10",
                                         "--rate", "250", "--t0", "3000"], env)
    data = Process("liblsl-inlet", [partner, "inlet", "--by", "name", "--value", "dnfkit-m", "--samples", "1000",
                                    "--channels", "4", "--rate", "250", "--t0", "3000"], env)
    processes += [markers, data]
    markers.finish(60)
    data.finish(60)
    log("dnfkit outlets:", out.finish(60))


LAN_CFG = """; multicast only, on lo (in a network namespace of its own)
[ports]
IPv6 = disable
[multicast]
ResolveScope = site
AddressesOverride = {239.255.172.215}
Interfaces = {127.0.0.1}
"""


def lan_multicast(peer, partner, env, processes, tool=None):
    """dnfkit's outlets with loopback_only = false, found by multicast alone (no unicast
    address, no KnownPeers): they join the group and answer liblsl's resolver, two processes
    at once; a liblsl inlet reads one; dnfkit's resolver finds them and a liblsl outlet. Runs
    only in its own network namespace, where lo may carry multicast."""
    if not alone_on_lo():
        raise Skip("lan_multicast needs a network namespace of its own (root, unshare, ip)")
    subprocess.run(["ip", "link", "set", "lo", "multicast", "on"], check=True)
    subprocess.run(["ip", "route", "add", "239.0.0.0/8", "dev", "lo"], check=True)
    env = dict(env, LSLAPICFG=env["LSLAPICFG"] + ".lan")
    with open(env["LSLAPICFG"], "w") as f:
        f.write(LAN_CFG)
    for name in ("dnfkit-lan-1", "dnfkit-lan-2"):
        first = name.endswith("1")  # read by the inlet; the second pushes until killed
        p = Process(name, [peer, "outlet", "--name", name, "--channels", "3", "--rate", "200",
                           "--samples", "600" if first else "0", "--wait-inlets", "1" if first else "0", "--lan", "1", "--t0", "4000",
                           "--source-id", name + "-src", "--pace", "1"], env)
        processes.append(p)
        p.wait_line("ready", 10)
    amp = Process("liblsl-outlet", [partner, "outlet", "--name", "liblsl-lan", "--source-id", "amp-lan", "--channels", "5",
                                    "--rate", "250", "--samples", "0"], env)
    processes.append(amp)
    amp.wait_line("ready", 10)
    lister = Process("liblsl-list", [partner, "list", "--wait", "1.5"], env)
    processes.append(lister)
    lister.finish(30)
    with lister.cond:
        found = {fields(l)["name"] for l in lister.lines if l.startswith("stream")}
    assert {"dnfkit-lan-1", "dnfkit-lan-2", "liblsl-lan"} <= found, found
    if tool:
        import json
        listed = subprocess.run([tool, "lsl", "list", "--json"], env=env, capture_output=True, text=True, timeout=30)
        names = {s["name"] for s in json.loads(listed.stdout)}
        assert {"dnfkit-lan-1", "dnfkit-lan-2", "liblsl-lan"} <= names, listed.stdout
    inlet = Process("liblsl-inlet", [partner, "inlet", "--by", "name", "--value", "dnfkit-lan-1", "--samples", "600",
                                     "--channels", "3", "--rate", "200", "--t0", "4000"], env)
    processes.append(inlet)
    inlet.finish(60)


class TcpReader:
    """A client of dnfkitd's TCP stream (../shared/docs/stream-protocol.md): the 32-byte
    preamble, then frames of a uint64 sample counter and N float64, little endian."""

    def __init__(self, port):
        self.sock = connect(port)
        self.sock.settimeout(0.2)
        self.data = bytearray()
        self.reads = []  # (bytes so far, time.monotonic()) after each read
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        while not self.done.is_set():
            try:
                chunk = self.sock.recv(1 << 16)
            except socket.timeout:
                continue
            if not chunk:
                break
            self.data += chunk
            self.reads.append((len(self.data), time.monotonic()))

    def frames(self):
        """(rate, [(counter, values as 8-byte strings)]) once stopped."""
        self.done.set()
        self.thread.join()
        self.sock.close()
        version, little = struct.unpack(">II", self.data[:8])
        rate, n, chunk = struct.unpack("<III", self.data[8:20])
        assert (version, little, chunk) == (1, 1, 1), (version, little, chunk)
        size = 8 + 8 * n
        body = self.data[32:]
        frames = []
        for i in range(len(body) // size):
            frame = body[i * size:(i + 1) * size]
            frames.append((struct.unpack("<Q", frame[:8])[0], tuple(bytes(frame[8 + 8 * k:16 + 8 * k]) for k in range(n))))
        return rate, frames

    def arrivals(self):
        """{the first two values' 16 bytes: arrival time of the read that completed the frame}
        once stopped (the stream's frames carry no timestamps; tests/benchmarks/lsl_latency.py)."""
        _, frames = self.frames()
        out, r = {}, 0
        size = 8 + 8 * len(frames[0][1]) if frames else 0
        for i, (_, values) in enumerate(frames):
            end = 32 + (i + 1) * size
            while self.reads[r][0] < end:
                r += 1
            out[values[0] + values[1]] = self.reads[r][1]
        return out


def exact(hex_float):
    """The 8 bytes of a double printed with C's %a, as the TCP stream sends them."""
    return struct.pack("<d", float.fromhex(hex_float))


def daemon_outlet(peer, partner, env, processes, tool=None, daemon=None):
    """dnfkitd replaying a simulated file in real time with [lsl] enabled: a liblsl inlet
    resolves the outlet "dnfkit" by name and finds in its fullinfo the TCP stream's channels
    (labels, units, types, the DNF settings), its rate and its stream id as source_id; the
    values it reads equal bit for bit what a TCP client of the same daemon gets for the same
    sample instants; its timestamps rise by 1/fs on average; and a liblsl inlet of
    "dnfkit-markers" gets a marker for each rise of the streamed trigger, stamped as that
    data sample."""
    if not daemon or not tool:
        raise Skip("daemon_outlet needs --daemon (dnfkitd) and --tool (dnfkit)")
    work = os.path.dirname(env["LSLAPICFG"])
    table = simulated_table(tool, work, 20, trigger_every=250)
    port, meta = free_ports(2)
    config = os.path.join(work, "d.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "replay"\nfile = "{table}"\nfs = 250\nreal_time = true\n'
                '[[channel]]\nlabel = "Cz"\nsignal = "inner"\nreference = "outer"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\ntrigger = "trigger"\n'
                f'[lsl]\nenabled = true\nconfig = "{env["LSLAPICFG"]}"\n')
    d = Process("dnfkitd", [daemon, "--config", config], env)
    processes.append(d)
    summary = d.wait_line("dnfkitd ", 10)
    assert 'LSL outlets "dnfkit" and "dnfkit-markers"' in summary, summary
    tcp = TcpReader(port)
    samples = 750  # 3 s
    data = Process("liblsl-record", [partner, "record", "--by", "name", "--value", "dnfkit", "--samples", str(samples)], env)
    markers = Process("liblsl-markers", [partner, "strings", "--by", "name", "--value", "dnfkit-markers", "--count", "3",
                                         "--seconds", "8"], env)
    processes += [data, markers]
    data.finish(40)
    markers.finish(40)
    time.sleep(0.3)  # the TCP client has the last samples too
    m = connect(meta)
    m.sendall(b'{"request": "metadata"}\n')
    metadata = json.loads(m.makefile().readline())
    m.close()
    rate, frames = tcp.frames()
    d.kill(signal.SIGTERM)

    info = fields(data.wait_line("info name=", 1))
    assert info["name"] == "dnfkit" and info["type"] == "EEG" and info["format"] == "double64", info
    assert float(info["rate"]) == 250.0 and rate == 250, (info, rate)
    assert info["source_id"] == metadata["stream_id"] and info["manufacturer"] == "dnfkit", (info, metadata["stream_id"])
    assert int(info["channels"]) == 2, info
    with data.cond:
        channels = [fields(l) for l in data.lines if l.startswith("channel ")]
        lsl = [l.split()[1:] for l in data.lines if l.startswith("sample ")]
    assert [c["label"] for c in channels] == [c["label"] for c in metadata["channels"]] == ["Cz", "trigger"], channels
    assert [c["unit"] for c in channels] == ["volts", ""] and [c["type"] for c in channels] == ["EEG", "Trigger"], channels
    filt = metadata["channels"][0]["filter"]
    cz = channels[0]
    assert cz["dnf_signal"] == "inner" and cz["dnf_reference"] == "outer" and cz["dnf_output"] == "dnf", cz
    assert int(cz["dnf_taps"]) == filt["taps"] and float(cz["dnf_learning_rate"]) == filt["learning_rate"], (cz, filt)
    assert "dnf_taps" not in channels[1], channels[1]
    log("fullinfo:", info, channels)

    # The same sample instants: where the whole LSL sequence lies in the TCP one (once).
    assert len(lsl) == samples, len(lsl)
    stamps = [float.fromhex(s[0]) for s in lsl]
    values = [tuple(exact(v) for v in s[1:]) for s in lsl]
    tcp_values = [f[1] for f in frames]
    starts = [j for j in range(len(tcp_values) - samples + 1) if tcp_values[j] == values[0]
              and tcp_values[j:j + samples] == values]
    assert len(starts) == 1, f"the LSL samples lie {len(starts)} times in the {len(frames)} TCP frames"
    first = frames[starts[0]][0]
    log(f"{samples} LSL samples equal bit for bit the TCP frames of sample counters {first}..{first + samples - 1}")

    steps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert all(s > 0 for s in steps), "timestamps do not increase"
    mean = (stamps[-1] - stamps[0]) / (samples - 1)
    median = sorted(steps)[len(steps) // 2]
    assert abs(mean - 1 / 250) < 0.05 / 250 and abs(median - 1 / 250) < 0.25 / 250, (mean, median)
    now = time.clock_gettime(time.CLOCK_MONOTONIC)
    assert 0 < now - stamps[-1] < 10, (now, stamps[-1])  # lsl_local_clock: CLOCK_MONOTONIC seconds
    log(f"timestamps: mean step {mean * 1e3:.4f} ms, median {median * 1e3:.4f} ms")

    # Markers: those inside the data's window stand on a rise of the streamed trigger.
    with markers.cond:
        got = [l.split(" ", 2)[1:] for l in markers.lines if l.startswith("marker ")]
    assert got, "no marker in 8 s with a trigger every second"
    rises = {stamps[i] for i in range(1, samples) if values[i][1] != exact("0x0p+0") and values[i - 1][1] == exact("0x0p+0")}
    inside = [(float.fromhex(ts), text) for ts, text in got if stamps[0] < float.fromhex(ts) <= stamps[-1]]
    assert all(text == "trigger 1" for _, text in got), got
    assert all(ts in rises for ts, _ in inside), (inside, sorted(rises))
    assert inside or not rises, (got, sorted(rises))
    log(f"markers: {got}; {len(inside)} of them inside the data's window, on its {len(rises)} trigger rises")
    lsl_counters = metadata["counters"]["lsl"]
    assert lsl_counters["name"] == "dnfkit" and lsl_counters["pushed"] >= samples, lsl_counters
    log("status:", lsl_counters)


def simulated_table(tool, work, seconds, trigger_every=None):
    """`dnfkit sim` in work/x.tsv (sample, inner, outer, trigger, ...); with trigger_every,
    its trigger column set to 1 every that many samples instead (the simulation's come
    every 7-13 s), so that a few seconds hold some."""
    table = os.path.join(work, "x.tsv")
    subprocess.run([tool, "sim", "-o", table, "--seconds", str(seconds)], check=True, capture_output=True, timeout=60)
    if trigger_every:
        with open(table) as f:
            lines = f.read().splitlines()
        column = lines[0].split("\t").index("trigger")
        for i in range(1, len(lines)):
            cells = lines[i].split("\t")
            cells[column] = "1" if (i - 1) % trigger_every == trigger_every // 2 else "0"
            lines[i] = "\t".join(cells)
        with open(table, "w") as f:
            f.write("\n".join(lines) + "\n")
    return table


def daemon_inlet(peer, partner, env, processes, tool=None, daemon=None):
    """A liblsl outlet as an amplifier (a simulated recording's inner, outer and trigger in
    volts, stamped t0 + i / 250 from t0 = 1000 s) feeds dnfkitd's [source] type = "lsl"
    (query by name): the daemon takes the stream's rate and labels, its TCP stream equals bit
    for bit `dnfkit clean` of the same samples (the same configuration file), and its own LSL
    outlet, read by a liblsl inlet, keeps the amplifier's timestamps (to within the time
    correction), not the arrival times."""
    if not daemon or not tool:
        raise Skip("daemon_inlet needs --daemon (dnfkitd) and --tool (dnfkit)")
    work = os.path.dirname(env["LSLAPICFG"])
    table = simulated_table(tool, work, 12, trigger_every=250)
    samples, t0 = 1500, 1000.0  # 6 s
    amp = Process("liblsl-amp", [partner, "outlet", "--name", "amp-sim", "--source-id", "amp-sim-1", "--table", table,
                                 "--columns", "inner,outer,trigger", "--rate", "250", "--samples", str(samples),
                                 "--t0", str(t0)], env)
    processes.append(amp)
    amp.wait_line("ready", 10)
    port, meta = free_ports(2)
    config = os.path.join(work, "d.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "lsl"\nquery = "name=\'amp-sim\'"\ntimeout = 10\nconfig = "{env["LSLAPICFG"]}"\n'
                '[[channel]]\nlabel = "Cz"\nsignal = "inner"\nreference = "outer"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\ntrigger = "trigger"\n'
                '[lsl]\nenabled = true\nname = "dnfkit-clean"\n'
                f'config = "{env["LSLAPICFG"]}"\n')
    d = Process("dnfkitd", [daemon, "--config", config], env)
    processes.append(d)
    summary = d.wait_line("dnfkitd ", 20)
    assert "lsl source name='amp-sim' at 250 Hz" in summary, summary
    tcp = TcpReader(port)
    record = Process("liblsl-record", [partner, "record", "--by", "name", "--value", "dnfkit-clean", "--samples", "500"], env)
    processes.append(record)
    record.finish(40)
    # Every sample in, and read before the amplifier's outlet closes: liblsl's outlet, closing,
    # may send one more sample of no meaning (tcp_server::end_serving's wake-up "ping").
    amp.wait_line("info pushed", 20)
    deadline = time.monotonic() + 10
    while True:
        m = connect(meta)
        m.sendall(b'{"request": "metadata"}\n')
        metadata = json.loads(m.makefile().readline())
        m.close()
        if metadata["counters"]["samples_received"] >= samples or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    time.sleep(0.1)  # the TCP client has the last frame too
    rate, frames = tcp.frames()
    d.kill(signal.SIGTERM)
    counters = metadata["counters"]
    assert rate == 250 and metadata["fs"] == 250, (rate, metadata["fs"])
    assert counters["samples_received"] == samples and counters["samples_lost"] == 0, counters
    assert [c["label"] for c in metadata["channels"]] == ["Cz", "trigger"], metadata["channels"]

    # The reference: `dnfkit clean` of the same samples with the same configuration.
    cleaned = os.path.join(work, "clean.tsv")
    subprocess.run([tool, "clean", table, "-o", cleaned, "--fs", "250", "--config", config, "-q"], check=True,
                   capture_output=True, timeout=120)
    with open(cleaned) as f:
        header = f.readline().rstrip("\n").split("\t")
        # clean names the channel by its signal (inner_dnf); the daemon streams it as its label (Cz).
        dnf = [struct.pack("<d", float(line.split("\t")[header.index("inner_dnf")])) for line in f]
    assert frames and frames[-1][0] == samples - 1, (len(frames), frames[-1][0] if frames else None)
    differ = [c for c, v in frames if v[0] != dnf[c]]
    assert not differ, f"{len(differ)} of {len(frames)} TCP frames differ from dnfkit clean (first at sample {differ[0]})"
    log(f"TCP frames of samples {frames[0][0]}..{frames[-1][0]} equal bit for bit `dnfkit clean` of the amplifier's samples")

    # The daemon's outlet: the amplifier's timestamps, carried through.
    with record.cond:
        lsl = [l.split()[1:] for l in record.lines if l.startswith("sample ")]
    values = [tuple(exact(v) for v in s[1:]) for s in lsl]
    first = [c for c in range(len(frames) - len(values) + 1) if [v for _, v in frames[c:c + len(values)]] == values]
    assert len(first) == 1, f"the daemon outlet's samples lie {len(first)} times in the TCP frames"
    counter = frames[first[0]][0]
    offsets = [float.fromhex(s[0]) - (t0 + (counter + i) / 250) for i, s in enumerate(lsl)]
    assert max(abs(o) for o in offsets) < 0.005, (min(offsets), max(offsets))
    log(f"daemon outlet: samples {counter}..{counter + len(lsl) - 1} stamped as the amplifier's, "
        f"offsets {min(offsets):.2e}..{max(offsets):.2e} s (the time correction)")


def daemon_gaps(peer, partner, env, processes, tool=None, daemon=None, emulator=None):
    """dnfkitd on an emulated Attys link that loses one line in 25: each gap is bridged, and a
    liblsl inlet of the outlet gets one sample per sample instant as a TCP client does (the
    bridged frames too, bit for bit), stamped at 1/fs steps after the frame before the gap,
    the timestamps never decreasing and 1/fs apart on average; a liblsl inlet of the markers
    gets each gap as "gap N samples (REASON), bridged", stamped as the gap's first sample."""
    if not daemon or not emulator:
        raise Skip("daemon_gaps needs --daemon (dnfkitd) and --emulator (attys-emulator)")
    work = os.path.dirname(env["LSLAPICFG"])
    link = os.path.join(work, "attys.pty")
    emu = Process("attys-emulator", [emulator, "--link", link, "--seconds", "30", "--seed", "7", "--drop", "0.04"], env)
    processes.append(emu)
    for _ in range(50):
        if os.path.exists(link):
            break
        time.sleep(0.1)
    port, meta = free_ports(2)
    config = os.path.join(work, "d.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "attys"\ndevice = "{link}"\nrate = 250\n'
                '[[channel]]\nlabel = "Cz"\nsignal = "ch1"\nreference = "ch2"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n'
                f'[lsl]\nenabled = true\nname = "dnfkit-lossy"\nconfig = "{env["LSLAPICFG"]}"\n')
    d = Process("dnfkitd", [daemon, "--config", config], env)
    processes.append(d)
    d.wait_line("dnfkitd ", 10)
    tcp = TcpReader(port)
    samples = 750  # 3 s
    data = Process("liblsl-record", [partner, "record", "--by", "name", "--value", "dnfkit-lossy", "--samples", str(samples)], env)
    markers = Process("liblsl-markers", [partner, "strings", "--by", "name", "--value", "dnfkit-lossy-markers", "--count", "20",
                                         "--seconds", "5"], env)
    processes += [data, markers]
    data.finish(40)
    markers.finish(40)
    time.sleep(0.3)
    m = connect(meta)
    m.sendall(b'{"request": "metadata"}\n')
    metadata = json.loads(m.makefile().readline())
    m.close()
    rate, frames = tcp.frames()
    d.kill(signal.SIGTERM)

    counters = [c for c, _ in frames]
    assert counters == list(range(counters[0], counters[0] + len(counters))), "TCP counters not contiguous"
    gaps = {g["first"]: g for g in metadata["counters"]["gaps"]}
    assert metadata["counters"]["samples_lost"] > 0 and gaps, metadata["counters"]
    with data.cond:
        lsl = [l.split()[1:] for l in data.lines if l.startswith("sample ")]
    assert len(lsl) == samples, len(lsl)
    stamps = [float.fromhex(s[0]) for s in lsl]
    values = [tuple(exact(v) for v in s[1:]) for s in lsl]
    tcp_values = [v for _, v in frames]
    starts = [j for j in range(len(tcp_values) - samples + 1) if tcp_values[j:j + samples] == values]
    assert len(starts) == 1, f"the LSL samples lie {len(starts)} times in the {len(frames)} TCP frames"
    first = counters[starts[0]]
    bridged = [g for g in gaps.values() if first < g["first"] and g["first"] + g["count"] <= first + samples]
    assert bridged, (first, sorted(gaps))
    log(f"{samples} LSL samples equal bit for bit the TCP frames {first}..{first + samples - 1}, "
        f"{sum(g['count'] for g in bridged)} bridged samples of {len(bridged)} gaps among them")
    for g in bridged:
        before = g["first"] - 1 - first  # the frame before the gap, in the LSL samples
        for k in range(g["count"]):
            assert stamps[before + 1 + k] == stamps[before] + (k + 1) / 250, (g, k, stamps[before], stamps[before + 1 + k])
    # Lines read together from the link share their arrival; stamps never decrease, and
    # keep to 1/fs on average.
    steps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert min(steps) >= 0, f"a timestamp decreases by {-min(steps)} s"
    mean = (stamps[-1] - stamps[0]) / (samples - 1)
    assert abs(mean - 1 / 250) < 0.05 / 250, mean
    log(f"timestamps: mean step {mean * 1e3:.4f} ms, {sum(1 for s in steps if s == 0)} equal to the one before")

    with markers.cond:
        got = [l.split(" ", 2)[1:] for l in markers.lines if l.startswith("marker ")]
    by_stamp = {stamps[g["first"] - first]: g for g in bridged}
    matched = 0
    for ts, text in got:
        assert text.startswith("gap ") and text.endswith(", bridged"), text
        if float.fromhex(ts) in by_stamp:
            g = by_stamp[float.fromhex(ts)]
            assert text == f"gap {g['count']} samples ({g['reason']}), bridged", (text, g)
            matched += 1
    assert matched > 0, (got, sorted(by_stamp))
    log(f"markers: {len(got)} gaps, {matched} of them stamped as the first bridged sample of a gap the data shows: {got[:3]}")
    log("status:", metadata["counters"]["lsl"])


def daemon_restart(peer, partner, env, processes, tool=None, daemon=None):
    """dnfkitd killed (-9) and started again with the same configuration: its outlet keeps its
    source_id (the stream id), so a liblsl inlet (recover on, as LabRecorder's) finds the new
    outlet by itself and reads on; what it reads of each run equals bit for bit what a TCP
    client of that run gets."""
    if not daemon or not tool:
        raise Skip("daemon_restart needs --daemon (dnfkitd) and --tool (dnfkit)")
    work = os.path.dirname(env["LSLAPICFG"])
    table = simulated_table(tool, work, 20)
    port, meta = free_ports(2)
    config = os.path.join(work, "d.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "replay"\nfile = "{table}"\nfs = 250\nreal_time = true\n'
                '[[channel]]\nlabel = "Cz"\nsignal = "inner"\nreference = "outer"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n'
                f'[lsl]\nenabled = true\nname = "dnfkit-restarted"\nconfig = "{env["LSLAPICFG"]}"\n')

    def start(run):
        d = Process(f"dnfkitd-{run}", [daemon, "--config", config], env)
        processes.append(d)
        summary = d.wait_line("dnfkitd ", 10)
        return d, TcpReader(port), summary.split()[1].rstrip(":")

    first, tcp1, id1 = start(1)
    samples = 1500  # 6 s over both runs
    record = Process("liblsl-record", [partner, "record", "--by", "name", "--value", "dnfkit-restarted", "--samples",
                                       str(samples)], env)
    processes.append(record)
    record.wait_line("ready", 20)
    time.sleep(2.0)
    first.kill()
    _, frames1 = tcp1.frames()
    time.sleep(0.5)
    second, tcp2, id2 = start(2)
    record.finish(60)
    _, frames2 = tcp2.frames()
    second.kill(signal.SIGTERM)
    assert id1 == id2, (id1, id2)
    info = fields(record.wait_line("info name=", 1))
    assert info["source_id"] == id1, (info, id1)

    with record.cond:
        lsl = [l.split()[1:] for l in record.lines if l.startswith("sample ")]
    stamps = [float.fromhex(s[0]) for s in lsl]
    values = [tuple(exact(v) for v in s[1:]) for s in lsl]
    # The restart: the one step of more than 0.2 s.
    breaks = [i + 1 for i in range(len(stamps) - 1) if stamps[i + 1] - stamps[i] > 0.2]
    assert len(breaks) == 1, f"{len(breaks)} breaks in the timestamps"
    cut = breaks[0]
    for name, part, frames in (("first run", values[:cut], frames1), ("second run", values[cut:], frames2)):
        tcp_values = [v for _, v in frames]
        at = [j for j in range(len(tcp_values) - len(part) + 1) if tcp_values[j:j + len(part)] == part]
        assert len(at) == 1 and part, f"{name}: the LSL samples lie {len(at)} times in its TCP frames"
        log(f"{name}: {len(part)} LSL samples equal bit for bit its TCP frames {frames[at[0]][0]}.."
            f"{frames[at[0]][0] + len(part) - 1}")
    log(f"recovered after {stamps[cut] - stamps[cut - 1]:.2f} s without samples (source_id {id1})")


def daemon_inlet_recovers(peer, partner, env, processes, tool=None, daemon=None):
    """The amplifier (a liblsl outlet) of dnfkitd's [source] type = "lsl" killed (-9) and
    started again with the same source_id a second later: the daemon finds it again, counts
    the outage as one gap that restarts the chains (longer than bridge_seconds), says so on
    its markers outlet ("gap N samples (...), restarted", read by liblsl), and streams on."""
    if not daemon or not tool:
        raise Skip("daemon_inlet_recovers needs --daemon (dnfkitd) and --tool (dnfkit)")
    work = os.path.dirname(env["LSLAPICFG"])
    table = simulated_table(tool, work, 12)
    amp_cmd = [partner, "outlet", "--name", "amp-flaky", "--source-id", "amp-flaky-1", "--table", table,
               "--columns", "inner,outer", "--rate", "250", "--samples", "0"]
    first = Process("liblsl-amp-1", amp_cmd + ["--run", "0"], env)
    processes.append(first)
    first.wait_line("ready", 10)
    port, meta = free_ports(2)
    config = os.path.join(work, "d.toml")
    with open(config, "w") as f:
        f.write(f'[source]\ntype = "lsl"\nquery = "name=\'amp-flaky\'"\nconfig = "{env["LSLAPICFG"]}"\n'
                '[[channel]]\nlabel = "Cz"\nsignal = "inner"\nreference = "outer"\n'
                f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\n'
                f'[lsl]\nenabled = true\nname = "dnfkit-amp"\nconfig = "{env["LSLAPICFG"]}"\n')
    d = Process("dnfkitd", [daemon, "--config", config], env)
    processes.append(d)
    d.wait_line("dnfkitd ", 20)
    markers = Process("liblsl-markers", [partner, "strings", "--by", "name", "--value", "dnfkit-amp-markers", "--count", "4",
                                         "--seconds", "10"], env)
    processes.append(markers)
    markers.wait_line("ready", 20)

    def status():
        m = connect(meta)
        m.sendall(b'{"request": "status"}\n')
        reply = json.loads(m.makefile().readline())
        m.close()
        return reply.get("counters", reply)

    time.sleep(2.0)
    first.kill()
    time.sleep(1.0)
    second = Process("liblsl-amp-2", amp_cmd + ["--run", "1"], env)
    processes.append(second)
    deadline = time.monotonic() + 20
    while True:
        counters = status()
        gaps = counters.get("gaps", [])
        if (gaps and counters["last_sample"] > gaps[-1]["first"] + gaps[-1]["count"] + 250) or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    markers.finish(30)
    d.kill(signal.SIGTERM)
    assert len(gaps) == 1, counters
    gap = gaps[0]
    # About 1 s of outage and the finding again, at 250 Hz: longer than bridge_seconds (0.5 s).
    assert 200 <= gap["count"] <= 2500 and gap["count"] == counters["samples_lost"], counters
    assert counters["last_sample"] > gap["first"] + gap["count"] + 250, counters  # streaming on
    with markers.cond:
        got = [l.split(" ", 2)[2] for l in markers.lines if l.startswith("marker ")]
    expected = f"gap {gap['count']} samples ({gap['reason']}), restarted"
    assert expected in got, (expected, got)
    log(f"the outage: {gap}; markers: {got}")


class Skip(Exception):
    pass


def alone_on_lo():
    """In the network namespace this script made, with lo its only interface: the scenarios
    that change interfaces run only there, never on the host."""
    if os.environ.get("DNFKIT_LSL_NETNS") != "1":
        return False
    with open("/proc/net/dev") as f:  # this namespace's interfaces (/sys may be the host's)
        interfaces = [line.split(":")[0].strip() for line in f.readlines()[2:]]
    return interfaces == ["lo"]


def loopback_only(peer, partner, env, processes, tool=None):
    """What loopback only means: with an address of another interface on this host (a veth
    in the namespace), dnfkit's default outlet takes no connection and answers no query
    there, only on 127.0.0.1; with loopback_only = false it does both. Runs only in its own
    network namespace."""
    if not alone_on_lo():
        raise Skip("loopback_only needs a network namespace of its own (root, unshare, ip)")
    made = subprocess.run(["ip", "link", "add", "v0", "type", "veth", "peer", "name", "v1"], capture_output=True, text=True)
    if made.returncode != 0:
        raise Skip("no veth interface here: " + made.stderr.strip())
    for cmd in (["ip", "addr", "add", "10.9.9.1/24", "dev", "v0"], ["ip", "link", "set", "v0", "up"], ["ip", "link", "set", "v1", "up"]):
        subprocess.run(cmd, check=True)
    other = "10.9.9.1"

    def query(address, port, name):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("0.0.0.0", 0))
        s.settimeout(0.5)
        s.sendto(f"LSL:shortinfo\r\nname='{name}'\r\n{s.getsockname()[1]} 99\r\n".encode(), (address, port))
        try:
            return s.recvfrom(65536)[0].startswith(b"99\r\n")
        except socket.timeout:
            return False
        finally:
            s.close()

    def fullinfo(address, port):
        try:
            with socket.create_connection((address, port), timeout=2) as c:
                c.sendall(b"LSL:fullinfo\r\n")
                data = b""
                while chunk := c.recv(65536):
                    data += chunk
                return data
        except ConnectionRefusedError:
            return None

    for name, lan in (("dnfkit-lo", "0"), ("dnfkit-wide", "1")):
        p = Process(name, [peer, "outlet", "--name", name, "--channels", "2", "--rate", "100", "--samples", "0",
                           "--wait-inlets", "0", "--lan", lan, "--source-id", name], env)
        processes.append(p)
        ports = fields(p.wait_line("ready", 10))
        data_port, service_port = int(ports["data_port"]), int(ports["service_port"])
        for port in (16571, service_port):
            assert query("127.0.0.1", port, name), f"{name}: no answer on 127.0.0.1:{port}"
            assert query(other, port, name) == (lan == "1"), f"{name}: {other}:{port} answered: {lan == '0'}"
        assert b"<name>" + name.encode() in fullinfo("127.0.0.1", data_port)
        reached = fullinfo(other, data_port)
        assert (reached is not None) == (lan == "1"), f"{name}: a connection to {other}:{data_port}: {reached is not None}"
        log(f"{name}: {'reachable' if lan == '1' else 'not reachable'} on {other}, reachable on 127.0.0.1")
        p.kill()


def declared_shapes(peer, partner, env, processes, tool=None, daemon=None):
    """dnfkitd with every sink on (recording, TCP stream, LSL outlets, web view) against
    dnfkit's outlets declaring one shape each: `--check` and the start agree on every one,
    accepting the same and refusing the same with the same words. Accepted shapes run and
    stop on SIGTERM with exit 0; a rate that is not a whole number of hertz is recorded at
    that rate (the BDF's records hold whole samples: 250.5 Hz takes 2 s records)."""
    if not daemon:
        raise Skip("declared_shapes needs --daemon (dnfkitd)")
    work = os.path.dirname(env["LSLAPICFG"])
    shapes = [  # rate, channels, the words of a refusal (None: accepted)
        (250, 8, None),
        (250.5, 8, None),
        (2048, 64, None),
        (0.5, 8, "at the source's 0.5 Hz"),
        (0, 8, "irregular rate"),
        (100001, 8, "dnfkitd takes rates above 0 and up to 100000 Hz"),
        (250, 1025, "dnfkitd takes up to 1024"),
        (250.123457, 8, "record.file: the source's rate: at 250.123457 Hz no record of 1 to 60 s"),
    ]
    for k, (rate, channels, refusal) in enumerate(shapes):
        name = f"shape{k}"
        out = Process(f"outlet-{name}", [peer, "outlet", "--name", name, "--channels", str(channels), "--rate", str(rate),
                                         "--samples", "0", "--wait-inlets", "0"], env)
        processes.append(out)
        out.wait_line("ready", 10)
        port, meta, web = free_ports(3)
        record = os.path.join(work, f"{name}.bdf")
        config = os.path.join(work, f"{name}.toml")
        with open(config, "w") as f:
            f.write(f'[source]\ntype = "lsl"\nquery = "name=\'{name}\'"\ntimeout = 5\nconfig = "{env["LSLAPICFG"]}"\n'
                    '[[channel]]\nlabel = "Cz"\nsignal = "ch3"\nreference = "ch4"\n'
                    f'[stream]\nport = {port}\nmetadata_port = {meta}\n[record]\nfile = "{record}"\n'
                    f'[lsl]\nenabled = true\nname = "{name}-clean"\nconfig = "{env["LSLAPICFG"]}"\n'
                    f'[web]\nenabled = true\nport = {web}\n')
        check = subprocess.run([daemon, "--config", config, "--check"], env=env, capture_output=True, text=True, timeout=30)
        d = Process(f"dnfkitd-{name}", [daemon, "--config", config], env)
        processes.append(d)
        if refusal is None:
            assert check.returncode == 0 and "configuration OK" in check.stdout, (rate, channels, check.stdout, check.stderr)
            d.wait_line("dnfkitd ", 15)  # the start-up line: every sink started
            time.sleep(2.5)  # two 2 s records at 250.5 Hz
            d.kill(signal.SIGTERM)
            code = d.proc.wait(15)
            assert code == 0, (rate, channels, code)
            fs = bdf_rate(record)
            assert fs == rate, (rate, fs)
            log(f"{rate} Hz x {channels}: --check OK, started, stopped, recorded at {fs} Hz")
        else:
            code = d.proc.wait(30)
            with d.cond:
                while not d.eof:
                    d.cond.wait(0.2)
                said = [l for l in d.lines if l.startswith("dnfkitd: error: ")]
            checked = [l for l in check.stderr.splitlines() if l.startswith("dnfkitd: error: ")]
            assert check.returncode == code != 0, (rate, channels, check.returncode, code)
            assert said == checked and refusal in said[0], (rate, channels, checked, said)
            assert not os.path.exists(record) and not os.path.exists(record + ".part"), record
            log(f"{rate} Hz x {channels}: refused by --check and the start alike (exit {code}): {said[0]}")
        out.kill()


def bdf_rate(path):
    """A BDF's sampling rate from its header: the first signal's samples per record over
    the record's duration."""
    with open(path, "rb") as f:
        head = f.read(256)
        signals = int(head[252:256])
        f.seek(256 + 216 * signals)
        samples = int(f.read(8))
    return samples / float(head[244:252])


NO_LIBLSL = {"loopback_only", "declared_shapes"}  # dnfkit's own programs only: runs without ../shared

SCENARIOS = {
    "outlet_to_liblsl": outlet_to_liblsl,
    "outlet_float32": lambda *a: outlet_to_liblsl(*a, fmt="float32", channels=4, rate=500, samples=1000),
    "liblsl_to_inlet": liblsl_to_inlet,
    "inlet_recovers": inlet_recovers,
    "liblsl_recovers": liblsl_recovers,
    "slow_inlet": slow_inlet,
    "idle_feeds": idle_feeds,
    "list_streams": list_streams,
    "markers_one_process": markers_one_process,
    "lan_multicast": lan_multicast,
    "loopback_only": loopback_only,
    "daemon_outlet": daemon_outlet,
    "daemon_inlet": daemon_inlet,
    "daemon_gaps": daemon_gaps,
    "daemon_restart": daemon_restart,
    "daemon_inlet_recovers": daemon_inlet_recovers,
    "declared_shapes": declared_shapes,
}


def run_scenario(name, peer, partner, tool, daemon, emulator):
    with tempfile.TemporaryDirectory(prefix="dnfkit-lsl-") as work:
        cfg = os.path.join(work, "lsl_api.cfg")
        with open(cfg, "w") as f:
            f.write(LOOPBACK_CFG)
        env = dict(os.environ, LSLAPICFG=cfg)
        processes = []
        try:
            if name == "daemon_gaps":
                SCENARIOS[name](peer, partner, env, processes, tool, daemon, emulator)
            elif name in ("daemon_outlet", "daemon_inlet", "daemon_restart", "daemon_inlet_recovers", "declared_shapes"):
                SCENARIOS[name](peer, partner, env, processes, tool, daemon)
            elif name in ("list_streams", "lan_multicast", "loopback_only", "markers_one_process"):
                SCENARIOS[name](peer, partner, env, processes, tool)
            else:
                SCENARIOS[name](peer, partner, env, processes)
        except Skip as e:
            print("skip:", e)
            return SKIP
        except AssertionError as e:
            log("FAILED:", e)
            for p in processes:
                p.dump()
            return 1
        finally:
            for p in processes:
                p.kill(signal.SIGCONT)
                p.kill()
        for p in processes:
            p.dump()
        log("passed:", name)
        return 0


def can_unshare():
    if os.geteuid() != 0 or not shutil.which("unshare") or not shutil.which("ip"):
        return False
    return subprocess.run(["unshare", "-n", "--", "ip", "link", "set", "lo", "up"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("action", choices=["build", "run"])
    parser.add_argument("scenario", nargs="?", choices=sorted(SCENARIOS))
    parser.add_argument("--vendor", required=True)
    parser.add_argument("--cache", required=True)
    parser.add_argument("--partner-source", required=True)
    parser.add_argument("--peer")
    parser.add_argument("--tool", help="the dnfkit command line, for list_streams and daemon_outlet")
    parser.add_argument("--daemon", help="dnfkitd, for the daemon_* scenarios")
    parser.add_argument("--emulator", help="attys-emulator, for daemon_gaps")
    args = parser.parse_args()
    tarball = os.path.join(args.vendor, TARBALL)
    partner = None
    if args.scenario not in NO_LIBLSL:
        if not os.path.exists(tarball):
            print(f"skip: {tarball} is missing (the liblsl interoperability tests need ../shared/vendor beside the project)")
            return SKIP
        partner = ensure_built(args.vendor, args.cache, args.partner_source)
    if args.action == "build":
        log("liblsl and the partner are built:", partner)
        return 0
    if args.scenario is None or args.peer is None:
        parser.error("run needs a scenario and --peer")
    if os.environ.get("DNFKIT_LSL_NETNS") != "1" and can_unshare():
        # Alone on a loopback of its own: no other LSL program on the host sees it or is seen.
        script = 'ip link set lo up && exec "$@"'
        return subprocess.run(["unshare", "-n", "--", "sh", "-c", script, "sh", sys.executable, os.path.abspath(__file__)]
                              + sys.argv[1:], env=dict(os.environ, DNFKIT_LSL_NETNS="1")).returncode
    if os.environ.get("DNFKIT_LSL_NETNS") != "1":
        log("no network namespace (needs root, unshare and ip): on the host's loopback")
    return run_scenario(args.scenario, os.path.abspath(args.peer), partner, args.tool and os.path.abspath(args.tool),
                        args.daemon and os.path.abspath(args.daemon), args.emulator and os.path.abspath(args.emulator))


if __name__ == "__main__":
    sys.exit(main())
