"""``cutpipe calibrate``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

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
from cutpipe.core.errors import CalibrationError

#: Exit status of a calibration that left a part out (the artifact is still written).
PARTIAL_EXIT = 3


def calibrate(
    recording: Annotated[
        Path,
        typer.Argument(
            help="A calibration session: a recording (.mcap, .bag, ROS 2 bag folder) "
            "or an ingested `recording` artifact folder."
        ),
    ],
    out: OutOpt,
    config: ConfigOpt = None,
    only: Annotated[
        str | None,
        typer.Option("--only", help="Run one part only: hand-eye or gravity."),
    ] = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Calibrate the cameras, the marker and the F/T sensor from a calibration session.

    Eye-to-hand calibration of both cameras and the marker mount, and the
    sensor's bias and tool load (gravity identification).

    Exit status 3: a partial calibration (a part left out for want of a topic
    or of [tool] T_flange_sensor; the last line on stderr says what to add).
    The artifact is written and its path printed; align needs every part.

    Example:

    \b
        cutpipe calibrate sample_data/calibration/calibration_seed7.mcap --out out/store \\
            --config sample_data/cutpipe.toml
    """
    from cutpipe.calibrate.run import run_calibrate
    from cutpipe.calibrate.summary import summarize
    from cutpipe.core.artifacts import Store

    if only is not None and only not in ("hand-eye", "gravity"):
        raise CalibrationError(f"--only must be hand-eye or gravity, got {only!r}")
    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        art, skipped = run_calibrate(Store(out), recording, cfg, only, progress)
    from cutpipe.core.fields import optional_field

    report = art.report
    m, at = art.manifest, art.path

    def opt(key: str, typ: type, default: Any) -> Any:  # an optional report field, typed
        return optional_field(m, f"report.{key}", typ, at, default)

    summary = summarize(art)
    lines = [f"{'reused' if skipped else 'wrote'} calibration of {recording}"]
    lines.append(
        f"  static windows: {opt('windows.found', int, 0)} found, "
        f"{opt('windows.used', int, 0)} used, {opt('windows.rejected', int, 0)} rejected"
    )
    lines += [f"    {n} x {reason}" for reason, n in opt("windows.reasons", dict, {}).items()]
    for name, value in summary["residuals"].items():
        lines.append(f"  {name}: {value:.4g}" if isinstance(value, float) else f"  {name}: {value}")
    if summary["marker_size"] is not None:
        lines.append(f"  marker side: {summary['marker_size']['text']}")
    if summary["mass_kg"] is not None:
        lines.append(f"  mass: {summary['mass_kg']:.4f} kg")
    missing = opt("missing", dict, {})
    lines += [f"  not calibrated: {p} ({why})" for p, why in missing.items()]
    lines += [f"  warning: {w}" for w in opt("warnings", list, [])]
    emit({"skipped": skipped, "report": report, **summary}, art.path, as_json, lines, print_path)
    partial = {p: why for p, why in missing.items() if only is None}
    if partial:
        what = "; ".join(f"{p}: {why}" for p, why in partial.items())
        typer.echo(f"partial calibration, not calibrated: {what}", err=True)
        raise typer.Exit(PARTIAL_EXIT)
