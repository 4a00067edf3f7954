#!/usr/bin/python3
"""Runs every ```sh and ```python block of docs/*.md, as a reader would paste it.

    run_doc_examples.py --root SRC --dnfkit DNFKIT --dnfkitd DNFKITD --emulator EMU [--python-dir BUILD/python]
                        [--only PAGE/NAME ...]

Each such block follows an HTML comment `<!-- example: NAME -->` (a block
without one fails the test: give it a name and a row in CASES, or make it a
```text block if it is a synopsis rather than a command). Each runs in an
empty temporary folder laid out like the repository after the build, as
run_examples.py lays it out for README.md (build/tools/dnfkit, ...,
daemon/example.toml with free ports instead of 5555/5556, the block's text
changed to match), with `dnfkit`, `dnfkitd`, `attys-emulator` and `python3`
(this Python, which has the package's numpy and MNE) first on PATH.

CASES says per block what a reader would already have (the files it names,
made first with `dnfkit sim` or written here), what runs before it (an
emulator and a daemon for a client) and after it, and what it must leave:
files, text in its output, and checks of its own. A block fails when it
exits non-zero, takes over 90 s or leaves less. Commands that run until
SIGTERM are run under `timeout --preserve-status -s TERM` (their exit status
after SIGTERM must be 0). Commands that need what a test machine lacks are
run with stand-ins on PATH that record each call: `sudo` (runs the command
with every absolute path moved under a scratch root) and `systemctl`, and
GNU parallel's `parallel` where GNU parallel is absent (it runs the jobs
here, one after another; where GNU parallel is present, it runs, with
`-S :`, this machine, for the block's ssh hosts). Every stand-in is named
in the output. Without the Python package the blocks that need it are
skipped with the reason (as is docs/python.md's MNE block without MNE);
every other one must run.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_examples import build_arguments, lay_out, run_script  # noqa: E402  (the README's runner: the same layout)

TIMEOUT = 90


@dataclasses.dataclass
class Case:
    make: list = dataclasses.field(default_factory=list)  # ("sim", FILE, [flags]) | ("relabel", FILE, {old: new}) | ("toml-block", FILE) | ("bids-study", FOLDER)
    prologue: str = ""  # bash, before the block (5555/5556 rewritten as in the block)
    epilogue: str = ""  # bash, after it
    files: list = dataclasses.field(default_factory=list)  # must exist afterwards, not empty (a trailing / : a folder)
    text: list = dataclasses.field(default_factory=list)  # each must be in the output
    check: Callable | None = None  # check(ctx) -> [problems]
    until_sigterm: dict = dataclasses.field(default_factory=dict)  # a line's start -> seconds before SIGTERM
    stubs: list = dataclasses.field(default_factory=list)  # "sudo", "systemctl", "parallel"
    env: dict = dataclasses.field(default_factory=dict)
    python: bool = False  # needs the Python package (skipped without it)
    modules: list = dataclasses.field(default_factory=list)  # Python modules it needs (skipped without them)
    label: str = ""  # tells several cases of one block apart


@dataclasses.dataclass
class Context:
    work: Path
    output: str
    calls: list[str]
    fakeroot: Path
    dnfkitd: str


# ------------------------------------------------------------------ checks

def values_look_measured(values: list[float]) -> list[str]:
    """Frames read at the wrong offset show as denormals (a counter read as a
    double: 7.7e-321) or absurd magnitudes; EEG in volts and a 0/1 trigger do not."""
    bad = [v for v in values if not math.isfinite(v) or abs(v) > 1.0 or (v != 0.0 and abs(v) < 1e-200)]
    return [f"frame values {values} are not EEG in volts and a trigger (misaligned?)"] if bad else []


def check_try_it(ctx: Context) -> list[str]:
    m = re.search(r"(?m)^\(([^()]*)\)$", ctx.output)  # print(struct.unpack('<2d', ...)): (Cz, din)
    if not m:
        return ["no frame '(VALUE, VALUE)' printed"]
    try:
        return values_look_measured([float(x) for x in m.group(1).split(",")])
    except ValueError:
        return [f"the frame {m.group(0)!r} is not two numbers"]


def check_tcp(counter: bool) -> Callable[[Context], list[str]]:
    def check(ctx: Context) -> list[str]:
        m = re.search(r"(?m)^250 2 (None|\d+) \(([^()]*)\)$", ctx.output)
        if not m:
            return ["no line 'FS N SAMPLE (VALUES)' with fs 250 and 2 values (Cz, din)"]
        problems = values_look_measured([float(x) for x in m.group(2).split(",")])
        if counter and m.group(1) == "None":
            problems.append("counter = true, but the snippet read no sample counter")
        if not counter and m.group(1) != "None":
            problems.append("counter = false, but the snippet read a sample counter")
        if counter and m.group(1) != "None" and not 250 <= int(m.group(1)) < 250 * 60:
            problems.append(f"sample counter {m.group(1)}: not the last of one second's frames")
        return problems
    return check


def check_many_channels(ctx: Context) -> list[str]:
    header = (ctx.work / "all.tsv").open().readline().split()
    want = ["time", "inner1", "inner1_dnf", "inner1_lms", "inner1_reference", "inner2", "inner2_dnf", "trigger"]
    return [] if all(c in header for c in want) else [f"all.tsv's columns {header}, expected {want} among them"]


def check_batch(ctx: Context) -> list[str]:
    problems = []
    n = ctx.output.count("data/a.tsv -> out/a.tsv")
    if n != 2:
        problems.append(f"data/a.tsv cleaned {n} times, expected 2 (parallel, then the Slurm task 0)")
    stubbed = [c for c in ctx.calls if c.startswith("parallel ")]
    if stubbed and stubbed != ["parallel -S host1,host2 --workdir . dnfkit clean {} -o out/{/.}.tsv --fs 250"]:
        problems.append(f"parallel called as {stubbed}")
    return problems


def check_systemd(ctx: Context) -> list[str]:
    problems = []
    want = ["sudo cp daemon/dnfkitd.service /etc/systemd/system/",
            "sudo mkdir -p /etc/dnfkit /var/lib/dnfkit",
            "sudo cp my.toml /etc/dnfkit/dnfkitd.toml",
            "sudo systemctl daemon-reload", "systemctl daemon-reload",
            "sudo systemctl enable --now dnfkitd", "systemctl enable --now dnfkitd"]
    if ctx.calls != want:
        problems.append(f"calls {ctx.calls}, expected {want}")
    unit = ctx.fakeroot / "etc/systemd/system/dnfkitd.service"
    toml = ctx.fakeroot / "etc/dnfkit/dnfkitd.toml"
    if not unit.is_file() or unit.read_bytes() != (ctx.work / "daemon/dnfkitd.service").read_bytes():
        problems.append("daemon/dnfkitd.service was not installed as /etc/systemd/system/dnfkitd.service")
        return problems
    if not toml.is_file() or toml.read_bytes() != (ctx.work / "my.toml").read_bytes():
        problems.append("my.toml was not installed as /etc/dnfkit/dnfkitd.toml")
    if not (ctx.fakeroot / "var/lib/dnfkit").is_dir():
        problems.append("/var/lib/dnfkit was not made")
    # The unit runs the installed configuration, and the daemon accepts its command line.
    m = re.search(r"(?m)^ExecStart=(\S+) (.*)$", unit.read_text())
    if not m or m.group(2).split() != ["--config", "/etc/dnfkit/dnfkitd.toml"]:
        problems.append(f"the unit's ExecStart is {m.group(0) if m else None!r}, not dnfkitd --config "
                        "/etc/dnfkit/dnfkitd.toml, the file the block installs")
        return problems
    check = subprocess.run([ctx.dnfkitd, "--check", "--config", str(toml)], capture_output=True, text=True)
    print(f"  the unit's command, with --check: {check.stdout.strip()} (exit {check.returncode})")
    if check.returncode != 0:
        problems.append(f"dnfkitd --check --config /etc/dnfkit/dnfkitd.toml: exit {check.returncode}: {check.stderr}")
    analyze = shutil.which("systemd-analyze")
    if not analyze:
        print("  SKIP systemd-analyze verify: systemd-analyze is not installed here")
        return problems
    # The binary as installed (/usr/local/bin) is not here: verify the unit with this build's.
    local = ctx.work.parent / "dnfkitd.service"
    local.write_text(unit.read_text().replace(f"ExecStart={m.group(1)} --config /etc/dnfkit/dnfkitd.toml",
                                              f"ExecStart={os.path.abspath(ctx.dnfkitd)} --config {toml}"))
    done = subprocess.run([analyze, "verify", str(local)], capture_output=True, text=True, timeout=60)
    said = [line for line in (done.stdout + done.stderr).splitlines() if "dnfkitd.service" in line]
    print(f"  systemd-analyze verify: exit {done.returncode}{': ' + '; '.join(said) if said else ', no remarks'}")
    if done.returncode != 0 or said:
        problems.append(f"systemd-analyze verify dnfkitd.service: exit {done.returncode}: {said}")
    return problems


# ------------------------------------------------------------------ the blocks

EMULATOR = 'attys-emulator --link "$PWD/attys" & sleep 1\nsed "s|/dev/rfcomm0|$PWD/attys|" daemon/example.toml > my.toml\n'
DAEMON = (EMULATOR + "dnfkitd --config my.toml &\n"
          "for i in $(seq 100); do (exec 3<>/dev/tcp/127.0.0.1/5556) 2>/dev/null && break; sleep 0.1; done\n")


def tcp_case(counter: bool) -> Case:
    toggle = "sed -i 's/^counter = false/counter = true/' my.toml\n" if counter else ""
    return Case(prologue=DAEMON.replace("dnfkitd --config", toggle + "dnfkitd --config"), epilogue="kill %2 %1\n",
                check=check_tcp(counter), label=f"counter = {'true' if counter else 'false'}")


CASES: dict[str, list[Case]] = {
    "analysis/analysis": [Case(
        make=[("sim", "s1.tsv", ["--seconds", "60", "--seed", "1"]), ("sim", "s2.tsv", ["--seconds", "60", "--seed", "2"])],
        files=["s1-clean.tsv", "s2-clean.tsv", "psd.tsv", "p300.json", "report/index.html"],
        text=["paired tests", "wrote report/index.html"])],
    "cleaning/cleaning": [Case(
        make=[("sim", "subject1.tsv", ["--seconds", "30"]), ("sim", "rec.bdf", ["--electrodes", "2", "--seconds", "30"]),
              ("sim", "data/a.tsv", ["--seconds", "30", "--seed", "1"]),
              ("sim", "data/b.tsv", ["--seconds", "30", "--seed", "2"]),
              ("sim", "data/c.tsv", ["--seconds", "30", "--seed", "3"])],
        files=["subject1-clean.tsv", "rec-clean.edf", "cleaned/a.tsv", "cleaned/b.tsv", "cleaned/c.tsv"],
        text=["rec.bdf -> rec-clean.edf"])],
    "cleaning/many-channels": [Case(
        make=[("toml-block", "cap.toml")],
        files=["cap.edf", "all.tsv", "per/cap.E1.tsv", "per/cap.E2.tsv", "chains.toml", "e2.tsv"],
        text=["2 channels in one pass", "cap.edf -> e2.tsv"], check=check_many_channels)],
    "cleaning/batch": [Case(
        make=[("sim", "data/a.tsv", ["--seconds", "20", "--seed", "1"]),
              ("sim", "data/b.tsv", ["--seconds", "20", "--seed", "2"]),
              ("sim", "data/c.tsv", ["--seconds", "20", "--seed", "3"])],
        stubs=["parallel"], env={"SLURM_ARRAY_TASK_ID": "0"},
        files=["out/a.tsv", "out/b.tsv", "out/c.tsv"], check=check_batch)],
    "bids/bids": [Case(
        make=[("bids-study", "raw"), ("toml-block", "study.toml")],
        files=["derivatives/dnfkit/dataset_description.json", "derivatives/dnfkit/code/dnfkit/study.toml",
               "derivatives/dnfkit/sub-03/eeg/sub-03_task-oddball_desc-dnfkit_eeg.vhdr"],
        text=["5 of 5 cleaned, 0 skipped, 0 failed", "0 of 5 cleaned, 5 skipped, 0 failed",
              "sub-02/ses-1/eeg/sub-02_ses-1_task-oddball_eeg.edf"])],
    "bids/bids-dask": [Case(python=True, modules=["distributed"], make=[("bids-study", "raw"), ("toml-block", "study.toml")],
                            files=["derivatives/dnfkit/dataset_description.json"], text=["5 cleaned, 0 skipped"])],
    "bids/bids-slurm": [Case(make=[("bids-study", "raw"), ("toml-block", "study.toml")], env={"SLURM_ARRAY_TASK_ID": "1"},
                             files=["derivatives/dnfkit/sub-02/ses-2/eeg/sub-02_ses-2_task-oddball_desc-dnfkit_summary.json"],
                             text=["2 of 2 cleaned, 0 skipped, 0 failed"])],
    "closed-loop/robot": [Case(
        files=["robot/trajectory.png", "robot/error.png", "trial.csv"],
        text=["learner cldl, seed 1", '"learner":"fcl"', "10/10"])],
    "daemon/dnfkitd": [Case(
        prologue=EMULATOR, until_sigterm={"dnfkitd --config my.toml ": 4},
        files=["my.toml", "recording.bdf"], text=["dnfkitd: stopped", "configuration OK", "stream.counter"])],
    "daemon/try-it": [Case(files=["my.toml", "recording.bdf"], check=check_try_it)],
    "daemon/tcp": [tcp_case(False), tcp_case(True)],
    "daemon/systemd": [Case(prologue='sed "s|/dev/rfcomm0|$PWD/attys|" daemon/example.toml > my.toml\n',
                            stubs=["sudo", "systemctl"], check=check_systemd)],
    "python/mne": [Case(python=True, modules=["mne", "matplotlib"], make=[("sim", "recording.edf", ["--seconds", "30"]),
                              ("relabel", "recording.edf", {"inner": "Cz", "outer": "Ring"})],
                        )],  # exit 0: it has no output of its own
    "python/numpy": [Case(python=True, make=[("sim", "subject1.edf", ["--seconds", "30"])], text=["Do-no-harm guard:"])],
    "python/install": [Case(python=True, text=["Help on function clean in module dnfkit"])],
}


# ------------------------------------------------------------------ the runner

def blocks(page: Path) -> tuple[list[tuple[str, str, str, int]], list[str]]:
    """[(name, lang, body, offset)] of the named blocks, and the unnamed ```sh/```python blocks' first lines."""
    text = page.read_text()
    named, unnamed = [], []
    for m in re.finditer(r"(?m)^```(\w*)\n(.*?)\n```", text, flags=re.S):
        if m.group(1) not in ("sh", "python"):
            continue
        before = re.search(r"<!--\s*example:\s*([\w-]+)\s*-->\s*\n$", text[:m.start()])
        if before:
            named.append((before.group(1), m.group(1), m.group(2), m.start()))
        else:
            unnamed.append(f"{page.name}:{text[:m.start()].count(chr(10)) + 1}: {m.group(2).splitlines()[0]}")
    return named, unnamed


