"""dnfkit.bids.clean_dataset: the same bytes as `dnfkit bids`, here or on a Dask cluster of
worker processes (a LocalCluster); a failed recording stops nothing and is raised at the end."""

import os
import sys
from pathlib import Path

import pytest

import dnfkit.bids

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from bids_dataset import CONFIG, write_dataset  # noqa: E402


def tree(root):
    """Every file under root: its bytes, by its path in root."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def study(tmp_path_factory, tool):
    root = tmp_path_factory.mktemp("study")
    recordings = write_dataset(str(root / "raw"), seconds=20)
    (root / "study.toml").write_text(CONFIG)
    out = root / "cli"
    import subprocess
    done = subprocess.run([tool, "bids", str(root / "raw"), str(out), "--config", str(root / "study.toml")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return root, recordings


def test_lists_what_the_command_cleans(study, tool):
    root, recordings = study
    assert dnfkit.bids.list_recordings(str(root / "raw"), str(root / "study.toml"), executable=tool) == recordings
    assert dnfkit.bids.list_recordings(str(root / "raw"), str(root / "study.toml"), participant_label=["02"],
                                       executable=tool) == recordings[1:3]


def test_here_writes_the_commands_bytes(study, tool):
    root, recordings = study
    summary = dnfkit.bids.clean_dataset(str(root / "raw"), str(root / "here"), str(root / "study.toml"),
                                        executable=tool, progress=False)
    assert summary["cleaned"] == len(recordings) and summary["failed"] == []
    assert tree(root / "here") == tree(root / "cli")
    again = dnfkit.bids.clean_dataset(str(root / "raw"), str(root / "here"), str(root / "study.toml"),
                                      executable=tool, progress=False)
    assert again["skipped"] == len(recordings) and again["cleaned"] == 0


def test_a_cluster_of_processes_writes_the_commands_bytes(study, tool):
    distributed = pytest.importorskip("distributed")
    root, recordings = study
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        summary = dnfkit.bids.clean_dataset(str(root / "raw"), str(root / "cluster"), str(root / "study.toml"),
                                            client=client, executable=tool, progress=False)
        workers = {w for w in client.run(os.getpid).values()}
    assert len(workers) == 2 and os.getpid() not in workers
    assert summary["cleaned"] == len(recordings)
    assert [r["recording"] for r in summary["recordings"]] == recordings
    assert tree(root / "cluster") == tree(root / "cli")


def test_a_failed_recording_is_raised_after_the_others(study, tool, tmp_path):
    root, recordings = study
    import shutil
    shutil.copytree(root / "raw", tmp_path / "raw")
    (tmp_path / "raw" / recordings[0]).write_bytes(b"0       not an EDF")
    with pytest.raises(RuntimeError, match=recordings[0].replace(".", r"\.")):
        dnfkit.bids.clean_dataset(str(tmp_path / "raw"), str(tmp_path / "out"), str(root / "study.toml"),
                                  executable=tool, progress=False)
    done = sorted(str(p.relative_to(tmp_path / "out")) for p in (tmp_path / "out").rglob("*_summary.json"))
    assert len(done) == len(recordings) - 1
