"""Sub-pixel refinement of a square marker's corners from its four outer edges.

See :mod:`cutpipe.ingest.aruco` for the method. Everything here works in
normalised (undistorted, pinhole) image coordinates, where the marker's edges
are straight lines, and samples the image through the camera's distortion.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel

__all__ = ["distort", "refine_corners", "undistort"]

Array = NDArray[np.float64]

_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-9)
_STEP_PX = 0.25  # profile sampling step
_PRESMOOTH = 0.0  # Gaussian pre-smoothing of the crop (pixels); 0 keeps the image as is
_LEVEL_PCT = 10.0  # percentile of the black / white cell samples taken as the grey levels
_FIT_HALF = 0.75  # half width (pixels) of the local line fit around a level crossing


def undistort(camera: CameraModel, px: Array) -> Array:
    out = cv2.undistortPoints(
        np.ascontiguousarray(px, dtype=np.float64).reshape(-1, 1, 2),
        camera.K,
        camera.D,
        criteria=_UNDISTORT_CRITERIA,
    )
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def distort(camera: CameraModel, xy: Array) -> Array:
    pts = np.concatenate([xy.reshape(-1, 2), np.ones((xy.size // 2, 1))], axis=1)
    px, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), camera.K, camera.D)
    return np.asarray(px, dtype=np.float64).reshape(xy.shape)


@dataclass(frozen=True, eq=False)
class _Patch:
    """A float crop of the image around the marker; ``origin`` is its top-left pixel."""

    img: Array
    origin: Array

    @classmethod
    def around(cls, gray: NDArray[np.uint8], corners_px: Array, sigma: float) -> _Patch:
        h, w = gray.shape
        side = float(np.max(np.linalg.norm(np.roll(corners_px, -1, 0) - corners_px, axis=1)))
        pad = 0.3 * side + 8.0
        x0 = int(max(np.floor(corners_px[:, 0].min() - pad), 0))
        y0 = int(max(np.floor(corners_px[:, 1].min() - pad), 0))
        x1 = int(min(np.ceil(corners_px[:, 0].max() + pad) + 1, w))
        y1 = int(min(np.ceil(corners_px[:, 1].max() + pad) + 1, h))
        crop = gray[y0:y1, x0:x1].astype(np.float64)
        if sigma > 0:
            crop = np.asarray(
                cv2.GaussianBlur(crop, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE), np.float64
            )
        return cls(crop, np.array([x0, y0], dtype=np.float64))

    def sample(self, px: Array) -> Array:
        """Bilinear samples at image pixel coordinates ``px`` (..., 2); NaN outside the crop."""
        h, w = self.img.shape
        x, y = px[..., 0] - self.origin[0], px[..., 1] - self.origin[1]
        inside = (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1)
        xc, yc = np.clip(x, 0, w - 1.000001), np.clip(y, 0, h - 1.000001)
        x0, y0 = np.floor(xc).astype(np.intp), np.floor(yc).astype(np.intp)
        fx, fy = xc - x0, yc - y0
        f = self.img
        top = f[y0, x0] * (1 - fx) + f[y0, x0 + 1] * fx
        bot = f[y0 + 1, x0] * (1 - fx) + f[y0 + 1, x0 + 1] * fx
        out: Array = np.where(inside, top * (1 - fy) + bot * fy, np.nan)
        return out


def _levels(
    patch: _Patch, camera: CameraModel, corners_n: Array, cells: NDArray[np.uint8]
) -> tuple[float, float]:
    """Black and white grey levels of the print, from the centres of its cells.

    Blur from neighbouring cells only ever pulls a black cell's centre up and a
    white cell's centre down, so the black level is a low percentile over the
    border cells and the white level a high percentile over the white inner
    cells. The quiet zone is not used: its width is unknown and may be narrow.
    """
    n = cells.shape[0]
    unit = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    H = cv2.getPerspectiveTransform(unit, corners_n.astype(np.float32))
    jj, ii = np.meshgrid(np.arange(n), np.arange(n))
    border = (ii == 0) | (jj == 0) | (ii == n - 1) | (jj == n - 1)
    white = (cells == 255) & ~border
    off = np.array([[0, 0], [0.15, 0], [-0.15, 0], [0, 0.15], [0, -0.15]])
    out = []
    for mask, pct in ((border, _LEVEL_PCT), (white, 100.0 - _LEVEL_PCT)):
        ab = np.stack([jj[mask] + 0.5, ii[mask] + 0.5], axis=1)
        ab = (ab[:, None, :] + off[None]).reshape(-1, 2) / n
        xy = np.asarray(
            cv2.perspectiveTransform(ab.reshape(-1, 1, 2).astype(np.float64), H), np.float64
        ).reshape(-1, 2)
        val = patch.sample(distort(camera, xy)).reshape(-1, off.shape[0]).mean(axis=1)
        val = val[np.isfinite(val)]
        out.append(float(np.percentile(val, pct)) if val.size else float("nan"))
    return out[0], out[1]


def _half_offsets(
    prof: Array, s: Array, level: float, contrast: float
) -> tuple[Array, NDArray[np.bool_]]:
    """Sub-pixel offsets (pixels) where rising profiles cross ``level``, and a valid mask."""
    cross = (prof[:, :-1] < level) & (prof[:, 1:] >= level)
    dist = np.where(cross, np.abs(s[None, :-1]), np.inf)
    i = np.argmin(dist, axis=1)
    rows = np.arange(prof.shape[0])
    valid = np.isfinite(dist[rows, i]) & np.all(np.isfinite(prof), axis=1)
    v0, v1 = prof[rows, i], prof[rows, i + 1]
    dv = np.where(v1 - v0 > 0, v1 - v0, 1.0)
    s0 = s[i] + (level - v0) / dv * (s[1] - s[0])
    # Local least-squares line through the samples within +-_FIT_HALF px of the crossing.
    w = np.abs(s[None, :] - s0[:, None]) <= _FIT_HALF
    cnt = w.sum(axis=1)
    sm = np.where(w, s[None, :], 0).sum(axis=1) / np.maximum(cnt, 1)
    vm = np.where(w, prof, 0).sum(axis=1) / np.maximum(cnt, 1)
    ds, dvv = np.where(w, s[None, :] - sm[:, None], 0), np.where(w, prof - vm[:, None], 0)
    slope = (ds * dvv).sum(axis=1) / np.maximum((ds * ds).sum(axis=1), 1e-12)
    s_fit = sm + (level - vm) / np.where(slope > 0, slope, 1.0)
    use = (cnt >= 3) & (slope > 0) & (np.abs(s_fit - s0) < 0.5)
    s0 = np.where(use, s_fit, s0)
    # A real edge: dark well below and bright well above the level on either side.
    k = int(round(0.5 / (s[1] - s[0])))
    lo = np.clip(i - k, 0, s.size - 1)
    hi = np.clip(i + 1 + k, 0, s.size - 1)
    valid &= (prof[rows, lo] < level - 0.1 * contrast) & (prof[rows, hi] > level + 0.1 * contrast)
    return s0, valid


def _edge_points(
    patch: _Patch,
    camera: CameraModel,
    a: Array,
    b: Array,
    outward: Array,
    cell_px: float,
    levels: tuple[float, float],
    reach_px: float,
) -> Array:
    """Sub-pixel points (normalised coordinates), shape (m, 2), on the edge from a to b.

    ``cell_px`` is the cell size across this edge (pixels, foreshortened); the
    profiles reach ``reach_px`` (at most 0.6 cell) to either side of the current line.
    """
    f = float(camera.K[0, 0])
    side_px = float(np.linalg.norm(b - a)) * f
    t0 = max(0.12, 4.0 / max(side_px, 1e-9))
    m = int(np.clip(side_px * (1 - 2 * t0), 6, 400))
    t = np.linspace(t0, 1 - t0, m)
    reach = min(reach_px, max(0.6 * cell_px, 1.5))
    s = np.arange(-reach, reach + 1e-9, _STEP_PX)
    base = a[None] + t[:, None] * (b - a)[None]
    pts_n = base[:, None, :] + (s[None, :, None] / f) * outward[None, None, :]
    prof = patch.sample(distort(camera, pts_n))
    s0, valid = _half_offsets(prof, s, 0.5 * (levels[0] + levels[1]), levels[1] - levels[0])
    out: Array = base[valid] + (s0[valid, None] / f) * outward[None, :]
    return out


def _fit_line(pts: Array, scale: float, min_points: int) -> Array | None:
    """Homogeneous line (nx, ny, c), unit normal, total least squares with outlier rejection.

    ``scale`` is one pixel in the units of ``pts``; None with fewer than
    ``min_points`` inliers.
    """
    keep = np.ones(pts.shape[0], dtype=bool)
    line = None
    for _ in range(4):
        if keep.sum() < max(min_points, 5):
            return None
        c = pts[keep].mean(axis=0)
        _, _, vt = np.linalg.svd(pts[keep] - c, full_matrices=False)
        normal = vt[1]
        line = np.array([normal[0], normal[1], -normal @ c])
        res = pts @ normal + line[2]
        sigma = 1.4826 * np.median(np.abs(res[keep]))
        new = np.abs(res) <= max(3.0 * sigma, 0.02 * scale)
        if np.array_equal(new, keep):
            break
        keep = new
    return line


def refine_corners(
    gray: NDArray[np.uint8], camera: CameraModel, corners_px: Array, cells: NDArray[np.uint8]
) -> Array | None:
    """Refined corners in normalised coordinates, shape (4, 2), or None."""
    corners_n = undistort(camera, corners_px)
    f = float(camera.K[0, 0])
    patch = _Patch.around(gray, corners_px, _PRESMOOTH)
    levels = _levels(patch, camera, corners_n, cells)
    if not levels[1] - levels[0] >= 20.0:
        return None
    n_cells = cells.shape[0]
    for reach in (3.0, 1.5):
        failed = 0
        centre = corners_n.mean(axis=0)
        area_px = abs(float(cv2.contourArea(corners_n.astype(np.float32)))) * f * f
        lines = []
        for k in range(4):
            a, b = corners_n[k], corners_n[(k + 1) % 4]
            length = float(np.linalg.norm(b - a))
            if length * f < 8.0:
                return None
            d = (b - a) / length
            outward = np.array([d[1], -d[0]])
            if outward @ (0.5 * (a + b) - centre) < 0:
                outward = -outward
            cell_px = area_px / (length * f) / n_cells
            pts = _edge_points(patch, camera, a, b, outward, cell_px, levels, reach)
            line = _fit_line(pts, 1.0 / f, int(0.15 * length * f))
            if line is None:
                # Too few edge points on this side (e.g. a quiet zone too narrow for the
                # blur): keep the current estimate of the side rather than fail.
                failed += 1
                line = np.array([outward[0], outward[1], -outward @ a])
            lines.append(line)
        if failed > 1:
            return None
        new = np.empty((4, 2))
        for k in range(4):
            p = np.cross(lines[k - 1], lines[k])
            if abs(p[2]) < 1e-12:
                return None
            new[k] = p[:2] / p[2]
        corners_n = new
    return corners_n
