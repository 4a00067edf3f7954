#!/usr/bin/python3
"""Runs every example of README.md, as a reader would paste it.

    run_examples.py --root SRC --dnfkit DNFKIT --dnfkitd DNFKITD --emulator EMU [--python-dir BUILD/python]

An example is a fenced block right after an HTML comment `<!-- example: NAME -->`
(```sh blocks run with bash, ```python blocks with this Python). Each runs
in an empty temporary folder laid out like the repository after the build:
`build/tools/dnfkit`, `build/tools/attys-emulator`, `build/daemon/dnfkitd`
and `build/python` are links to the build's, `daemon/example.toml` is a copy
(with free ports instead of 5555/5556, and the example's text changed to
match, so that it never meets another daemon), `daemon/dnfkitd.service` too, and the data an example says
it takes from an earlier one (`rec.edf from the first example`) is made by
`dnfkit sim` first. Each must exit 0 within 90 s and leave what it promises
(EXPECTED below). Without the Python package the python example is skipped
with the reason; every other one must run.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

# name: (files that must exist afterwards, text the output must hold)
EXPECTED = {
    "clean": (["clean.edf", "clean.tsv", "chain.toml", "again.tsv", "rec-60hz.tsv"], "settings and weights from chain.toml"),
    "daemon": (["my.toml", "recording.bdf"], "("),
    "report": (["p300.json", "report/index.html"], "paired tests"),
    "python": (["psd.png"], "inner_dnf"),
}


def examples(readme: Path) -> list[tuple[str, str, str]]:
    text = readme.read_text()
    found = re.findall(r"<!--\s*example:\s*([\w-]+)\s*-->\s*\n```(\w+)\n(.*?)\n```", text, flags=re.S)
    return [(name, lang, body) for name, lang, body in found]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_ports() -> tuple[int, int]:
    """Two distinct free ports, for [stream] port and metadata_port."""
    port, meta = free_port(), free_port()
    while meta == port:
        meta = free_port()
    return port, meta


def lay_out(work: Path, root: Path, args: argparse.Namespace, have_python: bool) -> tuple[int, int]:
    """The repository's layout after the build in `work` (links to the build's
    programs and package, daemon/example.toml with free ports, the unit file);
    returns the ports that stand for 5555 and 5556."""
    (work / "build" / "tools").mkdir(parents=True)
    (work / "build" / "daemon").mkdir()
    (work / "daemon").mkdir()
    os.symlink(os.path.abspath(args.dnfkit), work / "build" / "tools" / "dnfkit")
    os.symlink(os.path.abspath(args.emulator), work / "build" / "tools" / "attys-emulator")
    os.symlink(os.path.abspath(args.dnfkitd), work / "build" / "daemon" / "dnfkitd")
    if have_python:
        os.symlink(os.path.abspath(args.python_dir), work / "build" / "python")
    port, meta = free_ports()
    toml = (root / "daemon" / "example.toml").read_text()
    toml = re.sub(r"(?m)^port = 5555", f"port = {port}", toml)
    toml = re.sub(r"(?m)^metadata_port = 5556", f"metadata_port = {meta}", toml)
    (work / "daemon" / "example.toml").write_text(toml)
    shutil.copy(root / "daemon" / "dnfkitd.service", work / "daemon" / "dnfkitd.service")
    return port, meta


def run_script(cmd: list[str], cwd: Path, env: dict, timeout: float) -> tuple[str, int]:
    """Runs `cmd` in its own session; (output, exit status), -1 past `timeout`
    seconds. Whatever it leaves running is killed."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    try:
        output, _ = proc.communicate(timeout=timeout)
        rc = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        output, _ = proc.communicate()
        output, rc = output + f"\n(timed out after {timeout:g} s)", -1
    finally:
        try:
            os.killpg(proc.pid, 9)  # anything the example left behind
        except ProcessLookupError:
            pass
    return output, rc


def build_arguments(description: str) -> argparse.ArgumentParser:
    """The arguments of a runner of the docs' examples: the sources and the build's programs."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--root", required=True)
    p.add_argument("--dnfkit", required=True)
    p.add_argument("--dnfkitd", required=True)
    p.add_argument("--emulator", required=True)
    p.add_argument("--python-dir")
    return p


def main() -> int:
    args = build_arguments(__doc__.split("\n")[0]).parse_args()
    root = Path(args.root)
    found = examples(root / "README.md")
    names = [n for n, _, _ in found]
    failures = []
    if sorted(names) != sorted(EXPECTED):
        failures.append(f"README.md's examples are {names}, expected {sorted(EXPECTED)}")
    have_python = bool(args.python_dir) and (Path(args.python_dir) / "dnfkit").is_dir()
    for name, lang, body in found:
        if lang == "python" and not have_python:
            print(f"SKIP {name}: no Python package (give --python-dir; the build has DNFKIT_BUILD_PYTHON off)")
            continue
        with tempfile.TemporaryDirectory(prefix=f"dnfkit-example-{name}-") as tmp:
            work = Path(tmp)
            port, meta = lay_out(work, root, args, have_python)
            body = body.replace("5555", str(port)).replace("5556", str(meta))
            if "rec.edf" in body and "sim -o rec.edf" not in body:
                subprocess.run([args.dnfkit, "sim", "-o", "rec.edf", "--seconds", "120"], cwd=work, check=True,
                               capture_output=True)
            env = dict(os.environ, MPLBACKEND="Agg")
            if have_python:
                env["PYTHONPATH"] = str(work / "build" / "python")
            if lang == "sh":
                # Background jobs (the emulator, the daemon) end with the script, however it ends.
                (work / "example.sh").write_text("set -e\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n" + body + "\n")
                cmd = ["bash", "example.sh"]
            elif lang == "python":
                (work / "example.py").write_text(body + "\n")
                cmd = [sys.executable, "example.py"]
            else:
                failures.append(f"{name}: a ```{lang} block: no runner for it")
                continue
            output, rc = run_script(cmd, work, env, 90)
            files, text = EXPECTED.get(name, ([], ""))
            missing = [f for f in files if not (work / f).is_file() or (work / f).stat().st_size == 0]
            ok = rc == 0 and not missing and text in output
            print(f"{'ok' if ok else 'FAIL'}: example {name} (exit {rc})")
            if not ok:
                failures.append(name)
                print(f"--- {name}: missing {missing}, expected output to hold {text!r}\n{output[-3000:]}")
    print(f"run_examples: {len(found)} examples: {'OK' if not failures else 'FAILED ' + ', '.join(failures)}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
