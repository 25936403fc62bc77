"""Run the tasks of one or many pipeline files on a Dask cluster, into one shared store.

``local:N`` starts a ``LocalCluster`` of N worker processes (loopback only,
no dashboard) for the length of the run; anything else is the address of
the lab's scheduler (``tcp://host:8786``). Every task is submitted at once
with its dependencies as futures; the run waits for all of them, so a failed
task stops only the tasks that need its artifact — everything else finishes
and stays in the store, and a rerun does only what is missing.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
import uuid
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cutpipe import __version__
from cutpipe.cluster.plan import TaskSpec, build_plan
from cutpipe.cluster.progress import ProgressView
from cutpipe.cluster.tasks import PROGRESS_TOPIC, run_task
from cutpipe.core.errors import ConfigError, CutpipeError
from cutpipe.pipeline import Pipeline

__all__ = ["ClusterRun", "Failure", "connect", "run_pipelines"]

#: Seconds to wait for a scheduler and its first worker.
CONNECT_TIMEOUT_S = 30


@dataclass(frozen=True)
class Failure:
    """A task that failed (``cause`` None) or did not run because ``cause`` failed."""

    spec: TaskSpec
    message: str
    cause: TaskSpec | None = None

    def line(self) -> str:
        if self.cause is not None:
            return (
                f"{self.spec.stage} {self.spec.source}: not run "
                f"({self.cause.stage} {self.cause.source} failed)"
            )
        return f"{self.spec.stage} {self.spec.source}: {self.message}"


@dataclass
class ClusterRun:
    """The outcome of a run: one row per finished task (plan order), the failures."""

    store: Path
    rows: list[dict[str, Any]] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    seconds: float = 0.0


@contextlib.contextmanager
def connect(scheduler: str) -> Iterator[Any]:
    """A Dask client of ``scheduler``: ``local:N`` (a LocalCluster of N processes) or an address."""
    from distributed import Client, LocalCluster

    if scheduler.startswith("local:"):
        n = scheduler.removeprefix("local:")
        if not n.isdigit() or int(n) < 1:
            raise ConfigError(f"--scheduler {scheduler!r}: local:N needs N >= 1 worker processes")
        with warnings.catch_warnings():
            # Its health/metrics HTTP server (loopback here) moves off a taken port: no news.
            warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
            cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=int(n),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        with cluster, Client(cluster) as client:  # type: ignore[no-untyped-call]
            yield client
        return
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(f"--scheduler {scheduler!r}: cannot reach the scheduler ({err})") from err
    with client:
        yield client


def _versions() -> tuple[str, bool]:
    import cutpipe

    return cutpipe.__version__, True


def _check_workers(client: Any, store: Path) -> None:
    """Every worker runs this cutpipe version and sees the store folder (shared storage)."""
    client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
    seen = client.run(os.path.isdir, str(store))
    if missing := sorted(w for w, ok in seen.items() if not ok):
        raise ConfigError(
            f"store {store}: not visible on worker {missing[0]}; the store must be on "
            "storage every worker mounts at the same path"
        )
    versions = client.run(_versions)
    if other := sorted(w for w, (v, _) in versions.items() if v != __version__):
        raise ConfigError(
            f"worker {other[0]} runs cutpipe {versions[other[0]][0]}, this is {__version__}; "
            "install the same version on every worker"
        )


def _message(err: BaseException) -> str:
    if isinstance(err, CutpipeError):
        return str(err)
    name = type(err).__name__
    if name == "KilledWorker":
        return "its worker died every time it ran it (KilledWorker); see the worker logs"
    return f"{name}: {err}"


def store_of(pipelines: list[Pipeline], out: Path | None) -> Path:
    """The one store of the run: ``--out``, or the store all pipeline files name."""
    if out is not None:
        return Path(out).resolve()
    stores = sorted({str(p.store.resolve()) for p in pipelines})
    if len(stores) > 1:
        raise ConfigError(
            f"the pipeline files name different stores ({', '.join(stores)}); pass --out"
        )
    return Path(stores[0])


def run_pipelines(
    pipelines: list[Pipeline], store: Path, scheduler: str, *, quiet: bool = False
) -> ClusterRun:
    """Submit every task of ``pipelines`` to ``scheduler`` and wait for all of them.

    Parameters
    ----------
    pipelines : parsed pipeline files
    store : the store folder (absolute; every worker must see it at this path)
    scheduler : ``local:N`` or a scheduler address
    quiet : no progress view

    Returns
    -------
    ClusterRun : rows of the finished tasks in plan order, and the failures
    """
    from distributed import as_completed

    t0 = time.perf_counter()
    store.mkdir(parents=True, exist_ok=True)
    plan = build_plan(pipelines, store, uuid.uuid4().hex[:8])
    result = ClusterRun(store)
    with connect(scheduler) as client, ProgressView(plan, quiet) as view:
        _check_workers(client, store)
        client.subscribe_topic(PROGRESS_TOPIC, lambda event: view.event(event[1]))
        futures: dict[str, Any] = {}
        for spec in plan:
            deps = [futures[d] for d in spec.deps]
            futures[spec.key] = client.submit(run_task, spec, *deps, key=spec.key)
        by_key = {s.key: s for s in plan}
        errors: dict[str, BaseException] = {}
        rows: dict[str, dict[str, Any]] = {}
        for fut in as_completed(list(futures.values())):  # type: ignore[no-untyped-call]
            spec = by_key[fut.key]
            if fut.status == "finished":
                rows[spec.key] = fut.result()
                view.done(spec, ok=True)
            else:
                try:
                    errors[spec.key] = fut.exception()
                except KeyboardInterrupt:
                    raise
                except BaseException as err:  # cancelled: the scheduler or client went away
                    errors[spec.key] = err
                view.done(spec, ok=False)
        client.unsubscribe_topic(PROGRESS_TOPIC)
    result.rows = [rows[s.key] for s in plan if s.key in rows]
    result.failures = _failures(plan, errors)
    result.seconds = round(time.perf_counter() - t0, 3)
    return result


def _failures(plan: list[TaskSpec], errors: dict[str, BaseException]) -> list[Failure]:
    """Failed tasks first (their own error), then those that did not run, naming the cause."""
    by_key = {s.key: s for s in plan}
    root: dict[str, TaskSpec] = {}
    out, later = [], []
    for spec in plan:
        if spec.key not in errors:
            continue
        failed_deps = [root[d] for d in spec.deps if d in root]
        if failed_deps:
            root[spec.key] = failed_deps[0]
            later.append(Failure(spec, "", failed_deps[0]))
        else:
            root[spec.key] = by_key[spec.key]
            out.append(Failure(spec, _message(errors[spec.key])))
    return out + later
