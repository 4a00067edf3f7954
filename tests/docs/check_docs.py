#!/usr/bin/python3
"""The documentation cannot drift: flags, configuration keys, links and images.

    check_docs.py drift    --root SRC --dnfkit DNFKIT --dnfkitd DNFKITD [--emulator EMU]
                           [--keys-file F] [--extra-flag PROG:FLAG ...] [--extra-key table.key ...]
    check_docs.py selftest --root SRC --dnfkit DNFKIT --dnfkitd DNFKITD [--emulator EMU] [--keys-file F]
    check_docs.py figures  --root SRC --dnfkit DNFKIT --python-dir BUILD/python --datasets DIR --out DIR

The documentation is README.md and every docs/**.md; links are also checked
in the folders' own notes (dnf/, daemon/, io/, datasets/ README.md).

drift (exit 1 with one line per finding):
 (a) every flag of `dnfkit --help`, of every `dnfkit SUB --help` (and `dnfkit
     lsl list --help`), of `dnfkitd --help` (and of `attys-emulator --help`
     with --emulator) appears in the documentation as a whole token
     (`--nperseg`, not inside `--nperseg-x`); -h/--help are exempt.
 (b) every flag written for those programs in the documentation exists.
     "Written for" means: inside a code block line or an inline code span,
     after the program's name (`dnfkit`, `dnfkitd`, `attys-emulator`, any
     path ending in them) where that name is the first word of a command
     (the start of the span or line, or after `&&`, `;`, `(`, `$(`, `sudo`,
     `timeout N`, or `VAR=value` prefixes), up to the next `&&`, `;`, `)`
     or `#`. The subcommand is the next word if it is one (`dnfkit lsl
     list`). A flag on a line run by another program (`python3 script.py
     build/daemon/dnfkitd --channels 200`) is that program's, not checked.
 (c) every TOML key the programs accept (`dnfkitd --list-keys` and `dnfkit
     clean --list-keys`, one `table.key` per line; or --keys-file) is
     documented: its dotted name `table.key` appears anywhere in the
     documentation, or the bare `key` is set (`key = ...`, also commented
     out as `# key = ...`) in a ```toml block below a `[table]`,
     `[[table]]` or `[table.sub]` header of that block.
 (d) every relative link and image (`[text](path)`, `![alt](path)`) resolves
     to a file or folder of the repository, and its `#anchor`, where it has
     one and points into a Markdown file, is one of that file's headings
     (GitHub's slugs: lower case, punctuation dropped, spaces to hyphens,
     repeated headings numbered -1, -2, ...).
 --extra-flag PROG:FLAG (PROG: dnfkitd, dnfkit or `dnfkit SUB`) and
 --extra-key pretend the help or the key list has one more entry: the
 selftest uses them to prove that an undocumented flag or key fails.

selftest: runs drift as it stands (must pass), then with an undocumented
extra flag of dnfkit clean, of dnfkitd and an undocumented key (each must
fail), then on a copy of the docs with a flag that does not exist and a
broken link written in (must fail).

figures: runs docs/make_figures.py into --out (exit 77 where it skips: no
shared recordings), then checks that every image linked from README.md and
docs/ exists in the repository and is not empty, that each one the script
makes was regenerated (not empty), that every image the script makes is
linked, and that the others are listed in its PRODUCED_ELSEWHERE.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SKIP = 77
FLAG = re.compile(r"(?<![\w-])(--?[A-Za-z][\w-]*)")
PROGRAMS = ("dnfkitd", "dnfkit", "attys-emulator")


def docs_files(root: Path) -> list[Path]:
    return [root / "README.md"] + sorted((root / "docs").rglob("*.md"))


def link_files(root: Path) -> list[Path]:
    notes = [root / d / "README.md" for d in ("dnf", "daemon", "io", "datasets")]
    return docs_files(root) + [p for p in notes if p.is_file()]


def run(cmd: list[str]) -> str:
    done = subprocess.run(cmd, capture_output=True, text=True)
    return done.stdout + done.stderr


# ---------------------------------------------------------------- help texts

def help_flags(text: str) -> tuple[set[str], list[str]]:
    """The flags and the subcommands of one CLI11 --help text."""
    flags: set[str] = set()
    subs: list[str] = []
    section = ""
    for line in text.splitlines():
        if line and not line.startswith(" "):
            section = line.strip().rstrip(":")
            continue
        if section == "Options" and line.startswith("  -"):
            names = line.strip().split()[0]
            for name in names.split(","):
                if name not in ("-h", "--help"):
                    flags.add(name)
        elif section == "Subcommands" and line.startswith("  ") and line.strip():
            subs.append(line.split()[0])
    return flags, subs


def collect_help(dnfkit: str, dnfkitd: str, emulator: str | None) -> dict[str, set[str]]:
    """{"dnfkit": flags, "dnfkit clean": flags, ..., "dnfkitd": flags}."""
    out: dict[str, set[str]] = {}

    def walk(prefix: list[str], name: str):
        flags, subs = help_flags(run(prefix + ["--help"]))
        out[name] = flags
        for s in subs:
            walk(prefix + [s], f"{name} {s}")

    walk([dnfkit], "dnfkit")
    out["dnfkitd"] = help_flags(run([dnfkitd, "--help"]))[0]
    if emulator:
        out["attys-emulator"] = help_flags(run([emulator, "--help"]))[0]
    return out


# ---------------------------------------------------------------- documentation text

def code_units(text: str) -> list[str]:
    """Code block lines (continuations joined) and inline code spans."""
    units: list[str] = []
    prose: list[str] = []
    in_block = False
    pending = ""
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            in_block = not in_block
            prose.append("")
            continue
        if in_block:
            if line.rstrip().endswith("\\"):
                pending += line.rstrip()[:-1] + " "
                continue
            units.append(pending + line)
            pending = ""
        else:
            prose.append(line)
    units += [m.group(1) for m in re.finditer(r"`([^`]+)`", "\n".join(prose))]
    return units


def invocations(unit: str, programs: dict[str, set[str]]):
    """(program name with subcommand, flags written) for every command of the unit run by one of ours."""
    unit = unit.split(" #")[0] if not unit.lstrip().startswith("#") else ""
    for segment in re.split(r"&&|;|\$\(|\(|\)|\|\|", unit):
        words = segment.replace("\n", " ").split()
        while words and (re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", words[0]) or words[0] in ("sudo", "exec", "time")):
            words = words[1:]
        if len(words) >= 2 and words[0] == "timeout":
            words = words[2:]
        if not words:
            continue
        base = words[0].rsplit("/", 1)[-1]
        if base not in PROGRAMS:
            continue
        name = base
        rest = words[1:]
        while rest and f"{name} {rest[0]}" in programs:
            name = f"{name} {rest[0]}"
            rest = rest[1:]
        flags = []
        for w in rest:
            for m in FLAG.finditer(w):
                flags.append(m.group(1).split("=")[0])
        yield name, flags


def toml_keys_set(text: str) -> set[str]:
    """table.key for every `key = ` under a [table] header in ```toml blocks (commented lines too)."""
    found: set[str] = set()
    in_toml = False
    table = ""
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("```"):
            in_toml = (not in_toml) and s[3:].strip() == "toml"
            table = ""
            continue
        if not in_toml:
            continue
        s = s.lstrip("#").strip()
        m = re.match(r"^\[\[?([A-Za-z_][\w.]*)\]\]?", s)
        if m:
            table = m.group(1)
            continue
        m = re.match(r"^([A-Za-z_]\w*)\s*=", s)
        if m and table:
            found.add(f"{table}.{m.group(1)}")
            if "." in table:  # [channel.dnf] taps = ... documents dnf.taps
                found.add(f"{table.split('.', 1)[1]}.{m.group(1)}")
    return found


