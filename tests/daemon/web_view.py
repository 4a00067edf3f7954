#!/usr/bin/env python3
"""dnfkitd's live view ([web], daemon/sinks/web/web_sink.hpp) in a real browser (issue 26).

usage: web_view.py DNFKITD DATASETS SCREENSHOT

A daemon replays a shared ring-electrode recording (../shared/datasets/ring-eeg)
at real-time pace, with two trigger onsets, a short gap (bridged) and a long
one (restarted) written into a scratch copy as rows of NaN, and records it.
Debian's chromium, driven by chromedriver (python3-selenium), loads the page
and the test checks what a person would see: the channel's panel with its
label, traces that move, the page's last values equal to the TCP stream's
(same sample counter, exact float64), the mains notch in the cleaned
spectrum, the gaps and triggers as marks inside the shown window, the status
line; a wrong token refused (page and WebSocket). Then bad input, each case
while the browser watches: malformed HTTP, an oversized request header,
oversized and fragmented WebSocket messages, many viewers connecting and
vanishing, viewers beyond [web] max_viewers; after each, the daemon still
streams (the TCP counters have no hole), records (the file grows) and the
page still updates. The screenshot (taken with both gaps on screen) is saved
to SCREENSHOT. Exits 77 (skipped) without ../shared/datasets.
"""
import base64
import os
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

DNFKITD, DATASETS, SCREENSHOT = (os.path.abspath(p) for p in sys.argv[1:4])
RECORDING = os.path.join(DATASETS, "ring-eeg", "subject1-eyes-open.tsv")
if not os.path.exists(RECORDING):
    print(f"SKIP: {RECORDING} is missing (../shared/datasets is not here); the live view's browser test needs a real recording")
    sys.exit(77)

from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402

FS = 250
TOKEN = "web-view-test-token-0123456789"
TRIGGERS = (6.0, 8.5)          # s: onsets in the trigger column
BRIDGED = (10.0, 0.2)          # s: start, length: bridged (bridge_seconds 0.5)
RESTARTED = (12.0, 1.0)        # s: restarted
check = Checks()
work = tempfile.mkdtemp(prefix="dnfkitd-web-")
children = []


def cleanup():
    kill_all(children)
    shutil.rmtree(work, ignore_errors=True)


# The scratch copy: the shared recording's first 60 s with the marks written in.
with open(RECORDING) as f:
    rows = [line.split() for line in f if line.strip()][:60 * FS]
for t in TRIGGERS:
    for k in range(int(t * FS), int(t * FS) + 25):
        rows[k][3] = "1"
for start, length in (BRIDGED, RESTARTED):
    for k in range(int(start * FS), int((start + length) * FS)):
        rows[k] = ["nan"] * len(rows[k])  # a lost instant: every column (how a table marks it)
data = os.path.join(work, "replay.tsv")
with open(data, "w") as f:
    f.write("".join("\t".join(r) + "\n" for r in rows))

port, meta, web_port = free_ports(3)
record = os.path.join(work, "session.bdf")
config = os.path.join(work, "web.toml")
with open(config, "w") as f:
    f.write(f'[source]\ntype = "replay"\nfile = "{data}"\nfs = {FS}\n'
            f'[[channel]]\nlabel = "Cz"\nsignal = "2"\nreference = "3"\n'
            f'[stream]\nport = {port}\nmetadata_port = {meta}\ncounter = true\ntoken = "{TOKEN}"\ntrigger = "4"\n'
            f'[record]\nfile = "{record}"\n'
            f'[web]\nenabled = true\nport = {web_port}\nmax_viewers = 4\n')
log = os.path.join(work, "dnfkitd.log")
daemon = subprocess.Popen([DNFKITD, "--config", config], stdout=open(log, "w"), stderr=subprocess.STDOUT)
children.append(daemon)
started = time.monotonic()


class Stream(threading.Thread):
    """The TCP stream with counters: {counter: (values...)}."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = connect(port)
        self.sock.sendall((TOKEN + "\n").encode())
        self.buf = bytearray()
        self.lock = threading.Lock()
        self.start()

    def run(self):
        while True:
            try:
                chunk = self.sock.recv(1 << 16)
            except OSError:
                return
            if not chunk:
                return
            with self.lock:
                self.buf += chunk

    def frames(self):
        with self.lock:
            b = bytes(self.buf)
        if len(b) < 32:
            return {}
        n = struct.unpack("<I", b[12:16])[0]
        size = 8 + 8 * n
        out = {}
        for i in range((len(b) - 32) // size):
            frame = b[32 + i * size:32 + (i + 1) * size]
            out[struct.unpack("<Q", frame[:8])[0]] = struct.unpack(f"<{n}d", frame[8:])
        return out


def holes(counters):
    """Counters missing between the first and last received, outside the replay's own gaps."""
    if not counters:
        return ["nothing received"]
    lost = set(range(int(RESTARTED[0] * FS), int((RESTARTED[0] + RESTARTED[1]) * FS)))
    return [c for c in range(min(counters), max(counters) + 1) if c not in counters and c not in lost]


