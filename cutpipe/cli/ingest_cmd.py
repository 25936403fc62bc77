"""``cutpipe ingest``."""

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

_CAMERA_COUNTS = ("detected", "images", "no_marker", "undecodable")


def ingest(
    recording: Annotated[
        Path, typer.Argument(help="A .mcap file, a ROS 1 .bag, or a ROS 2 bag folder.")
    ],
    out: OutOpt,
    config: ConfigOpt = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Read a recording (MCAP, ROS 1 bag, ROS 2 bag) into a `recording` artifact.

    Wrench, flange pose, joint states, camera intrinsics, and the ArUco
    marker pose in every image.

    Example:

    \b
        cutpipe ingest sample_data/calibration/calibration_seed7.mcap --out out/store
    """
    from cutpipe.core.artifacts import Store
    from cutpipe.ingest.run import run_ingest

    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        art, skipped = run_ingest(Store(out), recording, cfg, progress)
    from cutpipe.core.fields import entries, field

    m, where = art.manifest, art.path
    report = art.report
    lines = [f"{'reused' if skipped else 'wrote'} recording artifact of {recording}"]
    for name in entries(m, "tables", where):
        lines.append(f"  {name}: {field(m, f'tables.{name}.rows', int, where)} rows")
    for cam in entries(m, "report.cameras", where):
        c = {k: field(m, f"report.cameras.{cam}.{k}", int, where) for k in _CAMERA_COUNTS}
        lines.append(
            f"  {cam}: marker in {c['detected']}/{c['images']} images "
            f"({c['no_marker']} without it, {c['undecodable']} undecodable)"
        )
    if "wrench" in report:
        gaps = field(m, "report.wrench.gaps", int, where)
        lines.append(f"  wrench: {gaps} gaps (dropped samples)")
    warnings = field(m, "report.warnings", list, where) if "warnings" in report else []
    lines += [f"  warning: {w}" for w in warnings]
    emit({"skipped": skipped, "report": report}, art.path, as_json, lines, print_path)
