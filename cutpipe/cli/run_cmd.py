"""``cutpipe run``: the whole pipeline of a pipeline file, recordings to skills."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cutpipe.cli.common import JsonOpt, progress_bar
from cutpipe.core.errors import ConfigError
from cutpipe.core.outdir import check_replaceable_file, check_store_root, record_output

if TYPE_CHECKING:
    from cutpipe.core.artifacts import Artifact, Store
    from cutpipe.pipeline import Pipeline

DEFAULT_PIPELINE = Path("sample_data/pipeline.toml")


def _names(store: Store) -> set[str]:
    return {p.name for p in store.artifact_paths()}


def _make_escape(p: Path | str) -> str:
    return str(p).replace(" ", "\\ ").replace("$", "$$")


def _dep_file(stamp: Path) -> Path:
    return stamp.with_name(stamp.name + ".d")


#: The kind a stamp names itself, and what the output ledger calls its ``.d`` file.
STAMP_KIND, DEPS = "run-stamp", "make dependency file of a run stamp"


def _is_stamp(path: Path) -> bool:
    """A file ``--stamp`` wrote: a JSON object that says so (``written_by``, ``kind``)."""
    try:
        doc = json.loads(path.read_text())
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False
    return isinstance(doc, dict) and (doc.get("written_by"), doc.get("kind")) == (
        "cutpipe",
        STAMP_KIND,
    )


def check_run_outputs(store: Path, stamp: Path | None) -> None:
    """The output gate of ``run``, with or without ``--scheduler``, before any work starts.

    The store folder (:func:`cutpipe.core.outdir.check_store_root`); a stamp is new
    or one ``run`` wrote, and its ``.d`` new or listed in the output ledger.
    """
    check_store_root(store)
    if stamp is not None:
        check_replaceable_file(stamp, "run stamp", "--stamp", is_ours=_is_stamp)
        check_replaceable_file(_dep_file(stamp), DEPS, "--stamp")


def write_stamp(stamp: Path, pipe: Pipeline, rows: list[dict[str, Any]]) -> None:
    """Touch ``stamp`` and write ``stamp.d``: a make rule naming everything the run depends on.

    The pipeline's inputs (files, configs, recordings), the folders its demo
    globs matched in (a new or removed demo changes the folder), and the
    manifest of every artifact the run wrote or reused (a changed, removed or
    moved store). Every dependency also gets an empty rule, so that a missing
    one makes make rerun the pipeline instead of stopping.
    """
    stamp.parent.mkdir(parents=True, exist_ok=True)
    folders = [d.parent for sc in pipe.scenarios for d in sc.demos]
    manifests = [Path(r["artifact"]) / "manifest.json" for r in rows]
    deps = [_make_escape(p) for p in dict.fromkeys([*pipe.inputs(), *folders, *manifests])]
    text = f"{_make_escape(stamp)}: " + " \\\n  ".join(deps) + "\n\n"
    text += "".join(f"{d}:\n" for d in deps)
    _dep_file(stamp).write_text(text)
    record_output(_dep_file(stamp), DEPS)
    doc = {"written_by": "cutpipe", "kind": STAMP_KIND, "runs": rows}
    stamp.write_text(json.dumps(doc, indent=1) + "\n")


def run(
    pipelines: Annotated[
        list[Path] | None,
        typer.Argument(
            help="Pipeline TOML file(s) (default: the sample pipeline); several need --scheduler.",
            show_default=False,
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Store folder (default: the file's).")
    ] = None,
    stamp: Annotated[
        Path | None,
        typer.Option(
            "--stamp", help="On success write this file, and FILE.d naming every input (make)."
        ),
    ] = None,
    as_json: JsonOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars.")] = False,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            envvar="CUTPIPE_SCHEDULER",
            help="Run the stages as tasks on a Dask cluster: a scheduler address "
            "(tcp://host:8786) or local:N (N worker processes here). See docs/cluster.md.",
        ),
    ] = None,
) -> None:
    """Run every stage of a pipeline file, skipping what the store already has.

    Ingest of the calibration session and of every demo, the calibration, then
    for each scenario the alignment of its demos, the fit of its skill and the
    skill's check in simulation (IVAC and the position baseline).
    A stage whose artifact exists for the same inputs and parameters is
    reused ("cached"); a summary table ends the run.

    With --scheduler the stages of every pipeline file given are tasks on a
    Dask cluster (docs/cluster.md): recordings ingest in parallel, a shared
    calibration is computed once, the workers write into the same store.

    Example:

    \b
        cutpipe run sample_data/pipeline.toml --out out/store

        cutpipe run pipelines/*.toml --scheduler local:2 --out out/store
    """
    paths = pipelines or [DEFAULT_PIPELINE]
    if scheduler:
        from cutpipe.cli.cluster_run import report_failures, run_cluster

        done, store_root, seconds, failures = run_cluster(paths, out, scheduler, stamp, quiet)
        _finish(done, store_root, seconds, as_json)
        if failures:
            report_failures(failures)
        return
    if len(paths) > 1:
        raise ConfigError("several pipeline files run together only with --scheduler")
    pipeline = paths[0]
    from cutpipe.align.run import run_align
    from cutpipe.calibrate.run import run_calibrate
    from cutpipe.core.artifacts import Store
    from cutpipe.ingest.run import run_ingest
    from cutpipe.learn.run import run_fit
    from cutpipe.pipeline import load_pipeline
    from cutpipe.sim.run import run_simulate

    t_start = time.perf_counter()
    pipe = load_pipeline(pipeline)
    cfg = pipe.base_config()
    check_run_outputs(out or pipe.store, stamp)
    store = Store(out or pipe.store)
    rows: list[dict[str, Any]] = []

    def step(
        stage: str, scenario: str, source: Path, fn: Callable[[Any], tuple[Artifact, bool]]
    ) -> Artifact:
        t0 = time.perf_counter()
        with progress_bar(quiet) as progress:
            art, skipped = fn(progress)
        rows.append(
            {
                "stage": stage,
                "scenario": scenario,
                "input": str(source),
                "artifact": str(art.path),
                "skipped": skipped,
                "seconds": round(time.perf_counter() - t0, 3),
            }
        )
        return art

    recordings: dict[Path, Artifact] = {}
    for _role, scenario, rec in pipe.recordings():
        if rec not in recordings:

            def ingest(p: Any, rec: Path = rec) -> tuple[Artifact, bool]:
                return run_ingest(store, rec, cfg, p)

            recordings[rec] = step("ingest", scenario, rec, ingest)
    calibration = None
    if pipe.calibration is not None:
        rec_art = recordings[pipe.calibration]
        calibration = step(
            "calibrate",
            "",
            pipe.calibration,
            lambda p: run_calibrate(store, rec_art.path, cfg, None, p),
        )
    if pipe.scenarios and calibration is None:
        raise ConfigError(f"{pipe.source}: scenarios need a 'calibration' recording to align")
    cal_path = calibration.path if calibration is not None else Path()
    for sc in pipe.scenarios:
        sc_cfg = pipe.config_for(sc)
        demo_paths = [recordings[d].path for d in sc.demos]

        def align(p: Any, sc_cfg: Any = sc_cfg, demo_paths: Any = demo_paths) -> Any:
            # run_align does not say whether it reused its artifacts: compare the store.
            before = _names(store)
            demos, aligned = run_align(store, demo_paths, cal_path, sc_cfg, p)
            return aligned, all(a.path.name in before for a in (*demos, aligned))

        aligned = step("align", sc.name, Path(sc.name), align)

        def fit(p: Any, a: Artifact = aligned, c: Any = sc_cfg) -> tuple[Artifact, bool]:
            return run_fit(store, a.path, c, progress=p)

        skill = step("fit", sc.name, aligned.path, fit)

        def simulate(p: Any, s: Artifact = skill, c: Any = sc_cfg) -> tuple[Artifact, bool]:
            return run_simulate(store, s.path, c, progress=p)

        step("simulate", sc.name, skill.path, simulate)
    total = round(time.perf_counter() - t_start, 3)
    if stamp is not None:
        write_stamp(stamp, pipe, rows)
    _finish(rows, store.root, total, as_json)


def _finish(rows: list[dict[str, Any]], root: Path, total: float, as_json: bool) -> None:
    """The summary of a run: JSON, or the table, the skill to open and the store's path."""
    from cutpipe.core.artifacts import Store

    store = Store(root)
    skills = [r["artifact"] for r in rows if r["stage"] == "fit"]
    if as_json:
        doc = {"store": str(store.root), "runs": rows, "skills": skills, "seconds": total}
        typer.echo(json.dumps(doc, indent=2))
        return
    _table(rows, total)
    if skills:
        typer.echo(f"open the result in rerun:  cutpipe view {skills[-1]} --spawn")
    typer.echo(f"outputs in {store.root}")
    typer.echo(str(store.root))


def _table(rows: list[dict[str, Any]], total: float) -> None:
    width = max((len(Path(r["input"]).name) for r in rows), default=5)
    sw = max((len(r["scenario"]) for r in rows), default=8)
    typer.echo(f"{'stage':9} {'scenario':{sw}} {'input':{width}}  {'status':7} {'s':>7}  artifact")
    for r in rows:
        status = "cached" if r["skipped"] else "done"
        name = Path(r["input"]).name
        typer.echo(
            f"{r['stage']:9} {r['scenario']:{sw}} {name:{width}}  {status:7} "
            f"{r['seconds']:7.2f}  {r['artifact']}"
        )
    done = sum(not r["skipped"] for r in rows)
    typer.echo(f"{len(rows)} stages: {done} done, {len(rows) - done} cached, {total:.1f} s")
