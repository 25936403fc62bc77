"""Marker detection over a whole recording, in parallel processes.

Images stream in (an iterable of :class:`ImageJob`), are grouped in batches and
sent to a ``ProcessPoolExecutor``; at most a few batches per worker are in
flight at any time, so memory stays small for a recording of any length. The
results come back in input order, one small :class:`DetectionRow` per image.

Within a batch each camera's images are consecutive in time, so the marker
found in one image of a camera tells where to look first in its next image
(:func:`~cutpipe.ingest.aruco.detect_marker` ``near_px``); the first image of
each camera in a batch is searched whole. Batches are cut the same way inline
and in the pool, so both give the same rows.

The pool is started only when it pays for itself (the first batch, detected
inline, measures the cost per image), and while its workers start the parent
goes on detecting inline, so the pool is never slower than inline. Its
workers import only the detector (:mod:`cutpipe.ingest.worker`), die with the
parent, and are killed at once when the parent fails or is interrupted.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import types
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from itertools import islice
from multiprocessing import get_context

from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.core.errors import IngestError
from cutpipe.ingest.worker import DetectionRow, detect_one, init_worker, ping, run_batch

__all__ = ["DetectionRow", "choose_workers", "detect_jobs", "detect_one", "start_pool"]

#: Images per batch sent to a worker.
BATCH_SIZE = 32
#: Batches in flight per worker.
IN_FLIGHT_PER_WORKER = 3
#: What starting the pool costs, s: a spawned interpreter importing the detector
#: (numpy, OpenCV, scipy's rotations); bench/bench_pool.py measures it.
WORKER_START_S = 1.0


def choose_workers(cost_s: float, remaining: int | None, cores: int) -> int:
    """The number of workers that finishes soonest; 1 (inline) unless a pool pays for itself.

    Parameters
    ----------
    cost_s : measured seconds per image, inline
    remaining : images still to detect (None: unknown, assume a long recording)
    cores : usable cores

    Returns
    -------
    int
        ``W`` minimising ``WORKER_START_S + remaining * cost_s / W`` over
        ``2..cores``, or 1 when none beats ``remaining * cost_s`` inline.
    """
    if cores <= 1:
        return 1
    if remaining is None:
        return cores
    work = remaining * cost_s
    best, best_t = 1, work
    for w in range(2, cores + 1):
        t = WORKER_START_S + work / w
        if t < best_t:
            best, best_t = w, t
    return best


def _camera_of(job: ImageJob, cameras: Mapping[str, CameraModel]) -> CameraModel:
    try:
        return cameras[job.camera]
    except KeyError:
        raise IngestError(
            f"image of camera {job.camera!r} at t_ns={job.t_ns}: no camera model for it "
            f"(have {', '.join(sorted(cameras)) or 'none'})"
        ) from None


def usable_cores() -> int:
    """The cores this process may run on (its affinity mask, not the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _batches(jobs: Iterable[ImageJob], size: int) -> Iterator[list[ImageJob]]:
    it = iter(jobs)
    while batch := list(islice(it, size)):
        yield batch


@contextmanager
def _spawning_workers() -> Iterator[None]:
    """While workers are spawned: no main module for them to import (not the CLI nor what it
    imported), and SIGINT ignored, which they inherit, so a Ctrl-C while they start up is
    the parent's alone (Python keeps an inherited ignored SIGINT)."""
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main else None
    try:
        yield
    finally:
        if main is not None:
            sys.modules["__main__"] = main
        if in_main:
            signal.signal(signal.SIGINT, previous)


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    """Stop the workers now (an error or Ctrl-C in the parent): no batch is finished first."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.kill()
    pool.shutdown(wait=True, cancel_futures=True)


def start_pool(n_workers: int) -> tuple[ProcessPoolExecutor, list[Future[int]]]:
    """A pool of ``n_workers`` detection workers, each being started now (see the module doc).

    Returns
    -------
    pool, ready : ``ready`` holds one future per worker, done once it has started
    """
    pool = ProcessPoolExecutor(
        n_workers, mp_context=get_context("spawn"), initializer=init_worker, initargs=(os.getpid(),)
    )
    try:
        with _spawning_workers():
            # Start every worker now, while no main module is set.
            ready = [pool.submit(ping) for _ in range(n_workers)]
    except BaseException:
        _kill_workers(pool)
        raise
    return pool, ready


def detect_jobs(
    jobs: Iterable[ImageJob],
    cameras: Mapping[str, CameraModel],
    spec: MarkerSpec,
    *,
    workers: int | None = None,
    n_jobs: int | None = None,
    on_done: Callable[[int], None] | None = None,
) -> list[DetectionRow]:
    """Decode and detect the marker in every image, inline or over the cores.

    Without ``workers``, the first batch is detected inline and its measured
    cost per image, with ``n_jobs``, chooses the number of workers
    (:func:`choose_workers`): a pool is started only when it finishes sooner.

    Parameters
    ----------
    jobs : iterable of ImageJob
        Consumed lazily, a few batches ahead of the workers.
    cameras : mapping of camera name to CameraModel
    spec : MarkerSpec
    workers : int, optional
        Worker processes; default chosen as above; 1 runs inline without a pool.
    n_jobs : int, optional
        How many jobs there are (for the choice of workers); unknown: a long recording.
    on_done : callable, optional
        Called with the number of images of each finished batch (progress).

    Returns
    -------
    rows : list of DetectionRow
        One per job, in input order.

    Raises
    ------
    IngestError
        For an image of a camera without model or of an unsupported format.
    """
    cams = dict(cameras)
    out: list[DetectionRow] = []
    batches = _batches(jobs, BATCH_SIZE)

    def inline(batch: list[ImageJob]) -> None:
        for j in batch:
            _camera_of(j, cams)
        out.extend(run_batch(batch, cams, spec))
        if on_done is not None:
            on_done(len(batch))

    n_workers = workers if workers is not None else usable_cores()
    if workers is None and n_workers > 1:
        first = next(batches, None)
        if first is None:
            return out
        t0 = time.perf_counter()
        inline(first)
        cost = (time.perf_counter() - t0) / len(first)
        n_workers = choose_workers(cost, None if n_jobs is None else n_jobs - len(first), n_workers)
    if n_workers <= 1:
        for batch in batches:
            inline(batch)
        return out
    pending: deque[Future[list[DetectionRow]]] = deque()
    limit = IN_FLIGHT_PER_WORKER * n_workers
    pool, ready = start_pool(n_workers)
    try:
        for batch in batches:
            for j in batch:
                _camera_of(j, cams)
            if not pending and not all(f.done() for f in ready):
                # The workers are still starting: detect here meanwhile, lose no time.
                out.extend(run_batch(batch, cams, spec))
                if on_done is not None:
                    on_done(len(batch))
                continue
            pending.append(pool.submit(run_batch, batch, cams, spec))
            while len(pending) >= limit:
                _collect(pending.popleft(), out, on_done)
        while pending:
            _collect(pending.popleft(), out, on_done)
    except BaseException:
        _kill_workers(pool)
        raise
    pool.shutdown(wait=True)
    return out


def _collect(
    fut: Future[list[DetectionRow]], out: list[DetectionRow], on_done: Callable[[int], None] | None
) -> None:
    rows = fut.result()
    out.extend(rows)
    if on_done is not None:
        on_done(len(rows))
