"""``cutpipe synth``: synthetic recordings with exact ground truth."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import progress_bar

app = typer.Typer(
    help=(
        "Generate synthetic recordings (calibration sessions, cutting demos) and their "
        "ground truth (<stem>.truth.json, <stem>.truth.npz).\n\n"
        "Example: cutpipe synth calibration --out sample_data --seed 7 --format mcap"
    ),
    no_args_is_help=True,
)


class Format(StrEnum):
    """Recording containers."""

    mcap = "mcap"
    mcap_ros1 = "mcap-ros1"
    bag1 = "bag1"
    bag2 = "bag2"
    bag2_mcap = "bag2-mcap"


OutOpt = Annotated[Path, typer.Option("--out", "-o", help="Folder for the recordings.")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed; one seed is one scene.")]
FormatOpt = Annotated[Format, typer.Option("--format", "-f", help="Recording container.")]
RateOpt = Annotated[float, typer.Option("--camera-rate", help="Camera frame rate, Hz.", min=0.5)]
ScaleOpt = Annotated[
    float, typer.Option("--scale", help="Image resolution scale (1.0: 1280x720).", min=0.1)
]
QualityOpt = Annotated[
    int, typer.Option("--jpeg-quality", help="JPEG quality of the images.", min=1, max=100)
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")]


def _check_out(out: Path) -> None:
    """The output gate: a folder (new or existing), not a link, not inside an artifact."""
    from cutpipe.core.outdir import check_output_folder

    check_output_folder(out, "folder for recordings", "--out")


def _echo_paths(paths: list[Path]) -> None:
    from cutpipe.synth.truth import truth_paths

    for path in paths:
        for truth in truth_paths(path):
            typer.echo(str(truth))
    for path in paths:
        typer.echo(str(path))


@app.command("calibration")
def calibration(
    out: OutOpt,
    seed: SeedOpt = 0,
    fmt: FormatOpt = Format.mcap,
    poses: Annotated[int, typer.Option("--poses", help="Static poses.", min=3)] = 18,
    camera_rate: RateOpt = 30.0,
    scale: ScaleOpt = 1.0,
    jpeg_quality: QualityOpt = 90,
    quiet: QuietOpt = False,
) -> None:
    """Record the robot holding the tool in static poses (eye-to-hand and gravity calibration).

    Prints the truth files, then the recording (last line).

    Example:

    \b
        cutpipe synth calibration --out sample_data --seed 7 --format mcap --poses 18
    """
    from cutpipe.synth.calibration import CalibrationParams, generate_calibration

    _check_out(out)

    params = CalibrationParams(
        n_poses=poses, camera_rate_hz=camera_rate, scale=scale, jpeg_quality=jpeg_quality
    )
    with progress_bar(quiet) as progress:
        path = generate_calibration(out, seed=seed, fmt=fmt.value, params=params, progress=progress)
    _echo_paths([path])


@app.command("demos")
def demos(
    out: OutOpt,
    seed: SeedOpt = 0,
    fmt: FormatOpt = Format.mcap,
    count: Annotated[int, typer.Option("--count", "-n", help="Number of demos.", min=1)] = 4,
    camera_rate: RateOpt = 30.0,
    scale: ScaleOpt = 1.0,
    jpeg_quality: QualityOpt = 90,
    quiet: QuietOpt = False,
) -> None:
    """Record a person cutting the tissue block COUNT times (one scenario, varied demos).

    Use the seed of the calibration session: both then share one scene.
    Prints the truth files, then the recordings (the last line is the last demo).

    Example:

    \b
        cutpipe synth demos --out sample_data --seed 7 --format mcap --count 4
    """
    from cutpipe.synth.demos import DemoParams, generate_demos

    _check_out(out)

    params = DemoParams(camera_rate_hz=camera_rate, scale=scale, jpeg_quality=jpeg_quality)
    with progress_bar(quiet) as progress:
        paths = generate_demos(
            out, seed=seed, fmt=fmt.value, n_demos=count, params=params, progress=progress
        )
    _echo_paths(paths)
