"""Marker detection of one recording split into chunks of frames, detected by Dask workers.

The images are read once, in order, by the caller (an ingest task on a
worker, or any process with a Dask client); every :data:`CHUNK_FRAMES` of
them become one task that a worker decodes and detects. The chunks start at
multiples of the local detector's batch size and are detected by the same
function, batch by batch, so the gathered rows — in input order — are the
rows of a local run, and the ``recording`` artifact is byte-identical.
"""

from __future__ import annotations

import contextlib
import uuid
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from itertools import islice
from typing import Any

from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.ingest.detect_pool import BATCH_SIZE, DetectionRow, detect_jobs

__all__ = ["CHUNK_FRAMES", "detect_chunk", "detect_on_cluster"]

#: Frames per detection task: a multiple of the local batch, so the results are the same.
CHUNK_FRAMES = 2 * BATCH_SIZE
#: Chunks of one recording in flight per worker thread of the cluster, and at most: bounds
#: the images of one recording held by the scheduler and workers (many recordings ingest
#: at once, each feeding the whole cluster).
IN_FLIGHT_PER_WORKER = 2
MAX_IN_FLIGHT = 32


def detect_chunk(
    jobs: list[ImageJob], cameras: Mapping[str, CameraModel], spec: MarkerSpec
) -> list[DetectionRow]:
    """Decode and detect a chunk of frames inline, batch by batch (a task on a worker)."""
    import cv2

    cv2.setNumThreads(1)
    return detect_jobs(jobs, cameras, spec, workers=1)


def _chunks(jobs: Iterable[ImageJob], size: int) -> Iterator[list[ImageJob]]:
    it = iter(jobs)
    while chunk := list(islice(it, size)):
        yield chunk


@contextlib.contextmanager
def _client() -> Iterator[Any]:
    """The Dask client: the worker's own inside a task (seceding while it waits), else default."""
    from distributed import default_client, get_worker, worker_client

    try:
        get_worker()
    except ValueError:
        yield default_client()  # type: ignore[no-untyped-call]
        return
    with worker_client() as client:
        yield client


def detect_on_cluster(
    jobs: Iterable[ImageJob],
    cameras: Mapping[str, CameraModel],
    spec: MarkerSpec,
    on_done: Callable[[int], None] | None = None,
    *,
    chunk_frames: int = CHUNK_FRAMES,
    label: str = "",
) -> list[DetectionRow]:
    """Detect the marker in every image on the Dask cluster; rows in input order.

    Parameters
    ----------
    jobs : iterable of ImageJob, consumed lazily (a few chunks ahead of the workers)
    cameras, spec : as :func:`~cutpipe.ingest.detect_pool.detect_jobs`
    on_done : called with the number of images of each gathered chunk
    chunk_frames : frames per task, a multiple of the local batch size
    label : names the chunk tasks (the recording), for the dashboard and errors
    """
    if chunk_frames <= 0 or chunk_frames % BATCH_SIZE:
        raise ValueError(f"chunk_frames must be a positive multiple of {BATCH_SIZE}")
    cams = dict(cameras)
    run = uuid.uuid4().hex[:8]
    out: list[DetectionRow] = []
    with _client() as client:
        threads = sum(client.nthreads().values())
        limit = max(1, min(IN_FLIGHT_PER_WORKER * threads, MAX_IN_FLIGHT))
        pending: deque[Any] = deque()

        def collect() -> None:
            rows = pending.popleft().result()
            out.extend(rows)
            if on_done is not None:
                on_done(len(rows))

        for i, chunk in enumerate(_chunks(jobs, chunk_frames)):
            # Above every stage task: a worker freed by a waiting ingest takes chunks first.
            key = f"cutpipe-detect-{label}-{run}-{i}"
            pending.append(client.submit(detect_chunk, chunk, cams, spec, key=key, priority=10))
            while len(pending) >= limit:
                collect()
        while pending:
            collect()
    return out
