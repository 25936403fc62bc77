"""Sub-pixel refinement of a square marker's corners from its four outer edges.

See :mod:`cutpipe.ingest.aruco` for the method. Everything here works in
normalised (undistorted, pinhole) image coordinates, where the marker's edges
are straight lines, and samples the image through the camera's distortion.

The four sides are processed together: the profiles of every side are laid out
in one array of shape (4, n_profiles, n_samples), padded where a side has
fewer profiles or shorter ones, so that one distortion call, one bilinear
sampling pass, one half-level crossing pass and one batched line fit serve the
whole marker.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel

__all__ = ["distort", "refine_corners", "undistort"]

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]

_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-9)
_STEP_PX = 0.25  # profile sampling step
_LEVEL_PCT = 10.0  # percentile of the black / white cell samples taken as the grey levels
_FIT_HALF = 0.75  # half width (pixels) of the local line fit around a level crossing
_ZERO3 = np.zeros(3)


def undistort(camera: CameraModel, px: Array) -> Array:
    """Normalised coordinates, shape (n, 2), of distorted pixels ``px`` (..., 2)."""
    out = cv2.undistortPoints(
        np.ascontiguousarray(px, dtype=np.float64).reshape(-1, 1, 2),
        camera.K,
        camera.D,
        criteria=_UNDISTORT_CRITERIA,
    )
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def distort(camera: CameraModel, xy: Array) -> Array:
    """Distorted pixels of normalised coordinates ``xy`` (..., 2), same shape.

    OpenCV's model (``projectPoints`` without skew) with up to 12 coefficients
    (k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4), evaluated directly:
    ``projectPoints`` also computes Jacobians, at several times the cost.
    """
    D = np.asarray(camera.D, dtype=np.float64).ravel()
    if D.size > 12 and np.any(D[12:] != 0):  # tilted sensor: leave it to OpenCV
        pts = np.concatenate([xy.reshape(-1, 2), np.ones((xy.size // 2, 1))], axis=1)
        px, _ = cv2.projectPoints(pts, _ZERO3, _ZERO3, camera.K, camera.D)
        return np.asarray(px, dtype=np.float64).reshape(xy.shape)
    u, v = _distort_xy(camera, xy[..., 0], xy[..., 1])
    return np.stack([u, v], axis=-1)


def _pixels(camera: CameraModel, x: Array, y: Array) -> tuple[Array, Array]:
    """Distorted pixel coordinates (u, v) of normalised ``x``, ``y`` (same shape)."""
    if np.asarray(camera.D).size <= 12:
        return _distort_xy(camera, x, y)
    px = distort(camera, np.stack([x, y], axis=-1))
    return px[..., 0], px[..., 1]


def _distort_xy(camera: CameraModel, x: Array, y: Array) -> tuple[Array, Array]:
    """Distorted pixel coordinates (u, v) of normalised ``x``, ``y`` (any shape)."""
    D = np.asarray(camera.D, dtype=np.float64).ravel()
    k = np.zeros(12)
    k[: min(D.size, 12)] = D[:12]
    r2 = x * x + y * y
    r4 = r2 * r2
    radial = (1 + k[0] * r2 + k[1] * r4 + k[4] * (r4 * r2)) / (
        1 + k[5] * r2 + k[6] * r4 + k[7] * (r4 * r2)
    )
    xy2 = 2 * x * y
    xd = x * radial + k[2] * xy2 + k[3] * (r2 + 2 * x * x) + k[8] * r2 + k[9] * r4
    yd = y * radial + k[2] * (r2 + 2 * y * y) + k[3] * xy2 + k[10] * r2 + k[11] * r4
    K = camera.K
    return K[0, 0] * xd + K[0, 2], K[1, 1] * yd + K[1, 2]


@dataclass(frozen=True, eq=False)
class _Patch:
    """A float crop of the image around the marker; ``origin`` is its top-left pixel."""

    img: Array
    origin: Array

    @classmethod
    def around(cls, gray: NDArray[np.uint8], corners_px: Array) -> _Patch:
        h, w = gray.shape
        d = np.roll(corners_px, -1, 0) - corners_px
        pad = 0.3 * float(np.sqrt(np.max(d[:, 0] ** 2 + d[:, 1] ** 2))) + 8.0
        lo, hi = corners_px.min(axis=0), corners_px.max(axis=0)
        x0, y0 = max(int(np.floor(lo[0] - pad)), 0), max(int(np.floor(lo[1] - pad)), 0)
        x1, y1 = min(int(np.ceil(hi[0] + pad)) + 1, w), min(int(np.ceil(hi[1] + pad)) + 1, h)
        return cls(gray[y0:y1, x0:x1].astype(np.float64), np.array([x0, y0], dtype=np.float64))

    def sample(self, u: Array, v: Array) -> Array:
        """Bilinear samples at image pixel coordinates ``u``, ``v``; NaN outside the crop."""
        h, w = self.img.shape
        x, y = u - self.origin[0], v - self.origin[1]
        inside = (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1)
        xc = np.minimum(np.maximum(x, 0.0), w - 1.000001)
        yc = np.minimum(np.maximum(y, 0.0), h - 1.000001)
        x0, y0 = xc.astype(np.intp), yc.astype(np.intp)  # floor: both are >= 0
        fx, fy = xc - x0, yc - y0
        flat = self.img.ravel()
        i = y0 * w + x0
        top = flat[i] * (1 - fx) + flat[i + 1] * fx
        bot = flat[i + w] * (1 - fx) + flat[i + w + 1] * fx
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
    sel = np.concatenate([border.ravel().nonzero()[0], white.ravel().nonzero()[0]])
    ab = np.stack([jj.ravel()[sel] + 0.5, ii.ravel()[sel] + 0.5], axis=1)
    ab = (ab[:, None, :] + off[None]).reshape(-1, 1, 2) / n
    xy = np.asarray(cv2.perspectiveTransform(ab, H), np.float64).reshape(-1, 2)
    val = patch.sample(*_pixels(camera, xy[:, 0], xy[:, 1]))
    val = val.reshape(-1, off.shape[0]).mean(axis=1)
    n_border = int(border.sum())
    out = []
    for v, pct in ((val[:n_border], _LEVEL_PCT), (val[n_border:], 100.0 - _LEVEL_PCT)):
        v = v[np.isfinite(v)]
        out.append(float(np.percentile(v, pct)) if v.size else float("nan"))
    return out[0], out[1]


def _half_offsets(
    prof: Array, s: Array, n: NDArray[np.intp], level: float, contrast: float
) -> tuple[Array, Mask]:
    """Sub-pixel offsets (pixels) where rising profiles cross ``level``, and a valid mask.

    ``prof`` and ``s`` have shape (m, L); row r uses its first ``n[r]`` samples,
    ``prof`` is NaN and ``s`` is +inf beyond them.
    """
    rows = np.arange(prof.shape[0])
    cross = (prof[:, :-1] < level) & (prof[:, 1:] >= level)
    dist = np.where(cross, np.abs(s[:, :-1]), np.inf)
    i = np.argmin(dist, axis=1)
    valid = np.isfinite(dist[rows, i]) & (np.isfinite(prof).sum(axis=1) == n)
    v0, v1 = prof[rows, i], prof[rows, i + 1]
    dv = np.where(v1 - v0 > 0, v1 - v0, 1.0)
    s0 = s[rows, i] + (level - v0) / dv * (s[:, 1] - s[:, 0])
    # Local least-squares line through the samples within +-_FIT_HALF px of the crossing.
    w = np.abs(s - s0[:, None]) <= _FIT_HALF
    cnt = w.sum(axis=1)
    sm = np.where(w, s, 0).sum(axis=1) / np.maximum(cnt, 1)
    vm = np.where(w, prof, 0).sum(axis=1) / np.maximum(cnt, 1)
    ds, dvv = np.where(w, s - sm[:, None], 0), np.where(w, prof - vm[:, None], 0)
    slope = (ds * dvv).sum(axis=1) / np.maximum((ds * ds).sum(axis=1), 1e-12)
    s_fit = sm + (level - vm) / np.where(slope > 0, slope, 1.0)
    use = (cnt >= 3) & (slope > 0) & (np.abs(s_fit - s0) < 0.5)
    s0 = np.where(use, s_fit, s0)
    # A real edge: dark well below and bright well above the level on either side.
    k = int(round(0.5 / _STEP_PX))
    lo = np.minimum(np.maximum(i - k, 0), n - 1)
    hi = np.minimum(i + 1 + k, n - 1)
    valid &= (prof[rows, lo] < level - 0.1 * contrast) & (prof[rows, hi] > level + 0.1 * contrast)
    return s0, valid


def _fit_lines(pts: Array, valid: Mask, scale: float, min_points: NDArray[np.intp]) -> Array:
    """Homogeneous lines (nx, ny, c), shape (4, 3), unit normals, one per side.

    Total least squares with outlier rejection on the points ``pts`` (4, m, 2)
    where ``valid`` (4, m); ``scale`` is one pixel in the units of ``pts``. A
    side with fewer than ``min_points`` inliers gets a NaN line.
    """
    keep = valid.copy()
    active = np.ones(4, dtype=bool)
    lines = np.full((4, 3), np.nan)
    floor = np.maximum(min_points, 5)
    x, y = np.where(valid, pts[..., 0], 0.0), np.where(valid, pts[..., 1], 0.0)
    for _ in range(4):
        cnt = keep.sum(axis=1)
        lost = active & (cnt < floor)
        lines[lost] = np.nan
        active &= ~lost
        if not active.any():
            break
        c = np.maximum(cnt, 1)
        cx, cy = np.where(keep, x, 0).sum(axis=1) / c, np.where(keep, y, 0).sum(axis=1) / c
        dx, dy = np.where(keep, x - cx[:, None], 0), np.where(keep, y - cy[:, None], 0)
        sxx, syy, sxy = (dx * dx).sum(axis=1), (dy * dy).sum(axis=1), (dx * dy).sum(axis=1)
        theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # direction of the line
        nx, ny = -np.sin(theta), np.cos(theta)
        off = -(nx * cx + ny * cy)
        res = np.abs(x * nx[:, None] + y * ny[:, None] + off[:, None])
        med = np.sort(np.where(keep, res, np.inf), axis=1)
        rows = np.arange(4)
        sigma = 1.4826 * 0.5 * (med[rows, (c - 1) // 2] + med[rows, c // 2])
        new = valid & (res <= np.maximum(3.0 * sigma, 0.02 * scale)[:, None])
        lines[active] = np.stack([nx, ny, off], axis=1)[active]
        active &= ~np.all(new == keep, axis=1)
        keep = np.where(active[:, None], new, keep)
    return lines


def _edge_lines(
    patch: _Patch,
    camera: CameraModel,
    corners_n: Array,
    n_cells: int,
    levels: tuple[float, float],
    reach_px: float,
) -> Array | None:
    """The four side lines (4, 3) fitted to edge points, or None when two sides fail.

    Side k runs from corner k to corner k + 1. Profiles reach ``reach_px`` (at
    most 0.6 cell, foreshortened) to either side of the current side.
    """
    f = float(camera.K[0, 0])
    a = corners_n
    ab = np.roll(corners_n, -1, axis=0) - a
    length = np.sqrt(ab[:, 0] ** 2 + ab[:, 1] ** 2)
    side_px = length * f
    if np.any(side_px < 8.0):
        return None
    outward = np.stack([ab[:, 1], -ab[:, 0]], axis=1) / length[:, None]
    mid = a + 0.5 * ab - corners_n.mean(axis=0)
    outward[(outward * mid).sum(axis=1) < 0] *= -1
    area_px = abs(float(cv2.contourArea(corners_n.astype(np.float32)))) * f * f
    cell_px = area_px / side_px / n_cells
    t0 = np.maximum(0.12, 4.0 / side_px)
    m = np.clip(side_px * (1 - 2 * t0), 6, 400).astype(np.intp)
    s_list = [
        np.arange(-r, r + 1e-9, _STEP_PX)
        for r in np.minimum(reach_px, np.maximum(0.6 * cell_px, 1.5))
    ]
    n = np.array([len(v) for v in s_list], dtype=np.intp)
    P, L = int(m.max()), int(n.max())
    s = np.full((4, L), np.inf)
    for k, v in enumerate(s_list):
        s[k, : n[k]] = v
    # Profile j of side k at t = t0 + j (1 - 2 t0) / (m - 1), as np.linspace.
    j = np.arange(P)[None, :]
    row_ok = j < m[:, None]
    t = t0[:, None] + j * (((1 - t0) - t0) / (m - 1))[:, None]
    t[np.arange(4), m - 1] = 1 - t0
    base = a[:, None, :] + t[..., None] * ab[:, None, :]  # (4, P, 2)
    s_f = np.where(np.isfinite(s), s, 0.0)[:, None, :] / f
    x = base[:, :, None, 0] + s_f * outward[:, None, None, 0]  # (4, P, L)
    y = base[:, :, None, 1] + s_f * outward[:, None, None, 1]
    ok = row_ok[:, :, None] & np.isfinite(s)[:, None, :]
    prof = np.where(ok, patch.sample(*_pixels(camera, x, y)), np.nan)
    s_rows = np.broadcast_to(s[:, None, :], (4, P, L)).reshape(4 * P, L)
    n_rows = np.broadcast_to(n[:, None], (4, P)).reshape(-1)
    s0, valid = _half_offsets(
        prof.reshape(4 * P, L), s_rows, n_rows, 0.5 * (levels[0] + levels[1]), levels[1] - levels[0]
    )
    valid = valid.reshape(4, P) & row_ok
    edge = base + (np.where(valid, s0.reshape(4, P), 0.0) / f)[..., None] * outward[:, None, :]
    lines = _fit_lines(edge, valid, 1.0 / f, (0.15 * side_px).astype(np.intp))
    failed = np.isnan(lines[:, 0])
    if failed.sum() > 1:
        return None
    # Too few edge points on one side (e.g. a quiet zone too narrow for the blur):
    # keep the current estimate of that side rather than fail.
    lines[failed, :2] = outward[failed]
    lines[failed, 2] = -(outward[failed] * a[failed]).sum(axis=1)
    return lines


def refine_corners(
    gray: NDArray[np.uint8], camera: CameraModel, corners_px: Array, cells: NDArray[np.uint8]
) -> Array | None:
    """Refined corners in normalised coordinates, shape (4, 2), or None.

    Parameters
    ----------
    gray : array, shape (H, W), uint8
    camera : CameraModel
    corners_px : array, shape (4, 2), pixels
        Coarse corners (distorted image coordinates) in ``detectMarkers`` order.
    cells : array, shape (n + 2, n + 2), uint8
        The marker's cells, 255 white / 0 black, border included.
    """
    corners_n = undistort(camera, corners_px)
    patch = _Patch.around(gray, corners_px)
    levels = _levels(patch, camera, corners_n, cells)
    if not levels[1] - levels[0] >= 20.0:
        return None
    for reach in (3.0, 1.5):
        lines = _edge_lines(patch, camera, corners_n, cells.shape[0], levels, reach)
        if lines is None:
            return None
        # Corner k is where side k - 1 meets side k.
        p, q = np.roll(lines, 1, axis=0), lines
        w = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
        if np.any(np.abs(w) < 1e-12):
            return None
        corners_n = np.stack(
            [
                (p[:, 1] * q[:, 2] - p[:, 2] * q[:, 1]) / w,
                (p[:, 2] * q[:, 0] - p[:, 0] * q[:, 2]) / w,
            ],
            axis=1,
        )
    return corners_n
