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
    lines = []
    for art in demo_arts:
        r = art.report
        lines.append(
            f"demo {r['name']}: {r['samples']} samples, marker in {r['visible_share']:.0%} of "
            f"frames, {sum(r['rejected'].values())} detections gated out  {art.path}"
        )
    rep = aligned.report
    lines.append(f"aligned {len(rep['demos'])} demos onto {rep['reference']} (M = {rep['M']})")
    lines += [f"  warning: {w}" for w in rep.get("warnings", [])]
    summary = {
        "demos": [{"path": str(a.path), "report": a.report} for a in demo_arts],
        "aligned_set": aligned.report,
    }
    emit(summary, aligned.path, as_json, lines, print_path)
