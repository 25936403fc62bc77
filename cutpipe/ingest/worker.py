"""What a detection worker process runs: the detector and nothing else.

A worker imports this module, :mod:`cutpipe.ingest.aruco` and
:mod:`cutpipe.ingest.images` (numpy, OpenCV, scipy's rotations) — not the CLI,
the store, scikit-learn, matplotlib or pinocchio (see
:func:`cutpipe.ingest.detect_pool.detect_jobs`, which keeps the parent's main
module out of the workers).

A worker dies with its parent: on Linux the kernel sends it SIGKILL when the
parent dies (``prctl(PR_SET_PDEATHSIG)``); elsewhere a watchdog thread polls
the parent's pid. It ignores SIGINT, so Ctrl-C is the parent's alone to report.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel, ImageJob, MarkerSpec
from cutpipe.ingest.aruco import MarkerObservation, detect_marker
from cutpipe.ingest.images import decode_gray_checked

__all__ = ["DetectionRow", "detect_one", "init_worker", "loaded_modules", "ping", "run_batch"]

_PR_SET_PDEATHSIG = 1


@dataclass(frozen=True, eq=False)
class DetectionRow:
    """The detection result of one image (the image bytes are not kept).

    Attributes
    ----------
    t_ns : int
        Stamp of the image, nanoseconds.
    camera : str
    status : str
        ``ok``, ``no_marker``, ``undecodable`` or ``corrupt``.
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
    """Decode and detect one image; ``undecodable`` if the bytes do not decode, ``corrupt``
    if they are a JPEG libjpeg reports damaged.

    ``near_px`` (4, 2), pixels: the marker's corners in a recent image of the
    same camera, where to look first (see :func:`detect_marker`).
    """
    gray, corrupt = decode_gray_checked(job)
    if corrupt:  # libjpeg filled in what it could not read: not a picture to measure
        return DetectionRow.of(job, MarkerObservation.missing("corrupt"))
    if gray is None:
        return DetectionRow.of(job, MarkerObservation.missing("undecodable"))
    return DetectionRow.of(job, detect_marker(gray, camera, spec, near_px=near_px))


def run_batch(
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


def ping() -> int:
    """A no-op task: starts a worker and tells its pid."""
    return os.getpid()


def loaded_modules() -> list[str]:
    """The top-level modules this process has imported (what a worker costs to start)."""
    return sorted({m.split(".")[0] for m in sys.modules})


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def init_worker(parent: int) -> None:
    """Start a worker: one OpenCV thread, no SIGINT, and death with the parent ``parent``."""
    cv2.setNumThreads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    armed = False
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
