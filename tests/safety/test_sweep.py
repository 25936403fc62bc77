"""A killed write's temporary folder is swept when the store is next opened; nothing else is."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from cutpipe.core import sweep
from cutpipe.core.artifacts import ArtifactData, InputRef, Store
from tests.core.test_artifacts import wrench_table

KILLED_WRITE = """
import sys, time
from cutpipe.core.artifacts import ArtifactData, InputRef, Store
from tests.core.test_artifacts import wrench_table

def compute():
    print("computing", flush=True)
    time.sleep(600)

store = Store(sys.argv[1])
import cutpipe.core.artifacts as a
real = a._write_parquet

def slow(table, path):  # the write has begun: its .tmp folder exists
    real(table, path)
    print("writing", flush=True)
    time.sleep(600)

a._write_parquet = slow
store.write(ArtifactData("recording", tables={"wrench": wrench_table()}), key="k" * 64,
            params={}, inputs={"r": InputRef("x", "a" * 64)})
"""


def test_a_killed_writes_tmp_folder_is_swept_on_the_next_open(tmp_path):
    root = tmp_path / "store"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITE, str(root)], stdout=subprocess.PIPE, text=True, env=env
    )
    assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
    tmps = [p for p in root.iterdir() if p.name.startswith(".tmp-")]
    assert len(tmps) == 1 and (tmps[0] / sweep.OWNER).is_file()
    assert Store(root).swept == []  # its writer is alive: kept
    assert tmps[0].is_dir()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    store = Store(root)
    assert store.swept == [tmps[0].name] and not tmps[0].exists()
    assert store.lookup("recording", "k" * 64) is None


def test_only_tmp_folders_of_dead_writers_are_swept(tmp_path):
    root = tmp_path / "store"
    art = Store(root).write(
        ArtifactData("recording", tables={"wrench": wrench_table()}),
        key="k" * 64,
        params={},
        inputs={"r": InputRef("x", "a" * 64)},
    )
    assert not (art.path / sweep.OWNER).exists()  # the record never reaches an artifact
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    pid = int(dead.stdout)
    gone = root / f".tmp-recording-{pid}-0123abcd"  # no owner record: judged by the name's pid
    gone.mkdir()
    alive = root / f".tmp-recording-{os.getppid()}-0123abcd"
    alive.mkdir()
    reused = root / f".tmp-recording-{os.getppid()}-4567abcd"  # the pid now runs another process
    reused.mkdir()
    (reused / sweep.OWNER).write_text(
        json.dumps({"host": __import__("socket").gethostname(), "pid": os.getppid(), "start": "1"})
    )
    remote = root / f".tmp-recording-{pid}-89abcdef"
    remote.mkdir()
    (remote / sweep.OWNER).write_text(json.dumps({"host": "elsewhere", "pid": pid}))
    users = root / ".tmp-mine"
    users.mkdir()
    swept = Store(root).swept
    assert sorted(swept) == sorted([gone.name, reused.name])
    assert alive.is_dir() and remote.is_dir() and users.is_dir() and art.path.is_dir()
    old = time.time() - sweep.STALE_S - 10
    os.utime(remote, (old, old))
    assert Store(root).swept == [remote.name]
