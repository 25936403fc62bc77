"""What every command shares: options, progress bars, the one error handler."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cutpipe.core.progress import Progress as StageProgress

if TYPE_CHECKING:
    from rich.console import Console

    from cutpipe.core.config import Config

__all__ = [
    "ConfigOpt",
    "JsonOpt",
    "OutOpt",
    "emit",
    "load_checked_config",
    "progress_bar",
    "stderr",
]


def stderr() -> Console:
    """The console of progress bars (stderr), made on first use."""
    from rich.console import Console

    return Console(stderr=True)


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
PrintPathOpt = Annotated[
    bool,
    typer.Option(
        "--print-path",
        help="Print only the result's path, for scripts: x=$(cutpipe ... --print-path).",
    ),
]


def load_checked_config(path: Path | None) -> Config:
    """Read ``--config`` and check every table of it before any stage runs."""
    from cutpipe.config_check import check_config
    from cutpipe.core.config import load_config

    return check_config(load_config(path))


@contextmanager
def progress_bar(quiet: bool = False) -> Iterator[StageProgress]:
    """A rich progress bar on stderr, driven through the stage's callbacks."""
    if quiet:
        yield StageProgress()
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=stderr(),
        transient=False,
    )
    task: list[Any] = []

    def start(label: str, total: int) -> None:
        task.append(bar.add_task(label, total=total))

    def advance(n: int) -> None:
        if task:
            bar.advance(task[-1], n)

    with bar:
        try:
            yield StageProgress(start=start, advance=advance)
        except BaseException:
            bar.live.transient = True  # the error line alone, not a half-drawn bar above it
            raise


def emit(
    summary: dict[str, Any], path: Path, as_json: bool, lines: list[str], print_path: bool = False
) -> None:
    """Print a command's result; the artifact path is always the last line of stdout.

    ``print_path``: the path alone (warnings still go to stderr).
    """
    if print_path:
        for line in lines:
            if line.lstrip().startswith("warning: "):
                typer.echo(line.strip(), err=True)
        typer.echo(str(path))
        return
    if as_json:
        sys.stdout.write(json.dumps({**summary, "path": str(path)}, indent=2) + "\n")
        return
    for line in lines:
        typer.echo(line)
    typer.echo(str(path))