def toml_before(page: Path, offset: int) -> str:
    found = re.findall(r"(?m)^```toml\n(.*?)\n```", page.read_text()[:offset], flags=re.S)
    if not found:
        raise SystemExit(f"{page}: no ```toml block before the example")
    return found[-1] + "\n"


def relabel_edf(path: Path, labels: dict[str, str]) -> None:
    """Renames EDF channels in place (the 16-byte label fields of the header)."""
    data = bytearray(path.read_bytes())
    for i in range(int(data[252:256])):
        field = slice(256 + 16 * i, 256 + 16 * (i + 1))
        new = labels.get(data[field].decode("ascii").strip())
        if new:
            data[field] = new.ljust(16).encode("ascii")
    path.write_bytes(bytes(data))


STUBS = {
    "sudo": r'''#!/bin/bash
# Stand-in for sudo: records the call, then runs it with every absolute path under $DOCS_FAKEROOT.
echo "sudo $*" >> "$DOCS_CALLS"
args=()
for a in "$@"; do case "$a" in /*) args+=("$DOCS_FAKEROOT$a");; *) args+=("$a");; esac; done
exec "${args[@]}"
''',
    "systemctl": '#!/bin/bash\n# Stand-in for systemctl: records the call.\necho "systemctl $*" >> "$DOCS_CALLS"\n',
    "parallel": '''#!PYTHON
"""Stand-in for GNU parallel (absent here): records the call, then runs each job here, one after another."""
import os, subprocess, sys
with open(os.environ["DOCS_CALLS"], "a") as log:
    print("parallel", *sys.argv[1:], file=log)
args = sys.argv[1:]
while args and args[0] in ("-S", "--workdir"):
    args = args[2:]
for line in sys.stdin.read().split():
    stem = os.path.splitext(os.path.basename(line))[0]
    job = [a.replace("{/.}", stem).replace("{}", line) for a in args]
    if subprocess.run(job).returncode != 0:
        sys.exit(1)
''',
}


