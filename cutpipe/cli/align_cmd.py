"""``cutpipe align``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import (
    ConfigOpt,
    JsonOpt,
    OutOpt,
    PrintPathOpt,
    emit,
    load_checked_config,
    progress_bar,
)


def align(
    demos: Annotated[
        list[Path],
        typer.Argument(help="Demo recordings (.mcap, .bag, bag folders) or recording artifacts."),
    ],
    calibration: Annotated[
        Path, typer.Option("--calibration", help="The calibration artifact folder.")
    ],
    out: OutOpt,
    config: ConfigOpt = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Fuse the tool pose, compensate the wrench and DTW-align the demos of one scenario.

    Writes one `demo` artifact per demo and one `aligned_set`.

    Example:

    \b
        cutpipe align sample_data/demos/*.mcap --calibration out/store/calibration-* \\
            --out out/store --config sample_data/cutpipe.toml
    """
    from cutpipe.align.run import run_align
    from cutpipe.core.artifacts import Store

    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        demo_arts, aligned = run_align(Store(out), demos, calibration, cfg, progress)
    from cutpipe.core.fields import field

    lines = []
    for art in demo_arts:  # reused artifacts: their report fields typed, one line if edited
        m, at = art.manifest, art.path
        rejected = field(m, "report.rejected", dict, at).values()
        lines.append(
            f"demo {field(m, 'report.name', str, at)}: {field(m, 'report.samples', int, at)} "
            f"samples, marker in {field(m, 'report.visible_share', float, at):.0%} of frames, "
            f"{sum(int(v) if isinstance(v, int) else 0 for v in rejected)} detections gated out"
            f"  {art.path}"
        )
    m, at = aligned.manifest, aligned.path
    lines.append(
        f"aligned {len(field(m, 'report.demos', list, at))} demos onto "
        f"{field(m, 'report.reference', str, at)} (M = {field(m, 'report.M', int, at)})"
    )
    warnings = field(m, "report.warnings", list, at) if "warnings" in aligned.report else []
    lines += [f"  warning: {w}" for w in warnings]
    summary = {
        "demos": [{"path": str(a.path), "report": a.report} for a in demo_arts],
        "aligned_set": aligned.report,
    }
    emit(summary, aligned.path, as_json, lines, print_path)
