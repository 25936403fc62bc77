"""``cutpipe report``: PNG pictures and an HTML page of an artifact (thin shell)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import JsonOpt, PrintPathOpt, emit


def report(
    artifact: Annotated[Path, typer.Argument(help="An artifact folder (any kind).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The report folder (replaced).")],
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
) -> None:
    """Draw an artifact's pictures (PNG) and one index.html; a skill gets a Table 1 summary.

    Example:

    \b
        cutpipe report out/store/skill-* -o out/report   # then open out/report/index.html
    """
    from cutpipe.core.artifacts import open_artifact
    from cutpipe.report.page import fmt_value, write_report

    art = open_artifact(artifact)
    result = write_report(art, out)
    lines = [f"{p.name}" for p in result.pictures]
    lines += [
        f"{r['label']:40} {fmt_value(r['value'], r['unit']):>12} {r['unit']}" for r in result.table
    ]
    lines.append(f"report of {art.kind} {art.path.name}: {result.folder / 'index.html'}")
    summary = {
        "kind": art.kind,
        "pictures": [str(p) for p in result.pictures],
        "table": result.table,
    }
    emit(summary, result.folder, as_json, lines, print_path)
