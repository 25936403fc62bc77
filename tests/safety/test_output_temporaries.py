"""Temporaries beside an output, left by a killed writer, are swept by the next run of it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cutpipe.core.tmpfiles import sweep_own_temporaries

ROOT = Path(__file__).resolve().parents[2]


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def leftovers(folder: Path, name: str) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(f".{name}."))


def plant(folder: Path, name: str) -> None:
    """What a SIGKILLed writer of ``name`` leaves: every temporary name, of a dead pid."""
    pid = dead_pid()
    (folder / f".{name}.{pid}-0123abcd.tmp").mkdir()
    (folder / f".{name}.old-{pid}-0123abcd").mkdir()
    (folder / f".{name}.tmp-{pid}-0123abcd").mkdir()  # an earlier export's name
    (folder / f".{name}.{pid}-89abcdef.tmp").write_text("half a file")


def test_only_dead_writers_temporaries_of_that_name_are_swept(tmp_path):
    plant(tmp_path, "out")
    live = tmp_path / f".out.{os.getpid()}-0123abcd.tmp"
    live.mkdir()
    others = [tmp_path / ".other.1-0123abcd.tmp", tmp_path / ".out.tmp", tmp_path / "out"]
    for p in others:
        p.write_text("keep")
    assert len(sweep_own_temporaries(tmp_path / "out")) == 4
    assert leftovers(tmp_path, "out") == [live.name, ".out.tmp"]
    assert all(p.exists() for p in others)


@pytest.mark.parametrize("command", ["export", "report", "view", "rollout"])
def test_the_next_run_sweeps_what_a_killed_one_left(cli, small_store, tmp_path, command):
    out = tmp_path / {"view": "v.rrd", "rollout": "r.parquet"}.get(command, "out")
    plant(tmp_path, out.name)
    skill, demo = small_store["skill"].path, small_store["demo"].path
    args = {
        "export": ["export", "lerobot", demo, "--out", out, "--no-videos", "-q"],
        "report": ["report", demo, "-o", out],
        "view": ["view", demo, "-o", out],
        "rollout": ["rollout", skill, "--out", out],
    }[command]
    r = cli(*args)
    assert r.code == 0, r
    assert leftovers(tmp_path, out.name) == []


def test_sigkill_of_export_leaves_nothing_after_the_next_export(small_store, tmp_path, cli):
    out = tmp_path / "ds"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
    args = [sys.executable, "-m", "cutpipe.cli.main", "export", "lerobot"]
    args += [str(small_store["aligned_set"].path), "--out", str(out), "-q"]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not leftovers(tmp_path, "ds") and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    if proc.poll() is not None:
        pytest.skip("the export finished before it could be killed")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert leftovers(tmp_path, "ds")  # what a kill leaves ...
    r = cli("export", "lerobot", small_store["aligned_set"].path, "--out", out, "-q")
    assert r.code == 0, r
    assert leftovers(tmp_path, "ds") == []  # ... is gone after the next export