def raw_http(payload, read=True):
    s = socket.create_connection(("127.0.0.1", web_port), timeout=5)
    s.sendall(payload)
    reply = b""
    if read:
        try:
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                reply += chunk
                if b"\r\n\r\n" in reply and len(reply) > 12:
                    break
        except socket.timeout:
            pass
    s.close()
    return reply


def ws_open(token=TOKEN):
    """A WebSocket client by hand (so that it can send what browsers never send)."""
    s = socket.create_connection(("127.0.0.1", web_port), timeout=5)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /ws?token={token} HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(1)
        if not chunk:
            break
        head += chunk
    return s, head.split(b"\r\n")[0].decode(errors="replace")


CHOOSE_WINDOW = """
  const sel = document.getElementById('window'); sel.value = arguments[0]; sel.dispatchEvent(new Event('change'));"""


def ws_frame(opcode, payload, fin=True):
    mask = os.urandom(4)
    head = bytes([(0x80 if fin else 0) | opcode])
    n = len(payload)
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + struct.pack(">H", n)
    else:
        head += bytes([0x80 | 127]) + struct.pack(">Q", n)
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def ws_alive(s, seconds=2.5):
    """Whether the daemon keeps this viewer open and sending for `seconds` (False: it closed it)."""
    s.settimeout(0.3)
    end = time.monotonic() + seconds
    got = 0
    while time.monotonic() < end:
        try:
            chunk = s.recv(65536)
        except socket.timeout:
            continue
        except OSError:
            return False
        if not chunk:
            return False
        got += len(chunk)
    return got > 0


def ws_drain(s, seconds=1.0):
    """Reads what the daemon sends a new viewer first (hello, 10 s of history)."""
    s.settimeout(0.2)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            if not s.recv(65536):
                return
        except socket.timeout:
            pass


def still_serving(what, stream, page_messages_before):
    """After `what`: the stream has no hole, the recording grows, the page still gets messages."""
    size_before = os.path.getsize(record) if os.path.exists(record) else 0
    count_before = len(stream.frames())
    time.sleep(1.5)
    frames = stream.frames()
    check(len(frames) > count_before + FS, f"{what}: the TCP stream goes on ({count_before} -> {len(frames)} frames)")
    check(not holes(frames), f"{what}: no frame of the stream lost ({holes(frames)[:5]})")
    grows = wait_for(lambda: os.path.exists(record) and os.path.getsize(record) > size_before, 3)
    check(grows, f"{what}: the recording grows ({size_before} -> {os.path.getsize(record) if os.path.exists(record) else 0} bytes)")
    check(browser.execute_script("return window.dnfkitView.messages()") > page_messages_before,
          f"{what}: the page still gets updates")
    check(daemon.poll() is None, f"{what}: dnfkitd runs")


