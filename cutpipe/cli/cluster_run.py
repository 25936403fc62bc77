"""``cutpipe run --scheduler``: the CLI side of a cluster run (the engine is cutpipe.cluster)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from cutpipe.core.errors import ConfigError, CutpipeError
from cutpipe.pipeline import load_pipeline

__all__ = ["run_cluster"]


def run_cluster(
    paths: list[Path], out: Path | None, scheduler: str, stamp: Path | None, quiet: bool
) -> tuple[list[dict[str, Any]], Path, float, list[str]]:
    """Run every pipeline file of ``paths`` on ``scheduler``.

    Returns
    -------
    rows, store, seconds, failures : the finished tasks' rows (plan order), the store,
        the wall time and one line per failed or not-run task (empty on success)
    """
    from cutpipe.cluster.engine import run_pipelines, store_of

    pipes = [load_pipeline(p) for p in paths]
    if stamp is not None and len(pipes) > 1:
        raise ConfigError("--stamp takes one pipeline file (its inputs go into STAMP.d)")
    from cutpipe.cli.run_cmd import check_run_outputs

    for root in [out] if out is not None else [p.store for p in pipes]:
        check_run_outputs(root, stamp)
    store = store_of(pipes, out)
    check_run_outputs(store, stamp)  # the resolved store, as the workers will see it
    result = run_pipelines(pipes, store, scheduler, quiet=quiet)
    failures = [f.line() for f in result.failures]
    if stamp is not None and not failures:
        from cutpipe.cli.run_cmd import write_stamp

        write_stamp(stamp, pipes[0], result.rows)
    return result.rows, result.store, result.seconds, failures


def report_failures(failures: list[str]) -> None:
    """Name every failed task on stderr, then fail the command with the first one."""
    for line in failures:
        typer.echo(f"failed: {line}", err=True)
    n = len(failures)
    raise CutpipeError(
        f"{failures[0]}"
        + (f" (and {n - 1} more)" if n > 1 else "")
        + "; the store keeps every finished artifact: rerun to finish the rest"
    )
