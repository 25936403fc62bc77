"""Detection workers import only the detector, die with their parent, leave no process behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from cutpipe.ingest import detect_pool, worker


def test_workers_import_only_the_detector() -> None:
    import sklearn  # noqa: F401  the parent has heavy modules loaded; the workers must not

    pool, _ = detect_pool.start_pool(1)
    try:
        mods = set(pool.submit(worker.loaded_modules).result(timeout=60))
    finally:
        pool.shutdown()
    assert {"cv2", "numpy", "cutpipe"} <= mods
    heavy = {"typer", "rich", "sklearn", "matplotlib", "pinocchio", "pyarrow", "mcap", "rosbags"}
    assert not mods & heavy, mods & heavy


def test_choose_workers_starts_a_pool_only_when_it_pays() -> None:
    s = detect_pool.WORKER_START_S
    assert detect_pool.choose_workers(0.01, 20, 8) == 1  # 0.2 s of work: inline
    assert detect_pool.choose_workers(0.05, 10_000, 2) == 2
    assert detect_pool.choose_workers(0.05, None, 4) == 4
    assert detect_pool.choose_workers(1.0, 10, 1) == 1
    # at the break-even: 2 workers pay when work > 2 * start
    assert detect_pool.choose_workers(s * 2.2 / 100, 100, 2) == 2
    assert detect_pool.choose_workers(s * 1.8 / 100, 100, 2) == 1


def _group(pgid: int) -> list[int]:
    """Live (not zombie) processes of a process group, from /proc."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            pids.append(int(d.name))
    return pids


SCRIPT = """
import sys, time
from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.ingest.detect_pool import start_pool
from cutpipe.ingest.worker import ping
pool, _ = start_pool(2)
pids = {pool.submit(ping).result() for _ in range(8)}
print("ready", flush=True)
time.sleep(600)
"""


def test_sigkill_of_the_parent_leaves_no_live_child() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: every child is found by pgid
        env=env,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        assert len(_group(proc.pid)) >= 3  # parent, 2 workers (and the resource tracker)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while _group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _group(proc.pid) == []
    finally:
        for pid in _group(proc.pid):
            os.kill(pid, signal.SIGKILL)


def test_idle_cores_leave_out_what_other_jobs_keep_busy(monkeypatch) -> None:
    monkeypatch.setattr(detect_pool, "usable_cores", lambda: 8)
    monkeypatch.setattr(os, "getloadavg", lambda: (1.0, 1.0, 1.0))  # this process alone
    assert detect_pool.idle_cores() == 8
    monkeypatch.setattr(os, "getloadavg", lambda: (4.2, 1.0, 1.0))
    assert detect_pool.idle_cores() == 5
    monkeypatch.setattr(os, "getloadavg", lambda: (20.0, 1.0, 1.0))  # a loaded box: inline
    assert detect_pool.idle_cores() == 1