try:
    up = wait_for(lambda: "web view http" in open(log).read(), 10)
    check(up, "dnfkitd starts with the web view (" + open(log).read().strip().splitlines()[0][:160] + ")")
    stream = Stream()
    options = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,820", "--disable-dev-shm-usage"):
        options.add_argument(a)
    browser = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    children_browser = browser

    # A wrong token: the page and the socket are refused.
    browser.get(f"http://127.0.0.1:{web_port}/?token=wrong")
    refused = browser.find_elements(By.ID, "refused")
    check(refused and "Refused" in refused[0].text, "a wrong token: the page says it is refused")
    _, status_line = ws_open("wrong")
    check(" 403 " in status_line, f"a wrong token: the WebSocket is refused ({status_line})")
    _, status_line = ws_open("")
    check(" 403 " in status_line, f"no token: the WebSocket is refused ({status_line})")

    browser.get(f"http://127.0.0.1:{web_port}/?token={TOKEN}")
    panel = wait_for(lambda: browser.find_elements(By.CSS_SELECTOR, 'section.channel[data-label="Cz"] h2'), 10)
    check(panel and panel[0].text == "Cz", "the channel's panel is there with its label")
    check(wait_for(lambda: browser.execute_script("return window.dnfkitView.shownWindow('Cz')"), 10),
          "the panel draws its traces")
    first = browser.execute_script("return window.dnfkitView.shownWindow('Cz')")
    time.sleep(2)
    second = browser.execute_script("return window.dnfkitView.shownWindow('Cz')")
    moved = second[1] - first[1]
    check(1.5 <= moved <= 2.6, f"the traces move with the stream (the window's end moved {moved:.2f} s in 2 s)")
    check(abs((second[1] - second[0]) - 10) < 0.05, f"the window shows 10 s ({second})")

    # The page's last values against the TCP stream's frame of the same counter.
    latest = browser.execute_script("return window.dnfkitView.latest()")
    sample = int(latest["sample"])
    output = [s for s in latest["series"] if s["kind"] == "output"][0]["value"]
    tcp = wait_for(lambda: stream.frames().get(sample), 3)
    check(tcp is not None and tcp[0] == output,
          f"the page's last cleaned value equals the TCP stream's at sample {sample} ({output!r} vs {tcp[0] if tcp else None!r})")

    # Status as a person reads it.
    status = browser.find_element(By.ID, "status").text
    check("frames" in status and "viewers 1" in status and "handling p50" in status and "session.bdf" in status
          and "recording recording" not in status, f"the status line: {status[:200]}")
    # The colour key: each trace's switch shows its trace's colour (issue 35).
    colours = browser.execute_script("return window.dnfkitView.colours()")
    keyed = browser.execute_script(
        "return Array.from(document.querySelectorAll('.controls .swatch')).map(s => "
        "[s.dataset.kind, getComputedStyle(s).backgroundColor, s.previousSibling.id])")
    def rgb(hex_colour):
        return "rgb({}, {}, {})".format(*(int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)))
    check(sorted(k for k, _, _ in keyed) == sorted(colours)
          and all(c == rgb(colours[k]) and box == "show-" + k for k, c, box in keyed),
          f"a colour key: each switch carries its trace's colour ({keyed} vs {colours})")
    # Nothing the page asks for is missing (a favicon's 404 was). Matched on
    # the status phrase, not "404" alone: a port such as 44041 holds it too.
    try:
        missing = [e["message"] for e in browser.get_log("browser") if "status of 404" in e["message"]]
        check(not missing, f"no request of the page answered 404 ({missing})")
    except Exception as e:  # noqa: BLE001  (a driver without console logs)
        print(f"skip: the browser's console log cannot be read ({e}); the 404 check is not done")
    state = browser.find_element(By.CSS_SELECTOR, 'section.channel[data-label="Cz"] .state').text
    check("guard" in state and "do-no-harm" in state and "weights moved" in state, f"the channel's state: {state[:200]}")

    # The spectra over 5.5-9.5 s (before the gaps): the recording's mains line
    # at 50 Hz in the inner signal, gone from the cleaned output (the
    # pre-filter's band-stop), which shows no peak there.
    wait_for(lambda: time.monotonic() - started > BRIDGED[0] - 0.5, 30)
    spec = browser.execute_script("return window.dnfkitView.spectrum('Cz')")
    if spec:
        f = spec["frequencies"]
        at = lambda lo, hi, key: [p for fr, p in zip(f, spec[key]) if lo <= fr <= hi]  # noqa: E731
        line_in, line_out = max(at(49.5, 50.5, "signal")), max(at(49.5, 50.5, "output"))
        around = sorted(at(40, 47, "output") + at(53, 60, "output"))
        median = around[len(around) // 2]
        check(line_out < 0.01 * line_in and line_out < 2 * median,
              f"the spectra show the mains notch: 50 Hz {line_in:.3g} in the signal, {line_out:.3g} in the output "
              f"(its 40-60 Hz median {median:.3g})")
    else:
        check(False, "the page holds a spectrum")

    # Axes a person can read at every window (issue 35): five or more
    # ticks on the value axis, four or more on the time axis, spectrum labels on one line.
    for w in ("1", "2", "5", "10"):
        browser.execute_script(CHOOSE_WINDOW, w)
        time.sleep(0.6)
        ticks = browser.execute_script("""
          const q = s => Array.from(document.querySelectorAll('section.channel[data-label="Cz"] ' + s));
          return [q('.traces .dygraph-axis-label-x').map(e => e.textContent),
                  q('.traces .dygraph-axis-label-y').map(e => e.textContent),
                  q('.spectrum .dygraph-axis-label-y').filter(e => e.textContent)
                    .map(e => [e.textContent, e.offsetHeight, e.scrollWidth <= e.clientWidth])];""")
        x_ticks, y_ticks, spectrum_ticks = ticks
        check(len(y_ticks) >= 5 and len(x_ticks) >= 4, f"{w} s window: {len(x_ticks)} time ticks, {len(y_ticks)} value ticks "
                                                      f"({x_ticks}, {y_ticks})")
        check(spectrum_ticks and all(height <= 18 and fits for _, height, fits in spectrum_ticks),
              f"{w} s window: the spectrum's labels each on one line ({spectrum_ticks})")
    browser.execute_script(CHOOSE_WINDOW, "10")
    # The reference drawn under the inner signal, the cleaned output on top.
    drawn = browser.execute_script("return window.dnfkitView.traces('Cz')")["labels"][1:]
    check(drawn[0].startswith("reference") and drawn[1].startswith("inner signal") and drawn[-1] == "cleaned",
          f"drawing order: the reference under the inner signal, the cleaned output on top ({drawn})")
    # One channel: no montage unless asked for; asked, one band named Cz.
    check(browser.execute_script("return window.dnfkitView.montage()") is None, "one channel: no montage by default")
    browser.execute_script("document.getElementById('show-montage').click()")
    one = wait_for(lambda: browser.execute_script("return window.dnfkitView.montage()"), 3)
    check(one is not None and one["ticks"] == ["Cz"], f"the montage, asked for, shows the channel ({one and one['ticks']})")
    browser.execute_script("document.getElementById('show-montage').click()")

    # The marks: wait until the replay is past the restarted gap plus 2 s.
    wait_for(lambda: time.monotonic() - started > RESTARTED[0] + RESTARTED[1] + 3, 30)
    marks = browser.execute_script("return window.dnfkitView.marks()")
    gaps = marks["gaps"]
    bridged = [g for g in gaps if g["bridged"]]
    restarted = [g for g in gaps if not g["bridged"]]
    check(len(bridged) == 1 and bridged[0]["first"] == BRIDGED[0] * FS and bridged[0]["count"] == BRIDGED[1] * FS,
          f"the short gap is a bridged mark ({bridged})")
    check(len(restarted) == 1 and restarted[0]["first"] == RESTARTED[0] * FS and restarted[0]["count"] == RESTARTED[1] * FS,
          f"the long gap is a restart mark ({restarted})")
    # The trigger streams beside the output, delayed as it is (the chain's delay).
    delay = browser.execute_script("return window.dnfkitView.hello()")["channels"][0]["delay_samples"]
    check(marks["triggers"] == [int(t * FS) + delay for t in TRIGGERS],
          f"the trigger onsets are marks, where the stream has them ({marks['triggers']}, delay {delay})")
    window = browser.execute_script("return window.dnfkitView.shownWindow('Cz')")
    check(window[0] < RESTARTED[0] < window[1] and window[0] < BRIDGED[0] < window[1],
          f"both gaps lie in the shown window {window}")
    state = browser.find_element(By.CSS_SELECTOR, 'section.channel[data-label="Cz"] .state').text
    check("gaps bridged 1, restarts 1" in state, f"the panel counts the gaps ({state[-60:]})")
    # No hole in the traces but the gaps' own (widened by the view's delay and a bucket each side).
    traces = browser.execute_script("return window.dnfkitView.traces('Cz')")
    hello = browser.execute_script("return window.dnfkitView.hello()")
    slack = (delay + 2 * hello["bucket_samples"]) / FS
    breaks = [r[0] for r in traces["rows"] if any(v is None for v in r[1:])]
    stray = [t for t in breaks if not any(g["first"] / FS - slack <= t <= (g["first"] + g["count"]) / FS + slack for g in gaps)]
    check(breaks and not stray, f"the traces break at the gaps only ({len(breaks)} breaks, outside them {stray[:5]})")
    # The warm-ups (from the start, after the restart) marked, and left out of the scale.
    warm = hello["channels"][0]["warmup_samples"]
    restart_end = RESTARTED[0] * FS + RESTARTED[1] * FS
    check(warm > 0 and traces["warmups"] == [[0, warm], [restart_end, restart_end + warm]],
          f"the warm-ups are marked: {traces['warmups']} (warm-up {warm} samples)")
    shown_columns = [i + 1 for i, name in enumerate(traces["labels"][1:]) if name != "remover"]
    bucket = hello["bucket_samples"]
    def peak_outside(margin):  # the largest value drawn outside the warm-ups, each widened by `margin` samples
        values = [abs(r[i]) for r in traces["rows"] for i in shown_columns if r[i] is not None
                  and all(not (a - margin <= r[0] * FS < b + margin) for a, b in traces["warmups"])]
        return max(values) if values else None
    # Row times are bucket starts (and mid-buckets): 2 buckets either way covers the edges.
    strict, loose = peak_outside(2 * bucket), peak_outside(-2 * bucket)
    check(strict is not None and strict <= traces["peak"] * (1 + 1e-9) and traces["peak"] <= loose * (1 + 1e-9),
          f"the scale follows the traces outside the warm-ups ({traces['peak']:.4g}; there {strict} .. {loose})")
    os.makedirs(os.path.dirname(SCREENSHOT), exist_ok=True)
    browser.set_window_size(1400, 420)  # the one panel, without the empty page below it
    time.sleep(0.5)
    browser.save_screenshot(SCREENSHOT)
    browser.set_window_size(1400, 820)
    check(os.path.getsize(SCREENSHOT) > 20000, f"screenshot saved: {SCREENSHOT} ({os.path.getsize(SCREENSHOT)} bytes)")

    # ------------------------------------------------------------ bad input
    def page_messages():
        return browser.execute_script("return window.dnfkitView.messages()")

    before = page_messages()
    replies = [raw_http(b"GARBAGE\r\n\r\n"), raw_http(b"\x00\xff\x13binary junk\r\n\r\n"),
               raw_http(b"GET / HTTP/1.1\r\nHost: x\r\nX-Long: " + b"a" * 20000 + b"\r\n\r\n"),
               raw_http(b"POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello")]
    check(all(r.startswith(b"HTTP/1.1 400") for r in replies[:3]),
          f"malformed and oversized requests get 400 ({[r[:12] for r in replies]})")
    raw_http(b"GET / HTTP/1.1\r\nHost: x\r\n", read=False)  # a request cut off
    still_serving("malformed HTTP requests", stream, before)

    before = page_messages()
    s, line = ws_open()
    check(" 101 " in line, f"a hand-made viewer is accepted ({line})")
    ws_drain(s)
    s.sendall(ws_frame(0x1, b"a" * 100000))
    check(not ws_alive(s), "an oversized WebSocket message closes that viewer")
    s.close()
    s, _ = ws_open()
    ws_drain(s)
    s.sendall(ws_frame(0x1, b'{"hello":', fin=False) + ws_frame(0x0, b' "in three', fin=False) + ws_frame(0x0, b' parts"}'))
    check(ws_alive(s), "a fragmented small message is taken: the viewer goes on getting data")
    s.sendall(ws_frame(0x1, b"b" * 3000, fin=False) + ws_frame(0x0, b"c" * 3000))
    check(not ws_alive(s), "a fragmented message beyond 4 kB closes that viewer")
    s.close()
    still_serving("oversized and fragmented WebSocket messages", stream, before)

    before = page_messages()
    for k in range(150):
        v, line = ws_open()
        if k % 3 == 0:
            v.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))  # vanish with a reset
        v.close()
    silent = [socket.create_connection(("127.0.0.1", web_port), timeout=5) for _ in range(100)]
    full = [ws_open() for _ in range(3)]  # with the browser: max_viewers = 4
    extra, line = ws_open()
    check(" 503 " in line, f"a viewer beyond [web] max_viewers is refused ({line})")
    for v, _ in full:
        v.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        v.close()
    extra.close()
    for v in silent:
        v.close()
    still_serving("150 viewers connecting and vanishing, 100 silent connections", stream, before)
    count = wait_for(lambda: (browser.find_element(By.ID, "status").text.count("viewers 1") == 1), 5)
    check(count, "the status counts the browser alone again: " + browser.find_element(By.ID, "status").text[:160])

    # ------------------------------------------------- many channels: the montage
    # Six channels of a generated table (channel k: a (5 + k) Hz rhythm at
    # (k + 1) x 10 uV, with its own noise in its ring), from a second daemon.
    import math
    import random
    rng = random.Random(7)
    six = os.path.join(work, "six.tsv")
    with open(six, "w") as f:
        f.write("\t".join(["sample"] + [f"{side}{k}" for k in range(1, 7) for side in ("inner", "outer")]) + "\n")
        for i in range(40 * FS):
            row = [str(i)]
            for k in range(1, 7):
                noise = rng.gauss(0, 5e-6)
                row += [f"{(k * 1e-5) * math.sin(2 * math.pi * (4 + k) * i / FS) + noise:.9g}", f"{noise:.9g}"]
            f.write("\t".join(row) + "\n")
    port6, meta6, web6 = free_ports(3)
    config6 = os.path.join(work, "six.toml")
    with open(config6, "w") as f:
        f.write(f'[source]\ntype = "replay"\nfile = "{six}"\nfs = {FS}\n'
                + "".join(f'[[channel]]\nlabel = "E{k}"\nsignal = "inner{k}"\nreference = "outer{k}"\n' for k in range(1, 7))
                + f'[stream]\nport = {port6}\nmetadata_port = {meta6}\n[web]\nenabled = true\nport = {web6}\n')
    daemon6 = subprocess.Popen([DNFKITD, "--config", config6], stdout=open(log + ".six", "w"), stderr=subprocess.STDOUT)
    children.append(daemon6)
    def listening(p):
        try:
            socket.create_connection(("127.0.0.1", p), timeout=1).close()
            return True
        except OSError:
            return False
    check(wait_for(lambda: listening(web6), 10), "the six-channel daemon serves its view")
    browser.get(f"http://127.0.0.1:{web6}/")
    montage = wait_for(lambda: (lambda m: m if m and m["rows"] else None)(
        browser.execute_script("return window.dnfkitView.montage()")), 10)
    time.sleep(3)
    montage = browser.execute_script("return window.dnfkitView.montage()")
    labels = [f"E{k}" for k in range(1, 7)]
    check(montage is not None and montage["ticks"] == labels,
          f"six channels: the montage is on, one band per channel named from the top ({montage and montage['ticks']})")
    if montage:
        columns = montage["labels"][1:]
        check(columns == [f"{c} {kind}" for c in labels for kind in ("inner signal", "cleaned")],
              f"each band the channel's inner signal beneath its cleaned output ({columns})")
        def band(column):  # the column's values, about its band's centre
            centre = 5 - columns.index(column) // 2
            return [r[1 + columns.index(column)] - centre for r in montage["rows"] if r[1 + columns.index(column)] is not None]
        centred = all(band(f"{c} cleaned") and abs(sorted(band(f"{c} cleaned"))[len(band(f"{c} cleaned")) // 2]) < 0.2
                      for c in labels)
        check(centred and len(set(montage["gains"])) == 1 and montage["range"][1] - montage["range"][0] > 9.9,
              f"every band drawn about its place on one time axis, at one shared scale ({montage['gains']})")
        browser.execute_script("const s = document.getElementById('montage-scale'); s.value = 'each';"
                               "s.dispatchEvent(new Event('change'));")
        time.sleep(0.6)
        each = browser.execute_script("return window.dnfkitView.montage()")
        check(len(set(round(g, 12) for g in each["gains"])) == 6 and each["gains"][0] > each["gains"][5],
              f"'each channel': every channel at its own scale, the quiet one larger ({each['gains']})")
    browser.execute_script("const s = document.getElementById('montage-scale'); s.value = 'shared';"
                           "s.dispatchEvent(new Event('change')); window.scrollTo(0, 0);")
    browser.set_window_size(1400, 560)
    time.sleep(0.8)
    browser.save_screenshot(SCREENSHOT.replace(".png", "-montage.png"))
    # From a 13-inch laptop to a wall screen: the montage fits the height, nothing runs off the side.
    for size in ((1280, 720), (3840, 2160)):
        browser.set_window_size(*size)
        time.sleep(0.8)
        fit = browser.execute_script("return [window.dnfkitView.montage().height, window.innerHeight,"
                                     " document.documentElement.scrollWidth, window.innerWidth]")
        check(300 <= fit[0] <= 0.8 * fit[1] + 1 and fit[2] <= fit[3], f"{size[0]}x{size[1]}: the montage {fit[0]} px high "
              f"in {fit[1]}, the page {fit[2]} px wide in {fit[3]}")
    browser.set_window_size(1400, 820)
    daemon6.send_signal(signal.SIGTERM)
    daemon6.wait(timeout=15)
    browser.quit()
finally:
    daemon.send_signal(signal.SIGTERM)
    try:
        daemon.wait(timeout=15)
    except subprocess.TimeoutExpired:
        daemon.kill()
    check(daemon.returncode == 0, f"dnfkitd stops cleanly ({daemon.returncode})")
    print(open(log).read()[-2000:])
    cleanup()
check.finish()