def gnu_parallel() -> bool:
    found = shutil.which("parallel")
    if not found:
        return False
    done = subprocess.run([found, "--version"], capture_output=True, text=True, stdin=subprocess.DEVNULL)
    return "GNU parallel" in done.stdout


def run_case(page: Path, name: str, lang: str, body: str, offset: int, case: Case, root: Path,
             args: argparse.Namespace, have_python: bool) -> list[str]:
    with tempfile.TemporaryDirectory(prefix=f"dnfkit-doc-{page.stem}-{name}-") as tmp:
        scratch = Path(tmp)
        work, bin_dir, fakeroot, calls = scratch / "work", scratch / "bin", scratch / "root", scratch / "calls.log"
        work.mkdir(); bin_dir.mkdir(); calls.touch()
        for d in ("etc/systemd/system", "var/lib"):  # what sudo's commands find on any system
            (fakeroot / d).mkdir(parents=True)
        port, meta = lay_out(work, root, args, have_python)
        for prog, target in (("dnfkit", args.dnfkit), ("dnfkitd", args.dnfkitd), ("attys-emulator", args.emulator)):
            os.symlink(os.path.abspath(target), bin_dir / prog)
        (bin_dir / "python3").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')  # a venv's too
        (bin_dir / "python3").chmod(0o755)
        notes = []
        for stub in case.stubs:
            if stub == "parallel" and gnu_parallel():
                body = body.replace("parallel -S host1,host2", "parallel -S :")
                notes.append("GNU parallel is installed: it runs with -S : (this machine) for -S host1,host2")
                continue
            (bin_dir / stub).write_text(STUBS[stub].replace("#!PYTHON", "#!" + sys.executable))
            (bin_dir / stub).chmod(0o755)
            notes.append(f"a stand-in {stub} records {'and runs ' if stub != 'systemctl' else ''}its calls"
                         + (" (GNU parallel is not installed)" if stub == "parallel" else ""))
        for item in case.make:
            target = work / item[1]
            target.parent.mkdir(parents=True, exist_ok=True)
            if item[0] == "sim":
                subprocess.run([args.dnfkit, "sim", "-o", item[1], *item[2]], cwd=work, check=True, capture_output=True)
            elif item[0] == "relabel":
                relabel_edf(target, item[2])
            elif item[0] == "toml-block":
                target.write_text(toml_before(page, offset))
            elif item[0] == "bids-study":  # tests/tools/bids_dataset.py's raw study: 3 subjects, 5 recordings
                sys.path.insert(0, str(root / "tests" / "tools"))
                import bids_dataset
                bids_dataset.write_dataset(str(target), seconds=20)

        def ports(text: str) -> str:
            return text.replace("5555", str(port)).replace("5556", str(meta))

        body = ports(body)
        for start, seconds in case.until_sigterm.items():
            lines = body.split("\n")
            hits = [i for i, line in enumerate(lines) if line.startswith(start)]
            if not hits:
                return [f"no line starts with {start!r}"]
            for i in hits:
                lines[i] = f"timeout --preserve-status -s TERM {seconds} {lines[i]}"
            body = "\n".join(lines)
            notes.append(f"'{start.strip()}' runs until SIGTERM: sent after {seconds} s")
        if lang == "python":
            (work / "example.py").write_text(body + "\n")
            body = "python3 example.py"
        # Background jobs (the emulator, the daemon) end with the script, however it ends.
        script = ("set -e\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n" + ports(case.prologue) + "\n"
                  + body + "\n" + ports(case.epilogue) + "\n")
        (scratch / "example.sh").write_text(script)
        env = dict(os.environ, MPLBACKEND="Agg", PATH=f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
                   DOCS_CALLS=str(calls), DOCS_FAKEROOT=str(fakeroot), **case.env)
        if have_python:
            env["PYTHONPATH"] = str(work / "build" / "python")
        output, rc = run_script(["bash", str(scratch / "example.sh")], work, env, TIMEOUT)
        problems = [] if rc == 0 else [f"exit {rc}"]
        for f in case.files:
            p = work / f
            if not p.is_file() or p.stat().st_size == 0:
                problems.append(f"{f}: missing or empty")
        problems += [f"the output holds no {t!r}" for t in case.text if t not in output]
        if case.check and rc == 0:
            ctx = Context(work, output, calls.read_text().splitlines(), fakeroot, args.dnfkitd)
            problems += case.check(ctx)
        for note in notes:
            print(f"  {note}")
        if problems:
            print(f"--- {page.name} {name}: " + "; ".join(problems) + "\n" + output[-3000:])
        return problems


