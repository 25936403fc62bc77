"""``cutpipe run``: the whole pipeline of a pipeline file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from cutpipe.calibrate.run import run_calibrate
from cutpipe.cli.common import JsonOpt, progress_bar
from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import load_config
from cutpipe.pipeline import load_pipeline
from cutpipe.runner import run_ingest

DEFAULT_PIPELINE = Path("sample_data/pipeline.toml")


def run(
    pipeline: Annotated[
        Path, typer.Argument(help="Pipeline TOML (default: the sample pipeline).")
    ] = DEFAULT_PIPELINE,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Store folder (default: the file's).")
    ] = None,
    as_json: JsonOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars.")] = False,
) -> None:
    """Run every stage of a pipeline file, skipping what the store already has.

    This version runs the stages that exist: ingest of the calibration session
    and of every demo, and the calibration.

    Example:

        cutpipe run sample_data/pipeline.toml --out out/store
    """
    pipe = load_pipeline(pipeline)
    cfg = load_config(pipe.config)
    store = Store(out or pipe.store)
    rows: list[dict[str, Any]] = []

    def record(
        stage: str, role: str, scenario: str, source: Path, art: Artifact, skipped: bool
    ) -> None:
        rows.append(
            {
                "stage": stage,
                "role": role,
                "scenario": scenario,
                "input": str(source),
                "artifact": str(art.path),
                "skipped": skipped,
            }
        )

    for role, scenario, rec in pipe.recordings():
        with progress_bar(quiet) as progress:
            art, skipped = run_ingest(store, rec, cfg, progress)
        record("ingest", role, scenario, rec, art, skipped)
        if role == "calibration":
            with progress_bar(quiet) as progress:
                cal, skipped = run_calibrate(store, art.path, cfg, None, progress)
            record("calibrate", role, scenario, rec, cal, skipped)
    if as_json:
        typer.echo(json.dumps({"store": str(store.root), "runs": rows}, indent=2))
        return
    width = max(len(Path(r["input"]).name) for r in rows) if rows else 0
    typer.echo(f"{'stage':8} {'input':{width}}  {'status':7} artifact")
    for r in rows:
        status = "cached" if r["skipped"] else "done"
        typer.echo(f"{r['stage']:8} {Path(r['input']).name:{width}}  {status:7} {r['artifact']}")
    typer.echo(f"outputs in {store.root}")
    typer.echo(str(store.root))
