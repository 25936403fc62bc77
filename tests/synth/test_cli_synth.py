"""``cutpipe synth``: the commands write what they print."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from cutpipe.cli.synth import app


def test_calibration_command_prints_the_recording_last(tmp_path: Path) -> None:
    args = [
        "calibration",
        "--out",
        str(tmp_path),
        "--seed",
        "3",
        "--format",
        "bag2",
        "--poses",
        "3",
        "--camera-rate",
        "2",
        "--scale",
        "0.25",
        "--quiet",
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[-1] == str(tmp_path / "calibration_seed3")
    assert all(Path(line).exists() for line in lines)
    assert (tmp_path / "calibration_seed3" / "metadata.yaml").exists()


def test_demos_command_writes_count_demos(tmp_path: Path) -> None:
    args = [
        "demos",
        "--out",
        str(tmp_path),
        "--seed",
        "3",
        "--count",
        "2",
        "--camera-rate",
        "2",
        "--scale",
        "0.25",
        "--quiet",
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[-2:] == [
        str(tmp_path / "demo_seed3_00.mcap"),
        str(tmp_path / "demo_seed3_01.mcap"),
    ]
    assert (tmp_path / "demo_seed3_01.truth.npz").exists()


def test_help_texts_have_examples() -> None:
    for cmd in ("calibration", "demos"):
        result = CliRunner().invoke(app, [cmd, "--help"])
        assert result.exit_code == 0
        assert "Example" in result.output
