"""``cutpipe run``: the whole pipeline of a pipeline file, recordings to skills."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from cutpipe.align.run import run_align
from cutpipe.calibrate.run import run_calibrate
from cutpipe.cli.common import JsonOpt, progress_bar
from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.errors import ConfigError
from cutpipe.core.outdir import check_replaceable_file
from cutpipe.ingest.run import run_ingest
from cutpipe.learn.run import run_fit
from cutpipe.pipeline import Pipeline, load_pipeline
from cutpipe.sim.run import run_simulate

DEFAULT_PIPELINE = Path("sample_data/pipeline.toml")


def _names(store: Store) -> set[str]:
    return {p.name for p in store.artifact_paths()}


def _make_escape(p: Path | str) -> str:
    return str(p).replace(" ", "\\ ").replace("$", "$$")


def _dep_file(stamp: Path) -> Path:
    return stamp.with_name(stamp.name + ".d")


def _is_stamp(path: Path) -> bool:
    """A file ``--stamp`` wrote: a JSON list of stage rows."""
    try:
        return isinstance(json.loads(path.read_text()), list)
    except (UnicodeDecodeError, ValueError):
        return False


def _is_dep(stamp: Path) -> Callable[[Path], bool]:
    """A ``stamp.d`` this command wrote: it starts with the make rule of ``stamp``."""
    head = f"{_make_escape(stamp)}: ".encode()
    return lambda path: path.read_bytes().startswith(head)


def write_stamp(stamp: Path, pipe: Pipeline, rows: list[dict[str, Any]]) -> None:
    """Touch ``stamp`` and write ``stamp.d``: a make rule naming every input of the pipeline.

    Every input also gets an empty rule, so make does not stop when one is removed.
    """
    stamp.parent.mkdir(parents=True, exist_ok=True)
    deps = [_make_escape(p) for p in pipe.inputs()]
    text = f"{_make_escape(stamp)}: " + " \\\n  ".join(deps) + "\n\n"
    text += "".join(f"{d}:\n" for d in deps)
    _dep_file(stamp).write_text(text)
    stamp.write_text(json.dumps(rows, indent=1) + "\n")


def run(
    pipeline: Annotated[
        Path, typer.Argument(help="Pipeline TOML (default: the sample pipeline).")
    ] = DEFAULT_PIPELINE,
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
) -> None:
    """Run every stage of a pipeline file, skipping what the store already has.

    Ingest of the calibration session and of every demo, the calibration, then
    for each scenario the alignment of its demos, the fit of its skill and the
    skill's check in simulation (IVAC and the position baseline).
    A stage whose artifact exists for the same inputs and parameters is
    reused ("cached"); a summary table ends the run.

    Example:

        cutpipe run sample_data/pipeline.toml --out out/store
    """
    t_start = time.perf_counter()
    pipe = load_pipeline(pipeline)
    cfg = pipe.base_config()
    if stamp is not None:
        check_replaceable_file(stamp, _is_stamp, "run stamp (a JSON list)")
        check_replaceable_file(_dep_file(stamp), _is_dep(stamp), "make dependency file")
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
