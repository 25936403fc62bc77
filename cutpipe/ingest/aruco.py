"""Accurate pose of the knife's ArUco marker in one camera image.

OpenCV's detector finds and identifies the marker; its corners are then
refined by fitting straight lines to the four outer edges of the black square:

1. Grey levels. Blur only pulls a black cell's centre up and a white cell's
   centre down, so the black level is a low percentile of samples at the
   centres of the border cells and the white level a high percentile at the
   centres of the marker's white inner cells (known from the dictionary). The
   white quiet zone is not used for levels, so its width does not matter.
2. Edge points. Along each side, intensity profiles are sampled across the
   edge (bilinear interpolation, 1/4 pixel steps, on straight normals in the
   undistorted image, mapped through the distortion). The sub-pixel crossing
   of the local half level is a point on the edge, unbiased for any symmetric
   blur.
3. Lines. In normalised (undistorted) coordinates the edges are straight: a
   total-least-squares line per side with outlier rejection; the corners are
   the intersections of adjacent lines. The whole step runs twice, the second
   time from the refined corners with shorter profiles. A side with too few
   edge points keeps its previous estimate; if two sides fail, or the result
   strays far from the detector's corners, ``cornerSubPix`` corners are used.
4. Pose. ``SOLVEPNP_IPPE_SQUARE`` on the normalised corners, then
   ``solvePnPRefineLM``.

Corners are in ``detectMarkers`` order (top-left, top-right, bottom-right,
bottom-left of the printed marker), and the pose is OpenCV's ArUco frame
(docs/contract.md): origin at the centre of the black square, z out of the face,
x right, y up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel, MarkerSpec, marker_corners
from cutpipe.core.frames import quat_from_matrix
from cutpipe.ingest.marker_edges import distort, refine_corners, undistort

__all__ = ["MarkerObservation", "detect_marker"]

Array = NDArray[np.float64]

_LM_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-12)


@dataclass(frozen=True, eq=False)
class MarkerObservation:
    """The marker as seen in one image.

    Attributes
    ----------
    detected : bool
    corners_px : array, shape (4, 2), pixels
        Distorted image coordinates in ``detectMarkers`` order; NaN when not detected.
    p_cam_marker : array, shape (3,), metres
        Position of the marker centre in the camera frame; NaN when not detected.
    quat_wxyz : array, shape (4,)
        Rotation of ``T_cam_marker``, w >= 0; NaN when not detected.
    reproj_px : float
        RMS reprojection error of the four corners, pixels; NaN when not detected.
    status : str
        ``ok`` or ``no_marker``.
    """

    detected: bool
    corners_px: Array = field(repr=False)
    p_cam_marker: Array
    quat_wxyz: Array
    reproj_px: float
    status: str

    @classmethod
    def missing(cls, status: str = "no_marker") -> MarkerObservation:
        """An observation of an image without the marker."""
        nan = np.full(4, np.nan)
        return cls(False, np.full((4, 2), np.nan), np.full(3, np.nan), nan, float("nan"), status)


@lru_cache(maxsize=8)
def _detector(dictionary: str) -> cv2.aruco.ArucoDetector:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
    return cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), params
    )


@lru_cache(maxsize=8)
def _cells(dictionary: str, marker_id: int) -> NDArray[np.uint8]:
    """The marker's cells, shape (n + 2, n + 2), 255 white / 0 black, row 0 on top."""
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    n = int(d.markerSize) + 2
    return np.asarray(cv2.aruco.generateImageMarker(d, marker_id, n, borderBits=1), np.uint8)


