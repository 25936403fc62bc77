"""Exit status of ``cutpipe calibrate``: 0 when ``--only`` asks for what the session has.

A session without F/T calibrated with ``--only hand-eye``, or one without cameras
with ``--only gravity``, is complete for what was asked: exit 0. Without ``--only``
the same sessions are partial calibrations: exit 3, the last line saying what to add.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from cutpipe.cli.main import app
from tests.calibrate.numeric import Session, make_session


def _config(session: Session, path: Path) -> Path:
    rows = ", ".join("[" + ", ".join(map(str, r)) + "]" for r in session.T_flange_sensor.tolist())
    path.write_text(f"[tool]\nT_flange_sensor = [{rows}]\n")
    return path


@pytest.mark.parametrize(
    ("kw", "only", "absent"),
    [
        ({"with_wrench": False}, "hand-eye", "gravity"),
        ({"with_cameras": False}, "gravity", "hand-eye"),
    ],
)
def test_only_the_part_the_session_has_exits_0_and_without_only_exits_3(
    kw, only, absent, recording_of, tmp_path
) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=22, n_poses=6, **kw)
    rec = recording_of(s)
    cfg = _config(s, tmp_path / "cell.toml")
    base = ["calibrate", str(rec.path), "--out", str(tmp_path / "s"), "--config", str(cfg), "-q"]
    res = CliRunner().invoke(app, [*base, "--only", only])
    assert res.exit_code == 0, res.output
    assert "partial calibration" not in res.output
    res = CliRunner().invoke(app, base)
    assert res.exit_code == 3, res.output
    assert (
        res.output.strip()
        .splitlines()[-1]
        .startswith(f"partial calibration, not calibrated: {absent}")
    )