def main() -> int:
    p = build_arguments(__doc__.split("\n")[0])
    p.add_argument("--only", nargs="*", help="PAGE/NAME of the blocks to run (default: all)")
    args = p.parse_args()
    root = Path(args.root)
    have_python = bool(args.python_dir) and (Path(args.python_dir) / "dnfkit").is_dir()
    failures, seen, count = [], [], 0
    for page in sorted((root / "docs").glob("*.md")):
        named, unnamed = blocks(page)
        failures += [f"{u}: a ```sh/```python block without <!-- example: NAME --> before it" for u in unnamed]
        for name, lang, body, offset in named:
            key = f"{page.stem}/{name}"
            if key in seen:
                failures.append(f"{key}: two blocks of that name")
            seen.append(key)
            if key not in CASES:
                failures.append(f"{key}: no row in CASES")
                continue
            if args.only and key not in args.only:
                continue
            for case in CASES[key]:
                title = key + (f" ({case.label})" if case.label else "")
                if case.python and not have_python:
                    print(f"SKIP {title}: no Python package (give --python-dir; the build has DNFKIT_BUILD_PYTHON off)")
                    continue
                absent = [m for m in case.modules if importlib.util.find_spec(m) is None]
                if absent:
                    print(f"SKIP {title}: {sys.executable} has no {', '.join(absent)}")
                    continue
                count += 1
                problems = run_case(page, name, lang, body, offset, case, root, args, have_python)
                print(f"{'ok' if not problems else 'FAIL'}: {title}")
                if problems:
                    failures.append(title)
    failures += [f"{k}: in CASES, but no docs/ block has that name" for k in CASES if k not in seen]
    print(f"run_doc_examples: {len(seen)} blocks, {count} runs: {'OK' if not failures else 'FAILED: ' + '; '.join(failures)}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
