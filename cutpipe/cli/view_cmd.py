"""``cutpipe view``: a rerun ``.rrd`` file of artifacts (thin shell over :mod:`cutpipe.viz`)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import JsonOpt, PrintPathOpt, emit


def view(
    artifacts: Annotated[list[Path], typer.Argument(help="Artifact folders (any kinds).")],
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="The .rrd file (default: <first artifact>.rrd beside it)."
        ),
    ] = None,
    spawn: Annotated[
        bool, typer.Option("--spawn", help="Open the file in the rerun viewer afterwards.")
    ] = False,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
) -> None:
    """Write a rerun recording of artifacts, one blueprint tab per artifact.

    Example:

    \b
        cutpipe view out/store/skill-* -o out/skill.rrd   # then: rerun out/skill.rrd
    """
    from cutpipe.core.artifacts import open_artifact
    from cutpipe.core.outdir import check_replaceable_file
    from cutpipe.viz.view import RRD, write_rrd

    if out is not None:
        check_replaceable_file(out, RRD, "-o")  # before any work
    arts = [open_artifact(p) for p in artifacts]
    target = out or Path(os.path.abspath(arts[0].path)).with_suffix(".rrd")
    result = write_rrd(arts, target)
    if spawn:
        exe = shutil.which("rerun")
        cmd = [exe] if exe else [sys.executable, "-m", "rerun"]
        subprocess.Popen([*cmd, str(result.path)], start_new_session=True)  # noqa: S603
    summary = {
        "bytes": result.bytes,
        "artifacts": [{"path": str(a.path), "kind": a.kind} for a in arts],
        "seconds": result.seconds,
    }
    lines = [f"{a.kind:12} {a.path}" for a in arts]
    lines.append(f"wrote {result.bytes / 1e6:.2f} MB; open it with: rerun {result.path}")
    emit(summary, result.path, as_json, lines, print_path)
