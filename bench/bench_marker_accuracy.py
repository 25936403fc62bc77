"""Marker pose accuracy: OpenCV default, OpenCV SUBPIX and cutpipe's edge-line method.

Median and p90 position error (mm) and orientation error (deg) at 0.5, 1.0 and
1.5 m for a 60 mm marker in 1280x720 images (fx ~ 900 px, plumb_bob
k1 = -0.12, k2 = 0.05), random poses tilted up to 60 deg, blur 0.3-1.2 px,
quiet zone 0.6-1.5 cells, on cutpipe's renderer (JPEG 70-95) and on the
independent reference renderer of the tests (defocus disc, JPEG 80).

Usage: .venv/bin/python bench/bench_marker_accuracy.py [--poses 30] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.core.camera import MarkerSpec  # noqa: E402
from cutpipe.core.frames import matrix_from_quat  # noqa: E402
from cutpipe.ingest.aruco import detect_marker, marker_object_points  # noqa: E402
from cutpipe.synth.render import render_marker_image  # noqa: E402
from tests.ingest.reference_render import (  # noqa: E402
    random_marker_pose,
    reference_camera,
    render_reference,
)

SPEC = MarkerSpec()
CAM = reference_camera()
OBJ = marker_object_points(SPEC.size_m)


def _opencv(method: int) -> cv2.aruco.ArucoDetector:
    p = cv2.aruco.DetectorParameters()
    p.cornerRefinementMethod = method
    return cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250), p)


DETECTORS = {"opencv": _opencv(cv2.aruco.CORNER_REFINE_NONE),
             "subpix": _opencv(cv2.aruco.CORNER_REFINE_SUBPIX)}


def _pose_opencv(det: cv2.aruco.ArucoDetector, img: np.ndarray) -> np.ndarray | None:
    corners, ids, _ = det.detectMarkers(img)
    if ids is None or SPEC.marker_id not in ids.ravel():
        return None
    c = corners[list(ids.ravel()).index(SPEC.marker_id)].reshape(4, 2).astype(np.float64)
    ok, rvec, tvec = cv2.solvePnP(OBJ, c, CAM.K, CAM.D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = cv2.Rodrigues(rvec)[0], tvec.ravel()
    return T


def _pose_cutpipe(img: np.ndarray) -> np.ndarray | None:
    obs = detect_marker(img, CAM, SPEC)
    if not obs.detected:
        return None
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = matrix_from_quat(obs.quat_wxyz), obs.p_cam_marker
    return T


def _render(which: str, T: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    blur, margin = rng.uniform(0.3, 1.2), rng.uniform(0.6, 1.5)
    if which == "reference":
        return render_reference(CAM, T, SPEC, rng, blur_px=blur, margin_cells=margin)
    img = render_marker_image(CAM, T, SPEC, rng, blur_px=blur, margin_cells=margin,
                              gain=rng.uniform(0.7, 1.2), noise_std=rng.uniform(1.0, 3.0))
    q = int(rng.integers(70, 96))
    return cv2.imdecode(cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, q])[1], 0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    print(f"{'renderer':<10}{'dist m':>7}  {'method':<8}{'pos med':>9}{'pos p90':>9}"
          f"{'ori med':>9}{'ori p90':>9}  missed")
    for which in ("cutpipe", "reference"):
        for dist in (0.5, 1.0, 1.5):
            rng = np.random.default_rng(args.seed + int(dist * 10))
            errs: dict[str, list[tuple[float, float]]] = {"opencv": [], "subpix": [],
                                                          "cutpipe": []}
            for _ in range(args.poses):
                T = random_marker_pose(CAM, SPEC, dist, rng)
                img = _render(which, T, rng)
                for name in errs:
                    est = _pose_cutpipe(img) if name == "cutpipe" else _pose_opencv(
                        DETECTORS[name], img)
                    if est is None:
                        errs[name].append((np.inf, np.inf))
                        continue
                    R = est[:3, :3].T @ T[:3, :3]
                    ang = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
                    errs[name].append((1000 * np.linalg.norm(est[:3, 3] - T[:3, 3]), ang))
            for name, e in errs.items():
                a = np.array(e)
                miss = int(np.sum(~np.isfinite(a[:, 0])))
                print(f"{which:<10}{dist:>7.1f}  {name:<8}{np.median(a[:, 0]):>9.3f}"
                      f"{np.percentile(a[:, 0], 90):>9.3f}{np.median(a[:, 1]):>9.3f}"
                      f"{np.percentile(a[:, 1], 90):>9.3f}  {miss}")
    print(f"({args.poses} poses per row; position mm, orientation deg; "
          f"{time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