def detect_marker(
    gray: NDArray[np.uint8],
    camera: CameraModel,
    spec: MarkerSpec,
    *,
    near_px: Array | None = None,
) -> MarkerObservation:
    """Detect marker ``spec.marker_id`` in a gray image and estimate ``T_cam_marker``.

    Parameters
    ----------
    gray : array, shape (H, W), uint8
    camera : CameraModel
        Intrinsics and distortion of the camera that took ``gray``.
    spec : MarkerSpec
        Dictionary, id and side (m) of the marker.
    near_px : array, shape (4, 2), pixels, optional
        Where the marker was in a recent image of the same camera (its
        ``corners_px``). The detector then looks first in a window around it,
        at a fraction of the cost of the whole image, and falls back to the
        whole image when the window does not hold the marker.

    Returns
    -------
    MarkerObservation
        ``detected=False`` and status ``no_marker`` when the id is not in the image.
    """
    coarse = None
    window = _window(gray.shape, near_px)
    if window is not None:
        x0, y0, x1, y1 = window
        coarse = _coarse_corners(gray[y0:y1, x0:x1], spec, max(gray.shape))
        if coarse is not None:
            coarse += (x0, y0)
    if coarse is None:
        coarse = _coarse_corners(gray, spec, max(gray.shape))
    if coarse is None:
        return MarkerObservation.missing()
    refined_n = refine_corners(gray, camera, coarse, _cells(spec.dictionary, spec.marker_id))
    if refined_n is not None:
        refined_px = distort(camera, refined_n)
        # The coarse corners can be 2-3 px off (blur, narrow quiet zone); more is a failure.
        limit = 3.0 + 0.5 * np.sqrt(abs(cv2.contourArea(coarse.astype(np.float32)))) / 8
        if np.max(np.linalg.norm(refined_px - coarse, axis=1)) > limit:
            refined_n = None
    if refined_n is None:
        win = (3, 3)
        crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)
        refined_px = (
            cv2.cornerSubPix(gray, coarse.astype(np.float32).reshape(-1, 1, 2), win, (-1, -1), crit)
            .reshape(4, 2)
            .astype(np.float64)
        )
        refined_n = undistort(camera, refined_px)
    return _pose(camera, spec, refined_n, refined_px)


def _window(shape: tuple[int, ...], near_px: Array | None) -> tuple[int, int, int, int] | None:
    """Pixel window (x0, y0, x1, y1) around ``near_px``, or None to search the whole image.

    The margin, one marker size and at least 32 px on every side, holds the
    motion between frames and the adaptive threshold's largest window, so the
    detector sees the same pixels around the marker as in the whole image.
    """
    if near_px is None or not np.all(np.isfinite(near_px)):
        return None
    h, w = shape[0], shape[1]
    lo, hi = near_px.min(axis=0), near_px.max(axis=0)
    m = max(float(np.max(hi - lo)), 32.0)
    x0, y0 = max(int(lo[0] - m), 0), max(int(lo[1] - m), 0)
    x1, y1 = min(int(hi[0] + m) + 1, w), min(int(hi[1] + m) + 1, h)
    if x1 - x0 < 16 or y1 - y0 < 16 or (x1 - x0) * (y1 - y0) > 0.5 * w * h:
        return None
    return x0, y0, x1, y1


def _coarse_corners(gray: NDArray[np.uint8], spec: MarkerSpec, full_px: int) -> Array | None:
    """``detectMarkers`` corners (4, 2) of the marker, the largest if seen twice, or None.

    ``gray`` may be a window of an image whose larger side is ``full_px``;
    markers the detector would reject as too small in the whole image (its
    ``minMarkerPerimeterRate``) are rejected in the window too.
    """
    detector = _detector(spec.dictionary)
    corners_list, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return None
    min_perimeter = detector.getDetectorParameters().minMarkerPerimeterRate * full_px
    found = [
        c.reshape(4, 2).astype(np.float64)
        for c, i in zip(corners_list, ids.ravel(), strict=True)
        if int(i) == spec.marker_id
        and cv2.arcLength(c.reshape(4, 1, 2).astype(np.float32), True) >= min_perimeter
    ]
    if not found:
        return None
    return max(found, key=lambda c: abs(float(cv2.contourArea(c.astype(np.float32)))))


def _pose(
    camera: CameraModel, spec: MarkerSpec, corners_n: Array, corners_px: Array
) -> MarkerObservation:
    obj = marker_corners(spec.size_m)
    eye, zero = np.eye(3), np.zeros(5)
    ok, rvec, tvec = cv2.solvePnP(obj, corners_n, eye, zero, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        return MarkerObservation.missing()
    rvec, tvec = cv2.solvePnPRefineLM(obj, corners_n, eye, zero, rvec, tvec, criteria=_LM_CRITERIA)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, camera.K, camera.D)
    reproj = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - corners_px) ** 2, axis=1))))
    R, _ = cv2.Rodrigues(rvec)
    return MarkerObservation(
        detected=True,
        corners_px=corners_px,
        p_cam_marker=np.asarray(tvec, dtype=np.float64).reshape(3),
        quat_wxyz=quat_from_matrix(R),
        reproj_px=reproj,
        status="ok",
    )
