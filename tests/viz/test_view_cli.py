"""``cutpipe view`` writes the file it names and prints its path last."""

from __future__ import annotations

from pathlib import Path

import typer
from typer.testing import CliRunner

from cutpipe.cli.view_cmd import view
from cutpipe.core.artifacts import Artifact


def test_view_command_writes_the_file_and_prints_its_path(
    small_store: dict[str, Artifact], tmp_path: Path
) -> None:
    app = typer.Typer()
    app.command()(view)
    out = tmp_path / "skill.rrd"
    res = CliRunner().invoke(app, [str(small_store["skill"].path), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.stat().st_size > 0
    assert res.output.strip().splitlines()[-1] == str(out)
