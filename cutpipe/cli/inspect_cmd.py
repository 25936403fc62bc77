"""``cutpipe inspect``."""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cutpipe.cli.common import JsonOpt
from cutpipe.core.errors import ArtifactError
from cutpipe.core.fields import entries, field

if TYPE_CHECKING:
    from cutpipe.core.artifacts import Artifact

#: The manifest's file name (cutpipe.core.artifacts.MANIFEST; not imported: pyarrow).
MANIFEST = "manifest.json"

#: The recording report's wrench figures that inspect prints.
WRENCH_KEYS = ("samples", "rate_hz", "gaps", "frame_id")


def _recording_summary(path: Path) -> dict[str, Any]:
    from cutpipe.ingest.containers import open_recording

    with open_recording(path) as rec:
        return {
            "kind": "container",
            "path": str(path),
            "topics": {
                t: {"type": i.msgtype, "encoding": i.encoding, "count": i.count}
                for t, i in sorted(rec.topics.items())
            },
            "not_readable": dict(sorted(rec.refused.items())),
        }


def _rows(art: Artifact) -> dict[str, int]:
    """Rows per table, from the manifest or, for another program's artifact, the files."""
    import pyarrow.parquet as pq

    from cutpipe.core.fields import entries, field

    if "tables" in art.manifest:
        m, where = art.manifest, art.path
        return {n: field(m, f"tables.{n}.rows", int, where) for n in entries(m, "tables", where)}
    return {
        t.name: pq.ParquetFile(art.path / f"{t.name}.parquet").metadata.num_rows
        for t in art.spec.tables
        if art.has_table(t.name)
    }


#: Kind-specific figures, merged into the summary at the top level: the module
#: whose ``summarize`` gives them (imported for that kind only).
SUMMARIES: dict[str, str] = {
    "calibration": "cutpipe.calibrate.summary",
    "skill": "cutpipe.learn.summary",
    "simulation": "cutpipe.sim.summary",
}


def _summarizer(kind: str) -> Callable[[Artifact], dict[str, Any]]:
    fn: Callable[[Artifact], dict[str, Any]] = importlib.import_module(SUMMARIES[kind]).summarize
    return fn


def _check_report_fields(art: Artifact) -> None:
    """The report fields inspect prints, typed (an edited manifest: one line, no KeyError)."""
    from cutpipe.core.fields import entries, field

    m, where = art.manifest, art.path
    for cam in entries(m, "report.cameras", where):
        for k in ("detected", "images"):
            field(m, f"report.cameras.{cam}.{k}", int, where)
    if "wrench" in art.report:
        for k, typ in (("samples", int), ("rate_hz", float), ("gaps", int), ("frame_id", str)):
            field(m, f"report.wrench.{k}", typ, where)
    if "warnings" in art.report:
        field(m, "report.warnings", list, where)
    for name in entries(m, "inputs", where):
        field(m, f"inputs.{name}.content_hash", str, where)


def _artifact_summary(path: Path) -> tuple[dict[str, Any], list[str]]:
    from cutpipe.core.artifacts import open_artifact
    from cutpipe.core.finite import FINITE_KINDS

    art = open_artifact(path, values=False)
    m = art.manifest
    _check_report_fields(art)
    extra: dict[str, Any] = {}
    try:
        if art.kind in FINITE_KINDS:
            art.check_values()
    except ArtifactError as err:  # shown, not hidden: no stage or robot would read it
        extra["values"] = f"refused ({err})"
    if art.kind in SUMMARIES:
        try:
            extra |= _summarizer(art.kind)(art)
        except ArtifactError as err:  # another program's artifact: no figures, the rest stands
            extra["figures"] = f"none ({err})"
    return extra | {
        "kind": m["kind"],
        "path": str(art.path),
        "schema_version": m["schema_version"],
        # an artifact written by another program may carry only kind and schema version
        "cutpipe_version": m.get("cutpipe_version", "unknown"),
        "created": m.get("created", "unknown"),
        "key": m.get("key", ""),
        "content_hash": art.content_hash,
        "inputs": m.get("inputs", {}),
        "tables": _rows(art),
        "report": m.get("report", {}),
    }, list(extra)


def inspect(
    path: Annotated[Path, typer.Argument(help="An artifact folder, or a recording to list.")],
    as_json: JsonOpt = False,
) -> None:
    """Show an artifact's kind, schema, hashes, tables and figures, or a recording's topics.

    Example:

    \b
        cutpipe inspect out/store/skill-* --json
    """
    is_artifact = (path / MANIFEST).is_file() or path.name == MANIFEST
    summary, figures = _artifact_summary(path) if is_artifact else (_recording_summary(path), [])
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    if summary["kind"] == "container":
        typer.echo(f"recording {path}")
        for t, i in summary["topics"].items():
            typer.echo(f"  {t}  {i['type']}  ({i['encoding']})  {i['count']} messages")
        for t, why in summary["not_readable"].items():
            typer.echo(f"  {t}  {why}")
        return
    typer.echo(
        f"{summary['kind']} artifact (schema v{summary['schema_version']}, "
        f"cutpipe {summary['cutpipe_version']}, {summary['created']})"
    )
    typer.echo(f"  content hash {summary['content_hash']}")
    for name, ref in summary["inputs"].items():
        typer.echo(f"  input {name}: {ref.get('path', '')} ({ref['content_hash'][:16]})")
    for name, rows in summary["tables"].items():
        typer.echo(f"  table {name}: {rows} rows")
    report, where = summary["report"], summary["path"]
    for cam, c in entries(summary, "report.cameras", where).items():
        det, n = (field(c, k, int, f"{where} report.cameras.{cam}") for k in ("detected", "images"))
        typer.echo(f"  {cam}: marker detected in {det}/{n} ({det / n if n else 0.0:.0%})")
    if "wrench" in report:
        w = {k: field(summary, f"report.wrench.{k}", object, where) for k in WRENCH_KEYS}
        rate = field(summary, "report.wrench.rate_hz", float, where)
        typer.echo(
            f"  wrench: {w['samples']} samples at {rate:.1f} Hz, {w['gaps']} gaps, "
            f"frame {w['frame_id']!r}"
        )
    for key in figures:
        typer.echo(f"  {key}: {json.dumps(summary[key])}")
    for w in report.get("warnings", []):
        typer.echo(f"  warning: {w}")
