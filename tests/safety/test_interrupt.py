"""Ctrl-C of a command: one line, exit 130, no worker traceback, no process left."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.safety.test_workers import _group

DEMO = Path(__file__).resolve().parents[2] / "sample_data" / "demos" / "demo_seed7_00.mcap"


def _workers(pgid: int) -> list[int]:
    """The multiprocessing workers of a process group (not its resource tracker)."""
    out = []
    for pid in _group(pgid):
        try:
            if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes():
                out.append(pid)
        except OSError:
            continue
    return out


def _ignores_sigint(pid: int) -> bool:
    """Whether process ``pid`` ignores SIGINT now (its ``SigIgn`` mask in /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigIgn:"):
            return bool(int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)))
    return False


def test_ctrl_c_of_ingest_is_one_line_and_leaves_nothing(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[ingest]\nworkers = 2\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "CUTPIPE_DEBUG": "0"}
    proc = subprocess.Popen(
        [
            sys.executable,  # as the installed `cutpipe` command runs it
            "-c",
            "from cutpipe.cli.main import main; main()",
            "ingest",
            str(DEMO),
            "--out",
            str(tmp_path / "store"),
            "-c",
            str(cfg),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,
    )
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while len(_workers(proc.pid)) < 2:  # the pool's two workers: detection is running
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        # Hold the workers, so the run cannot finish before the signal whatever the machine's
        # speed, and wait until the stage takes Ctrl-C again: it ignores SIGINT while it
        # spawns them (its own state, read from /proc, not a guess of how long that takes).
        workers = _workers(proc.pid)
        for pid in workers:
            os.kill(pid, signal.SIGSTOP)
        while _ignores_sigint(proc.pid):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the whole foreground group
        for pid in workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
        _, err = proc.communicate(timeout=60)
        text = err.decode(errors="replace")
        assert proc.returncode == 130, text
        assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
        last = [ln for ln in text.splitlines() if ln.strip()][-1]
        assert last == "interrupted; 0 artifacts kept, rerun to resume", text
        deadline = time.monotonic() + 20
        while _group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _group(proc.pid) == []
        leftovers = list((tmp_path / "store").glob(".tmp-*"))
        assert leftovers == []
    finally:
        for pid in _group(proc.pid):
            os.kill(pid, signal.SIGKILL)
