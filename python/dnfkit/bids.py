"""A BIDS study cleaned on this machine or on a Dask cluster: :func:`clean_dataset`.

Each recording is one task: ``dnfkit bids RAW OUT --config F --recording PATH`` of the
``dnfkit`` command line, which writes the recording's derivatives and the dataset's own files
(each only where its bytes change). So the bytes written are the same as the command's, whatever
runs the tasks: this process one after another, or the workers of a ``distributed.Client``
(a LocalCluster, or dask-jobqueue's SLURMCluster on a cluster; docs/bids.md). The settings are
read here once and shipped to the workers with the tasks' first call (``Client.scatter``); the
raw and derivatives folders must be reachable by the workers under the same paths (a shared
file system, as on every Slurm cluster).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from typing import Any, Dict, List, Optional, Sequence


def _executable(executable: Optional[str]) -> str:
    path = executable or os.environ.get("DNFKIT_TOOL") or shutil.which("dnfkit")
    if not path:
        raise FileNotFoundError("the dnfkit command line was not found: pass executable= or put it on PATH")
    return path


def _filters(participant_label, task, session) -> List[str]:
    args: List[str] = []
    for flag, value in (("--participant-label", participant_label), ("--task", task), ("--session", session)):
        if value:
            args += [flag, ",".join([value] if isinstance(value, str) else list(value))]
    return args


def _clean_recording(executable: str, raw: str, out: str, settings_name: str, settings_text: str, recording: str,
                     desc: str) -> Dict[str, Any]:
    """One task: the recording through `dnfkit bids`, with the settings written under their own name."""
    with tempfile.TemporaryDirectory(prefix="dnfkit-bids-") as folder:
        settings = os.path.join(folder, settings_name)
        with open(settings, "w", encoding="utf-8") as f:
            f.write(settings_text)
        done = subprocess.run([executable, "bids", raw, out, "--config", settings, "--recording", recording,
                               "--desc", desc, "--json"], capture_output=True, text=True)
    lines = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    if lines:  # the recording's line: its status, and what failed
        status, message = lines[-1]["status"], lines[-1]["recording"]
    else:  # the command refused to start (its settings, the folders): its message
        status, message = "failed", done.stderr.strip() or f"dnfkit bids exited {done.returncode}"
    return {"recording": recording, "status": status, "message": message}


def list_recordings(raw: str, config: str, *, participant_label=None, task=None, session=None,
                    executable: Optional[str] = None) -> List[str]:
    """The recordings `dnfkit bids` would clean: their paths in `raw`, in order."""
    done = subprocess.run([_executable(executable), "bids", raw, os.devnull, "--config", config, "--list"]
                          + _filters(participant_label, task, session), capture_output=True, text=True)
    if done.returncode != 0:
        raise ValueError(done.stderr.strip())
    return done.stdout.split()


def clean_dataset(raw: str, out: str, config: str, client: Any = None, *, participant_label=None, task=None,
                  session=None, desc: str = "dnfkit", executable: Optional[str] = None,
                  progress: bool = True) -> Dict[str, Any]:
    """Cleans the BIDS dataset `raw` into the derivatives dataset `out` with the settings file
    `config` (its ``[[channel]]`` tables choose the channels), as ``dnfkit bids`` does.

    client: a ``distributed.Client``: one task per recording on its workers; None: here, one
    recording after another. participant_label, task, session: a label or a list of them, as
    the command's filters. Prints a line per recording to stderr (progress=False: none).

    Returns ``{"cleaned": n, "skipped": k, "failed": [messages], "recordings": [...]}``; a
    failed recording does not stop the others, and RuntimeError is raised at the end if any
    failed (the messages name the file and the reason)."""
    exe = _executable(executable)
    raw, out = os.path.abspath(raw), os.path.abspath(out)
    recordings = list_recordings(raw, config, participant_label=participant_label, task=task, session=session,
                                 executable=exe)
    if not recordings:
        raise ValueError(f"{raw}: no EEG recording matches")
    with open(config, encoding="utf-8") as f:
        settings_text = f.read()
    name = os.path.basename(config)
    results: List[Dict[str, Any]] = []

    def report(result: Dict[str, Any]) -> None:
        results.append(result)
        if progress:
            print(f"{len(results)}/{len(recordings)} {result['status']}: {result['message']}", file=sys.stderr, flush=True)

    if client is None:
        for rec in recordings:
            report(_clean_recording(exe, raw, out, name, settings_text, rec, desc))
    else:
        from distributed import as_completed

        shipped = client.scatter(settings_text, broadcast=True)
        futures = [client.submit(_clean_recording, exe, raw, out, name, shipped, rec, desc, pure=False)
                   for rec in recordings]
        for future in as_completed(futures):
            report(future.result())
    order = {rec: k for k, rec in enumerate(recordings)}
    results.sort(key=lambda r: order[r["recording"]])
    summary = {"cleaned": sum(r["status"] == "cleaned" for r in results),
               "skipped": sum(r["status"] == "skipped" for r in results),
               "failed": [r["message"] for r in results if r["status"] == "failed"],
               "recordings": results}
    if progress:
        print(f"{summary['cleaned']} of {len(recordings)} cleaned, {summary['skipped']} skipped, "
              f"{len(summary['failed'])} failed", file=sys.stderr, flush=True)
    if summary["failed"]:
        raise RuntimeError(f"{len(summary['failed'])} of {len(recordings)} recordings failed:\n  "
                           + "\n  ".join(summary["failed"]))
    return summary


__all__: Sequence[str] = ("clean_dataset", "list_recordings")