def slug(heading: str) -> str:
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def anchors(md: Path) -> set[str]:
    seen: dict[str, int] = {}
    out: set[str] = set()
    in_block = False
    for line in md.read_text().splitlines():
        if line.lstrip().startswith("```"):
            in_block = not in_block
            continue
        m = re.match(r"^#{1,6}\s+(.*)$", line)
        if m and not in_block:
            base = slug(m.group(1))
            n = seen.get(base, 0)
            out.add(base if n == 0 else f"{base}-{n}")
            seen[base] = n + 1
    return out


LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")


def links(md: Path) -> list[tuple[bool, str]]:
    text = md.read_text()
    # No links inside code.
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    text = re.sub(r"`[^`]*`", "", text)
    return [(m.group(1) == "!", m.group(3)) for m in LINK.finditer(text)]


# ---------------------------------------------------------------- the checks

def check_drift(root: Path, helps: dict[str, set[str]], keys: list[str]) -> list[str]:
    problems: list[str] = []
    files = docs_files(root)
    texts = {p: p.read_text() for p in files}
    everything = "\n".join(texts.values())
    # (a)
    for prog, flags in sorted(helps.items()):
        for f in sorted(flags):
            if not re.search(r"(?<![\w-])" + re.escape(f) + r"(?![\w-])", everything):
                problems.append(f"(a) {prog} {f}: in --help, documented nowhere in README.md or docs/")
    # (b)
    for p, text in texts.items():
        for unit in code_units(text):
            for prog, flags in invocations(unit, helps):
                for f in flags:
                    if f in ("-h", "--help"):
                        continue
                    if f not in helps.get(prog, set()):
                        problems.append(f"(b) {p.relative_to(root)}: `{prog} {f}` is not a flag of {prog} "
                                        f"(in: {unit.strip()[:100]})")
    # (c)
    toml_keys: set[str] = set()
    for text in texts.values():
        toml_keys |= toml_keys_set(text)
    for key in keys:
        dotted = re.search(r"(?<![\w.])" + re.escape(key) + r"(?![\w])", everything)
        if not dotted and key not in toml_keys:
            problems.append(f"(c) {key}: accepted by the configuration, documented nowhere "
                            f"(neither `{key}` nor `{key.split('.', 1)[1]} = ` under [{key.split('.')[0]}] in a toml block)")
    problems += check_links(root)
    return problems


