"""The README's Commands snippet works pasted into a fresh shell after ``make run``.

The block is taken from README.md as it is and run with bash in a folder laid
out like the repository after ``make run``: ``.venv/bin/cutpipe`` and
``sample_data/`` — here the small generated recordings under the sample names,
and two plate offsets instead of seven, so that the run takes seconds.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[2]


def readme_snippet() -> str:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Commands") :]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block is not None
    return block.group(1)


def _layout(tmp: Path, small_pipeline: Path) -> Path:
    src = small_pipeline.parent
    sample = tmp / "sample_data"
    (sample / "calibration").mkdir(parents=True)
    (sample / "demos").mkdir()
    (sample / "calibration" / "calibration_seed7.mcap").symlink_to(
        next((src / "calibration").glob("*.mcap"))
    )
    for i, demo in enumerate(sorted((src / "demos").glob("*.mcap"))):
        (sample / "demos" / f"demo_seed7_{i:02d}.mcap").symlink_to(demo)
    (sample / "cutpipe.toml").symlink_to(src / "cutpipe.toml")
    shim = tmp / ".venv" / "bin" / "cutpipe"
    shim.parent.mkdir(parents=True)
    shim.write_text(f'#!/bin/sh\nexec {sys.executable} -m cutpipe.cli.main "$@"\n')
    shim.chmod(0o755)
    return tmp


def _paste(folder: Path, snippet: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV",)} | {
        "PYTHONPATH": str(ROOT),
        "PATH": "/usr/bin:/bin",
    }
    return subprocess.run(
        ["sh", "-c", snippet], cwd=folder, env=env, capture_output=True, text=True, timeout=600
    )


def test_the_readme_snippet_runs_as_pasted(small_pipeline: Path, tmp_path: Path) -> None:
    snippet = readme_snippet()
    assert "tail" not in snippet  # nothing that swallows an exit code
    for path in re.findall(r"sample_data/\S+", snippet):  # the real sample data exists
        assert list(ROOT.glob(path)), path
    folder = _layout(tmp_path, small_pipeline)
    assert "--plate-offset -0.03:0.03:0.01" in snippet
    r = _paste(folder, snippet.replace("-0.03:0.03:0.01", "0:0.01:0.01"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("out/store/simulation-") and (folder / last / "manifest.json").is_file()
    table = pq.read_table(folder / "out" / "rollout.parquet")
    assert table.column_names[:4] == ["t", "x", "y", "z"] and table.num_rows > 10


def test_the_readme_snippet_stops_at_the_first_failure(
    small_pipeline: Path, tmp_path: Path
) -> None:
    folder = _layout(tmp_path, small_pipeline)
    (folder / "sample_data" / "calibration" / "calibration_seed7.mcap").unlink()
    r = _paste(folder, readme_snippet())
    assert r.returncode != 0
    assert "calibration_seed7.mcap" in r.stderr and "Traceback" not in r.stderr
    assert not (folder / "out" / "rollout.parquet").exists()  # nothing ran after calibrate
