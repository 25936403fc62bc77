"""``cutpipe export lerobot``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import JsonOpt, emit, progress_bar

app = typer.Typer(
    help="Export demos to other tools' formats.\n\n"
    "Example: cutpipe export lerobot store/aligned_set-1234 --out lerobot_cuts",
    no_args_is_help=True,
)


@app.command("lerobot")
def lerobot(
    inputs: Annotated[
        list[Path],
        typer.Argument(help="demo or aligned_set artifact folders (an aligned set = its demos)."),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out", "-o", help="The dataset folder: new, or a previous cutpipe export (replaced)."
        ),
    ],
    fps: Annotated[int, typer.Option(help="Frame rate of the dataset, Hz.")] = 50,
    task: Annotated[str | None, typer.Option(help="The task text of every episode.")] = None,
    videos: Annotated[
        bool, typer.Option("--videos/--no-videos", help="Encode cam1/cam2 images as videos.")
    ] = True,
    codec: Annotated[str, typer.Option(help="Video codec: h264 (libx264) or av1 (SVT-AV1).")] = (
        "h264"
    ),
    as_json: JsonOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Write demos as a LeRobot v3.0 dataset: one episode per demo.

    observation.state = flange pose x y z qw qx qy qz + compensated wrench
    fx fy fz tx ty tz; action = the next frame's pose; observation.images.cam1 /
    cam2 = the camera images as videos. Provenance in meta/cutpipe.json.

    Example:

        cutpipe export lerobot out/store/aligned_set-* --out out/lerobot --fps 50
    """
    from cutpipe.export.params import DEFAULT_TASK, ExportParams
    from cutpipe.export.run import plan_export, write_export

    params = ExportParams(fps=fps, task=task or DEFAULT_TASK, videos=videos, codec=codec)
    plan = plan_export(inputs, out, params)
    with progress_bar(quiet) as progress:
        res = write_export(plan, progress)
    lines = [
        f"lerobot v3.0: {res.episodes} episodes, {res.frames} frames at {fps} Hz"
        + (f", videos {', '.join(res.videos)}" if res.videos else ", no videos")
    ]
    for ep in res.report["episodes"]:
        missing = [c for c, r in ep["cameras"].items() if r["source"] != "recorded"]
        if missing:
            lines.append(f"  warning: {ep['name']}: no {', '.join(missing)} images, black frames")
    summary = {"episodes": res.episodes, "frames": res.frames, "videos": list(res.videos)}
    emit(summary, res.path, as_json, lines)
