"""The ``cutpipe`` command: a thin typer shell over the stage functions."""

from __future__ import annotations

import os
import sys

import typer

from cutpipe.cli import (
    align_cmd,
    calibrate_cmd,
    export_cmd,
    fit_cmd,
    ingest_cmd,
    inspect_cmd,
    report_cmd,
    rollout_cmd,
    run_cmd,
    simulate_cmd,
    synth,
    view_cmd,
)
from cutpipe.core.errors import CutpipeError, one_line

app = typer.Typer(
    name="cutpipe",
    help=(
        "From sensorised-knife cutting demonstrations to robot skill files.\n\n"
        "Example: cutpipe run sample_data/pipeline.toml --out out/store"
    ),
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    add_completion=False,
)
app.command("ingest")(ingest_cmd.ingest)
app.command("calibrate")(calibrate_cmd.calibrate)
app.command("align")(align_cmd.align)
app.command("fit")(fit_cmd.fit)
app.command("rollout")(rollout_cmd.rollout)
app.command("simulate")(simulate_cmd.simulate)
app.command("view")(view_cmd.view)
app.command("report")(report_cmd.report)
app.command("inspect")(inspect_cmd.inspect)
app.command("run")(run_cmd.run)

app.add_typer(synth.app, name="synth")
app.add_typer(export_cmd.app, name="export")


def _version(value: bool) -> None:
    if value:
        from cutpipe import __version__

        typer.echo(f"cutpipe {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """cutpipe: recordings -> calibration -> aligned demos -> skill."""


def main() -> None:
    """Entry point: bad input is one line on stderr and exit code 1, never a traceback."""
    try:
        app(standalone_mode=True)
    except CutpipeError as err:
        if os.environ.get("CUTPIPE_DEBUG") == "1":
            raise
        typer.echo(one_line(f"error: {err}"), err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        _interrupted()
    except SystemExit as err:
        if err.code == 130:  # typer turns Ctrl-C into exit code 130, silently
            _interrupted()
        raise


def _interrupted() -> None:
    """Ctrl-C: one line; every artifact finished so far is kept, a rerun resumes."""
    from cutpipe.core.artifacts import artifacts_written

    n = artifacts_written()
    typer.echo(f"interrupted; {n} artifact{'s' * (n != 1)} kept, rerun to resume", err=True)
    sys.exit(130)


if __name__ == "__main__":
    main()