def check_links(root: Path) -> list[str]:
    problems = []
    cache: dict[Path, set[str]] = {}
    for md in link_files(root):
        for _, target in links(md):
            if re.match(r"^[a-z]+:", target) or target.startswith("//"):
                continue  # http(s), mailto, file: outside the repository
            path, _, frag = target.partition("#")
            dest = (md.parent / path).resolve() if path else md.resolve()
            where = md.relative_to(root)
            if not dest.exists():
                problems.append(f"(d) {where}: link to {target}: {path} does not exist")
                continue
            if frag and dest.suffix == ".md":
                if dest not in cache:
                    cache[dest] = anchors(dest)
                if frag not in cache[dest]:
                    problems.append(f"(d) {where}: link to {target}: no heading #{frag} in {dest.relative_to(root)}")
    return problems


def key_list(args) -> list[str]:
    if args.keys_file:
        text = Path(args.keys_file).read_text()
    else:
        text = "\n".join(run([b, *a, "--list-keys"]) for b, a in ((args.dnfkitd, []), (args.dnfkit, ["clean"])))
    keys = sorted({l.strip() for l in text.splitlines() if re.match(r"^[a-z_]+\.[a-z_]+$", l.strip())})
    if not keys:
        sys.exit("check_docs: no TOML keys (dnfkitd --list-keys and dnfkit clean --list-keys printed none)")
    return keys + list(args.extra_key or [])


def drift(args) -> int:
    root = Path(args.root).resolve()
    helps = collect_help(args.dnfkit, args.dnfkitd, args.emulator)
    if not helps.get("dnfkit clean") or not helps.get("dnfkitd"):
        sys.exit("check_docs: could not read the --help of dnfkit clean or dnfkitd")
    for extra in args.extra_flag or []:
        prog, _, flag = extra.rpartition(":")
        helps.setdefault(prog, set()).add(flag)
    keys = key_list(args)
    problems = check_drift(root, helps, keys)
    for p in problems:
        print(p)
    n = sum(len(v) for v in helps.values())
    print(f"check_docs drift: {n} flags of {len(helps)} commands, {len(keys)} keys, "
          f"{len(link_files(root))} files: {'OK' if not problems else f'{len(problems)} problem(s)'}")
    return 1 if problems else 0


