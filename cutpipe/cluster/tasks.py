"""What a worker runs for one task of the plan: the stage's runner, into the shared store.

A task returns a small dict (the row of the run's summary table): stage,
scenario, input, artifact, skipped, seconds, worker. Its dependencies'
results arrive as arguments, so a task knows the artifacts it reads.
Progress goes back to the client as Dask events on :data:`PROGRESS_TOPIC`.
"""

from __future__ import annotations

import socket
import time
from functools import partial
from pathlib import Path
from typing import Any

from cutpipe.cluster.plan import TaskSpec
from cutpipe.core.artifacts import Artifact, Store

__all__ = ["PROGRESS_TOPIC", "run_task"]

PROGRESS_TOPIC = "cutpipe-progress"


def _progress(key: str) -> Any:
    """A stage Progress whose callbacks become events on the scheduler."""
    from distributed import get_worker

    from cutpipe.ingest.stage import Progress

    try:
        worker = get_worker()
    except ValueError:
        return Progress()

    def start(label: str, total: int) -> None:
        worker.log_event(PROGRESS_TOPIC, {"key": key, "label": label, "total": total})

    def advance(n: int) -> None:
        worker.log_event(PROGRESS_TOPIC, {"key": key, "advance": n})

    return Progress(start=start, advance=advance)


def _run(spec: TaskSpec, deps: tuple[dict[str, Any], ...]) -> tuple[Artifact, bool, str]:
    """The runner call of one task: (artifact, skipped, what it read)."""
    store = Store(Path(spec.store))
    cfg = spec.config
    prog = _progress(spec.key)
    if spec.stage == "ingest":
        from cutpipe.cluster.detect import detect_on_cluster
        from cutpipe.ingest.run import run_ingest

        label = Path(spec.source).stem
        art, skipped = run_ingest(
            store, Path(spec.source), cfg, prog, detect=partial(detect_on_cluster, label=label)
        )
        return art, skipped, spec.source
    if spec.stage == "calibrate":
        from cutpipe.calibrate.run import run_calibrate

        art, skipped = run_calibrate(store, Path(deps[0]["artifact"]), cfg, None, prog)
        return art, skipped, spec.source
    if spec.stage == "align":
        from cutpipe.align.run import run_align

        before = {p.name for p in store.artifact_paths()}
        cal, *demos = (Path(d["artifact"]) for d in deps)
        out, aligned = run_align(store, demos, cal, cfg, prog)
        return aligned, all(a.path.name in before for a in (*out, aligned)), spec.source
    if spec.stage == "fit":
        from cutpipe.learn.run import run_fit

        art, skipped = run_fit(store, Path(deps[0]["artifact"]), cfg, progress=prog)
        return art, skipped, deps[0]["artifact"]
    if spec.stage == "simulate":
        from cutpipe.sim.run import run_simulate

        art, skipped = run_simulate(store, Path(deps[0]["artifact"]), cfg, progress=prog)
        return art, skipped, deps[0]["artifact"]
    raise ValueError(f"unknown stage {spec.stage!r}")


def run_task(spec: TaskSpec, *deps: dict[str, Any]) -> dict[str, Any]:
    """Run one task on a worker; its row of the summary table."""
    t0 = time.perf_counter()
    art, skipped, source = _run(spec, deps)
    return {
        "stage": spec.stage,
        "scenario": spec.scenario,
        "input": source,
        "artifact": str(art.path),
        "skipped": skipped,
        "seconds": round(time.perf_counter() - t0, 3),
        "worker": socket.gethostname(),
    }
