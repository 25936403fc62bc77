"""The CLI answers at once: importing it or asking for help loads no heavy dependency."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("sklearn", "matplotlib", "pinocchio", "scipy", "cv2", "rerun", "pyarrow", "rosbags")


def _loaded(code: str) -> set[str]:
    probe = code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    ).stdout.splitlines()[-1]
    return {m.split(".")[0] for m in json.loads(out)}


def test_importing_the_cli_loads_no_stage_dependency() -> None:
    loaded = _loaded("import cutpipe.cli.main")
    assert loaded.isdisjoint(HEAVY), sorted(loaded & set(HEAVY))


@pytest.mark.parametrize("argv", [["--help"], ["fit", "--help"], ["synth", "demos", "--help"]])
def test_help_loads_no_stage_dependency(argv: list[str]) -> None:
    code = (
        "import sys\nfrom cutpipe.cli.main import app\n"
        f"try:\n    app({argv!r}, standalone_mode=False)\nexcept SystemExit:\n    pass"
    )
    loaded = _loaded(code)
    assert loaded.isdisjoint(HEAVY), sorted(loaded & set(HEAVY))


def test_inspect_of_a_recording_loads_no_model_dependency() -> None:
    rec = ROOT / "sample_data" / "calibration" / "calibration_seed7.mcap"
    code = (
        f"from cutpipe.cli.main import app\napp(['inspect', {str(rec)!r}], standalone_mode=False)"
    )
    loaded = _loaded(code)
    assert loaded.isdisjoint({"sklearn", "matplotlib", "pinocchio", "rerun", "cv2"})


@pytest.mark.parametrize(
    "module", ["cutpipe.learn.summary", "cutpipe.sim.summary", "cutpipe.calibrate.summary"]
)
def test_inspect_summaries_load_no_model_dependency(module: str) -> None:
    loaded = _loaded(f"import {module}")
    assert loaded.isdisjoint({"sklearn", "scipy", "matplotlib", "pinocchio", "rerun", "cv2"})