def selftest(args) -> int:
    me = [sys.executable, __file__, "drift", "--dnfkit", args.dnfkit, "--dnfkitd", args.dnfkitd]
    if args.emulator:
        me += ["--emulator", args.emulator]
    if args.keys_file:
        me += ["--keys-file", args.keys_file]
    failures = 0

    def expect(ok: bool, what: str, cmd: list[str]):
        nonlocal failures
        done = subprocess.run(cmd, capture_output=True, text=True)
        good = (done.returncode == 0) == ok
        print(f"{'ok' if good else 'FAIL'}: {what} (exit {done.returncode})")
        if not good:
            failures += 1
            print(done.stdout[-2000:] + done.stderr[-2000:])
        return done.stdout

    expect(True, "the documentation as it stands passes", me + ["--root", args.root])
    out = expect(False, "an undocumented flag of dnfkit clean fails",
                 me + ["--root", args.root, "--extra-flag", "dnfkit clean:--frobnicate-the-output"])
    if "--frobnicate-the-output" not in out:
        failures += 1
        print("FAIL: the finding does not name the flag")
    expect(False, "an undocumented flag of dnfkitd fails", me + ["--root", args.root, "--extra-flag", "dnfkitd:--undocumented"])
    expect(False, "an undocumented key fails", me + ["--root", args.root, "--extra-key", "stream.undocumented_key"])
    with tempfile.TemporaryDirectory(prefix="dnfkit-docs-selftest-") as tmp:
        copy = Path(tmp) / "src"
        copy.mkdir()
        shutil.copytree(Path(args.root) / "docs", copy / "docs")
        for d in ("dnf", "daemon", "io", "datasets", "examples", "tests", "notes"):
            src = Path(args.root) / d
            if src.exists():
                (copy / d).symlink_to(src.resolve())
        for f in ("README.md", "CMakeLists.txt"):
            shutil.copy(Path(args.root) / f, copy / f)
        page = copy / "docs" / "cleaning.md"
        original = page.read_text()
        page.write_text(original + "\n```sh\ndnfkit clean a.tsv -o b.tsv --no-such-flag\n```\n")
        expect(False, "a documented flag that does not exist fails", me + ["--root", str(copy)])
        page.write_text(original + "\nSee [nowhere](no-such-page.md) and [here](daemon.md#no-such-heading).\n")
        expect(False, "a broken link and a broken anchor fail", me + ["--root", str(copy)])
    print(f"check_docs selftest: {'OK' if not failures else f'{failures} failure(s)'}")
    return 1 if failures else 0


def figures(args) -> int:
    root = Path(args.root).resolve()
    sys.path.insert(0, str(root / "docs"))
    sys.dont_write_bytecode = True  # no __pycache__ in the source tree
    import make_figures  # noqa: E402  (the list of images and PRODUCED_ELSEWHERE)
    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, str(root / "docs" / "make_figures.py"), "--tool", args.dnfkit,
           "--python", args.python_dir, "--datasets", args.datasets, "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    print(done.stdout + done.stderr, end="")
    if done.returncode == SKIP:
        return SKIP
    if done.returncode != 0:
        print(f"check_docs figures: make_figures.py failed ({done.returncode})")
        return 1
    problems = []
    linked: set[str] = set()
    for md in docs_files(root):
        for image, target in links(md):
            if not image or re.match(r"^[a-z]+:", target):
                continue
            path = (md.parent / target.partition("#")[0]).resolve()
            name = path.name
            linked.add(name)
            where = md.relative_to(root)
            if not path.is_file() or path.stat().st_size == 0:
                problems.append(f"{where}: image {target} is missing or empty in the repository")
            if name in make_figures.PRODUCED_ELSEWHERE:
                continue
            if name not in make_figures.FIGURES:
                problems.append(f"{where}: image {target} is neither made by docs/make_figures.py nor listed "
                                "in its PRODUCED_ELSEWHERE")
            elif not (out / name).is_file() or (out / name).stat().st_size == 0:
                problems.append(f"{where}: image {target} was not regenerated into {out}")
    for name in make_figures.FIGURES:
        if name not in linked:
            problems.append(f"docs/make_figures.py makes {name}, which no page links")
    for p in problems:
        print(p)
    print(f"check_docs figures: {len(linked)} linked images: {'OK' if not problems else f'{len(problems)} problem(s)'}")
    return 1 if problems else 0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=["drift", "selftest", "figures"])
    p.add_argument("--root", default=str(Path(__file__).resolve().parents[2]))
    p.add_argument("--dnfkit", required=True)
    p.add_argument("--dnfkitd")
    p.add_argument("--emulator")
    p.add_argument("--keys-file")
    p.add_argument("--extra-flag", action="append")
    p.add_argument("--extra-key", action="append")
    p.add_argument("--python-dir")
    p.add_argument("--datasets")
    p.add_argument("--out")
    args = p.parse_args()
    if args.what in ("drift", "selftest") and not args.dnfkitd:
        p.error("--dnfkitd is required")
    if args.what == "figures" and not (args.python_dir and args.datasets and args.out):
        p.error("figures needs --python-dir, --datasets and --out")
    return {"drift": drift, "selftest": selftest, "figures": figures}[args.what](args)


if __name__ == "__main__":
    sys.exit(main())
