"""Ctrl-C of a command: one line, exit 130, no worker traceback, no process left."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.safety.test_workers import _group

DEMO = Path(__file__).resolve().parents[2] / "sample_data" / "demos" / "demo_seed7_00.mcap"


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
    try:
        deadline = time.monotonic() + 120
        while len(_group(proc.pid)) < 3:  # the parent and its workers: detection is running
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.1)
        # Soon after the workers appear: past their spawn (the parent ignores SIGINT while it
        # forks them), well before the run ends (detection of this demo takes ~1 s on 2 workers)
        time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the whole foreground group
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
