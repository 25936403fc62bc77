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
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from itertools import islice
from multiprocessing import get_context

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.core.errors import IngestError
from cutpipe.ingest.aruco import MarkerObservation, detect_marker
from cutpipe.ingest.images import decode_gray

__all__ = ["DetectionRow", "detect_jobs", "detect_one"]

#: Images per batch sent to a worker.
BATCH_SIZE = 32
#: Batches in flight per worker.
IN_FLIGHT_PER_WORKER = 3


@dataclass(frozen=True, eq=False)
class DetectionRow:
    """The detection result of one image (the image bytes are not kept).

    Attributes
    ----------
    t_ns : int
        Stamp of the image, nanoseconds.
    camera : str
    status : str
        ``ok``, ``no_marker`` or ``undecodable``.
    detected : bool
    corners_px : array, shape (4, 2), pixels (NaN unless detected)
    p_cam_marker : array, shape (3,), metres (NaN unless detected)
    quat_wxyz : array, shape (4,) (NaN unless detected)
    reproj_px : float, pixels (NaN unless detected)
    """

    t_ns: int
    camera: str
    status: str
    detected: bool
    corners_px: NDArray[np.float64]
    p_cam_marker: NDArray[np.float64]
    quat_wxyz: NDArray[np.float64]
    reproj_px: float

    @classmethod
    def of(cls, job: ImageJob, obs: MarkerObservation) -> DetectionRow:
        return cls(
            job.t_ns,
            job.camera,
            obs.status,
            obs.detected,
            obs.corners_px,
            obs.p_cam_marker,
            obs.quat_wxyz,
            obs.reproj_px,
        )


def detect_one(
    job: ImageJob,
    camera: CameraModel,
    spec: MarkerSpec,
    near_px: NDArray[np.float64] | None = None,
) -> DetectionRow:
    """Decode and detect one image; status ``undecodable`` when the bytes do not decode.

    ``near_px`` (4, 2), pixels: the marker's corners in a recent image of the
    same camera, where to look first (see :func:`detect_marker`).
    """
    gray = decode_gray(job)
    if gray is None:
        return DetectionRow.of(job, MarkerObservation.missing("undecodable"))
    return DetectionRow.of(job, detect_marker(gray, camera, spec, near_px=near_px))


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


def _init_worker() -> None:
    cv2.setNumThreads(1)


def _run_batch(
    jobs: list[ImageJob], cameras: Mapping[str, CameraModel], spec: MarkerSpec
) -> list[DetectionRow]:
    """Rows of one batch, each camera's last marker guiding the search in its next image."""
    last: dict[str, NDArray[np.float64]] = {}
    rows = []
    for j in jobs:
        row = detect_one(j, cameras[j.camera], spec, last.get(j.camera))
        if row.detected:
            last[j.camera] = row.corners_px
        rows.append(row)
    return rows


def _batches(jobs: Iterable[ImageJob], size: int) -> Iterator[list[ImageJob]]:
    it = iter(jobs)
    while batch := list(islice(it, size)):
        yield batch


def detect_jobs(
    jobs: Iterable[ImageJob],
    cameras: Mapping[str, CameraModel],
    spec: MarkerSpec,
    *,
    workers: int | None = None,
    on_done: Callable[[int], None] | None = None,
) -> list[DetectionRow]:
    """Decode and detect the marker in every image, over all cores.

    Parameters
    ----------
    jobs : iterable of ImageJob
        Consumed lazily, a few batches ahead of the workers.
    cameras : mapping of camera name to CameraModel
    spec : MarkerSpec
    workers : int, optional
        Worker processes; default all cores; 1 runs inline without a pool.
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
    n_workers = workers if workers is not None else usable_cores()
    cams = dict(cameras)
    out: list[DetectionRow] = []
    if n_workers <= 1:
        for batch in _batches(jobs, BATCH_SIZE):
            for j in batch:
                _camera_of(j, cams)
            out.extend(_run_batch(batch, cams, spec))
            if on_done is not None:
                on_done(len(batch))
        return out
    ctx = get_context("spawn")
    pending: deque[Future[list[DetectionRow]]] = deque()
    limit = IN_FLIGHT_PER_WORKER * n_workers
    with ProcessPoolExecutor(n_workers, mp_context=ctx, initializer=_init_worker) as pool:
        for batch in _batches(jobs, BATCH_SIZE):
            for j in batch:
                _camera_of(j, cams)
            pending.append(pool.submit(_run_batch, batch, cams, spec))
            while len(pending) >= limit:
                _collect(pending.popleft(), out, on_done)
        while pending:
            _collect(pending.popleft(), out, on_done)
    return out


def _collect(
    fut: Future[list[DetectionRow]], out: list[DetectionRow], on_done: Callable[[int], None] | None
) -> None:
    rows = fut.result()
    out.extend(rows)
    if on_done is not None:
        on_done(len(rows))
