"""What every command shares: options, progress bars, the one error handler."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from cutpipe.core.progress import Progress as StageProgress

__all__ = ["ConfigOpt", "JsonOpt", "OutOpt", "emit", "progress_bar", "stderr"]

stderr = Console(stderr=True)

OutOpt = Annotated[
    Path,
    typer.Option(
        "--out",
        "-o",
        help="Store folder; the artifact goes into a subfolder named by kind and key.",
    ),
]
ConfigOpt = Annotated[
    Path | None,
    typer.Option(
        "--config",
        "-c",
        help="TOML config (keys: README, Configuration); defaults when omitted.",
        exists=False,
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print a JSON summary for scripts.")]


@contextmanager
def progress_bar(quiet: bool = False) -> Iterator[StageProgress]:
    """A rich progress bar on stderr, driven through the stage's callbacks."""
    if quiet:
        yield StageProgress()
        return
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=stderr,
        transient=False,
    )
    task: list[Any] = []

    def start(label: str, total: int) -> None:
        task.append(bar.add_task(label, total=total))

    def advance(n: int) -> None:
        if task:
            bar.advance(task[-1], n)

    with bar:
        yield StageProgress(start=start, advance=advance)


def emit(summary: dict[str, Any], path: Path, as_json: bool, lines: list[str]) -> None:
    """Print a command's result; the artifact path is always the last line of stdout."""
    if as_json:
        sys.stdout.write(json.dumps({**summary, "path": str(path)}, indent=2) + "\n")
        return
    for line in lines:
        typer.echo(line)
    typer.echo(str(path))
