"""Throughput of ``detect_jobs`` over all cores against a bare single-process loop.

Both run in the same process on the same 1280x720 JPEG frames; the bare loop
is ``cv2.imdecode`` + ``ArucoDetector.detectMarkers`` + ``cv2.solvePnP``
(no corner refinement), the baseline any detection pipeline pays.

Usage: .venv/bin/python bench/bench_detection.py [--frames 600] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.core.camera import ImageJob, MarkerSpec  # noqa: E402
from cutpipe.ingest.aruco import marker_object_points  # noqa: E402
from cutpipe.ingest.detect_pool import detect_jobs  # noqa: E402
from cutpipe.synth.render import encode_image, render_marker_image  # noqa: E402
from tests.ingest.reference_render import random_marker_pose, reference_camera  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    cam, spec = reference_camera(), MarkerSpec()
    rng = np.random.default_rng(0)
    distinct = [encode_image(render_marker_image(cam, random_marker_pose(cam, spec, d, rng), spec,
                                                 rng), "jpeg", 90)
                for d in np.linspace(0.5, 1.5, 24)]
    jobs = [ImageJob("cam1", i, "jpeg", distinct[i % len(distinct)]) for i in range(args.frames)]
    cv2.setNumThreads(1)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250))
    obj = marker_object_points(spec.size_m)
    t0 = time.perf_counter()
    for j in jobs:
        gray = cv2.imdecode(np.frombuffer(j.data, np.uint8), cv2.IMREAD_GRAYSCALE)
        corners, ids, _ = det.detectMarkers(gray)
        if ids is not None:
            cv2.solvePnP(obj, corners[0].reshape(4, 2), cam.K, cam.D,
                         flags=cv2.SOLVEPNP_IPPE_SQUARE)
    bare = args.frames / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    rows = detect_jobs(jobs[: args.frames // 3], {"cam1": cam}, spec, workers=1)
    inline = len(rows) / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    rows = detect_jobs(jobs, {"cam1": cam}, spec, workers=args.workers)
    pool = args.frames / (time.perf_counter() - t0)
    n = args.workers or os.cpu_count()
    ok = sum(r.status == "ok" for r in rows)
    print(f"bare loop (1 process, no refinement): {bare:8.1f} frames/s")
    print(f"detect_jobs workers=1 (inline):        {inline:8.1f} frames/s")
    print(f"detect_jobs workers={n} (pool):          {pool:8.1f} frames/s  ({ok}/{len(rows)} ok)")
    print(f"ratio pool / bare loop: {pool / bare:.2f}   inline / bare loop: {inline / bare:.2f}")


if __name__ == "__main__":
    main()
