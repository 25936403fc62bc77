"""Physically faithful rendering of the knife's ArUco marker into a camera image.

The renderer integrates the scene over every pixel's area. OpenCV's convention
holds throughout: integer pixel coordinates are pixel *centres*, so pixel
``(u, v)`` covers ``[u - 0.5, u + 0.5] x [v - 0.5, v + 0.5]``. For each
sub-sample of a pixel the ray is found by exactly undistorting through the
camera's plumb_bob model (iterated to convergence) and intersected with the
marker plane; the marker texture is looked up there. Pixels whose footprint
lies inside one texture cell are uniform and need a single sample; only
pixels whose footprint straddles a cell or plate boundary are supersampled,
which gives the same image as supersampling everything, much faster.

The marker frame is OpenCV's ArUco frame (docs/contract.md): origin at the centre of
the black square, z out of the printed face, x right and y up in the printed
image. The printed plate is the marker (1 border bit) with a white quiet zone
of ``margin_cells`` cells around it; everything else is a textured grey
background.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel, MarkerSpec, marker_corners

__all__ = ["encode_image", "marker_texture", "marker_visible", "render_marker_image"]

Array = NDArray[np.float64]

#: Intensity (0..255, before gain) of the printed black and white.
BLACK_LEVEL = 25.0
WHITE_LEVEL = 225.0
_SUPERSAMPLE = 4
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-9)


def marker_texture(spec: MarkerSpec) -> NDArray[np.uint8]:
    """The marker's cells, one pixel per cell, 1 border bit, 255 white / 0 black.

    Returns
    -------
    cells : array, shape (n + 2, n + 2), uint8
        ``n`` is the dictionary's marker size; row 0 is the top of the printed image.
    """
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec.dictionary))
    n = int(dictionary.markerSize) + 2
    cells = cv2.aruco.generateImageMarker(dictionary, spec.marker_id, n, borderBits=1)
    return np.asarray(cells, dtype=np.uint8)


def _undistort_normalised(camera: CameraModel, px: Array) -> Array:
    """Normalised (pinhole) coordinates, shape (n, 2), of distorted pixels (n, 2)."""
    if px.shape[0] == 0:
        return np.zeros((0, 2))
    out = cv2.undistortPoints(
        px.reshape(-1, 1, 2), camera.K, camera.D, criteria=_UNDISTORT_CRITERIA
    )
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _plane_coords(rays: Array, T_cam_marker: Array) -> tuple[Array, NDArray[np.bool_]]:
    """Marker-plane coordinates (m), shape (n, 2), of normalised rays (n, 2); and a hit mask."""
    R = T_cam_marker[:3, :3]
    t = T_cam_marker[:3, 3]
    normal = R[:, 2]
    d = np.concatenate([rays, np.ones((rays.shape[0], 1))], axis=1)
    denom = d @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (normal @ t) / denom
    hit = np.isfinite(lam) & (lam > 0)
    lam = np.where(hit, lam, 0.0)
    p_marker = (d * lam[:, None] - t) @ R  # R^T (p - t), row-wise
    return p_marker[:, :2], hit


def _project(camera: CameraModel, p_cam: Array) -> Array:
    """Distorted pixel coordinates, shape (n, 2), of camera-frame points (n, 3), z > 0."""
    px, _ = cv2.projectPoints(p_cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), camera.K, camera.D)
    return np.asarray(px, dtype=np.float64).reshape(-1, 2)


def _plate_half(spec: MarkerSpec, margin_cells: float) -> tuple[float, float, int]:
    """Half side of the black square and of the plate (m), and cells per side."""
    n = marker_texture(spec).shape[0]
    cell = spec.size_m / n
    return spec.size_m / 2.0, spec.size_m / 2.0 + margin_cells * cell, n


def _roi(
    camera: CameraModel, T_cam_marker: Array, plate_half: float, pad: int
) -> tuple[int, int, int, int] | None:
    """Pixel box ``(x0, y0, x1, y1)`` (exclusive ends) holding the plate, or None."""
    s = np.linspace(-plate_half, plate_half, 17)
    e = np.full_like(s, plate_half)
    u = np.concatenate([s, e, s[::-1], -e])
    v = np.concatenate([e, s[::-1], -e, s])
    p_cam = np.stack([u, v, np.zeros_like(u), np.ones_like(u)], axis=1) @ T_cam_marker.T
    if np.all(p_cam[:, 2] <= 1e-6):
        return None
    if np.any(p_cam[:, 2] <= 1e-6):
        return 0, 0, camera.width, camera.height
    xy = p_cam[:, :2] / p_cam[:, 2:3]
    # Beyond the field of view the distortion polynomial may fold back: send such
    # points far out along their own direction instead of trusting the polynomial.
    corners = np.array(
        [[0, 0], [camera.width, 0], [0, camera.height], [camera.width, camera.height]]
    )
    r_max = 1.05 * np.max(np.linalg.norm(_undistort_normalised(camera, corners - 0.5), axis=1))
    r = np.linalg.norm(xy, axis=1)
    px = _project(camera, np.concatenate([xy, np.ones((xy.shape[0], 1))], axis=1))
    far = r > r_max
    if np.any(far):
        centre = camera.K[:2, 2]
        px[far] = centre + xy[far] / r[far, None] * 1e6
    x0 = max(int(np.floor(px[:, 0].min())) - pad, 0)
    y0 = max(int(np.floor(px[:, 1].min())) - pad, 0)
    x1 = min(int(np.ceil(px[:, 0].max())) + pad + 1, camera.width)
    y1 = min(int(np.ceil(px[:, 1].max())) + pad + 1, camera.height)
    if x1 <= x0 or y1 <= y0:
        return None
    return x0, y0, x1, y1


def _background(camera: CameraModel, rng: np.random.Generator) -> NDArray[np.float32]:
    """A textured grey background, shape (H, W), intensities about 60..180."""
    w, h = camera.width, camera.height
    coarse = rng.uniform(70.0, 170.0, (h // 48 + 3, w // 48 + 3)).astype(np.float32)
    fine = rng.normal(0.0, 10.0, (h // 3 + 2, w // 3 + 2)).astype(np.float32)
    bg = np.asarray(cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC), np.float32)
    bg += np.asarray(cv2.resize(fine, (w, h), interpolation=cv2.INTER_LINEAR), np.float32)
    return np.asarray(bg, dtype=np.float32)


def _shade(
    uv: Array, hit: NDArray[np.bool_], cells: NDArray[np.uint8], half: float, plate: float
) -> Array:
    """Reflectance (0 black .. 1 white) at plane points (n, 2); NaN off the plate."""
    n = cells.shape[0]
    cell = 2.0 * half / n
    u, v = uv[:, 0], uv[:, 1]
    on_plate = hit & (np.abs(u) <= plate) & (np.abs(v) <= plate)
    col = np.floor((u + half) / cell).astype(np.int64)
    row = np.floor((half - v) / cell).astype(np.int64)
    in_marker = on_plate & (col >= 0) & (col < n) & (row >= 0) & (row < n)
    out = np.where(on_plate, 1.0, np.nan)
    out[in_marker] = cells[row[in_marker], col[in_marker]] / 255.0
    return out


def render_marker_image(
    camera: CameraModel,
    T_cam_marker: NDArray[np.float64],
    spec: MarkerSpec,
    rng: np.random.Generator,
    *,
    margin_cells: float = 1.0,
    blur_px: float = 0.6,
    noise_std: float = 2.0,
    gain: float = 1.0,
    background: NDArray[np.floating] | None = None,
) -> NDArray[np.uint8]:
    """Render the marker plate seen by ``camera`` at pose ``T_cam_marker``.

    Parameters
    ----------
    camera : CameraModel
        Intrinsics and plumb_bob distortion; the image is ``(height, width)``.
    T_cam_marker : array, shape (4, 4), metres
        Pose of the marker frame in the camera's optical frame.
    spec : MarkerSpec
        Dictionary, id and side of the black square (m).
    rng : numpy.random.Generator
        Source of the background texture (when none is given) and of the noise.
    margin_cells : float
        Width of the white quiet zone around the black square, in cells.
    blur_px : float
        Standard deviation of the Gaussian optical blur, pixels (0: none).
    noise_std : float
        Standard deviation of additive Gaussian noise, grey levels.
    gain : float
        Illumination gain applied to the whole image.
    background : array, shape (H, W), optional
        Grey levels of the scene behind the plate; textured grey when omitted.

    Returns
    -------
    gray : array, shape (H, W), uint8
    """
    T = np.asarray(T_cam_marker, dtype=np.float64)
    if background is None:
        img = _background(camera, rng)
    else:
        img = np.array(background, dtype=np.float32, copy=True)
    half, plate, _ = _plate_half(spec, margin_cells)
    t = T[:3, 3]
    facing = float(T[:3, 2] @ -t) > 0.0
    pad = int(np.ceil(3.0 * blur_px)) + 3
    roi = _roi(camera, T, plate, pad) if facing else None
    if roi is not None:
        _paint_plate(img, camera, T, spec, margin_cells, roi)
    if blur_px > 0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), sigmaX=blur_px, sigmaY=blur_px), np.float32)
    img = img * np.float32(gain)
    if noise_std > 0:
        img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(noise_std)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _paint_plate(
    img: NDArray[np.float32],
    camera: CameraModel,
    T: Array,
    spec: MarkerSpec,
    margin_cells: float,
    roi: tuple[int, int, int, int],
) -> None:
    """Replace, in place, the pixels of ``roi`` by their area integral of the scene."""
    cells = marker_texture(spec)
    half, plate, n = _plate_half(spec, margin_cells)
    x0, y0, x1, y1 = roi
    xs, ys = np.meshgrid(np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1)
    uv, hit = _plane_coords(_undistort_normalised(camera, centres), T)
    h, w = ys.shape
    # Footprint of each pixel on the plane from finite differences of the centre map.
    uu, vv = uv[:, 0].reshape(h, w), uv[:, 1].reshape(h, w)
    ext = []
    for comp in (uu, vv):
        if h > 1 and w > 1:
            gy, gx = np.gradient(comp)
        else:
            gx = gy = np.full_like(comp, np.inf)
        ext.append((0.55 * (np.abs(gx) + np.abs(gy))).ravel() + 1e-12)
    edges = np.concatenate([[-plate], -half + np.arange(n + 1) * (2 * half / n), [plate]])
    uniform = hit.copy()
    for comp, e in zip((uv[:, 0], uv[:, 1]), ext, strict=True):
        uniform &= np.searchsorted(edges, comp - e) == np.searchsorted(edges, comp + e)
        uniform &= np.isfinite(e)
    bg = img[y0:y1, x0:x1].astype(np.float64).ravel()
    refl = _shade(uv, hit, cells, half, plate)
    value = np.where(np.isnan(refl), bg, BLACK_LEVEL + (WHITE_LEVEL - BLACK_LEVEL) * refl)
    # Supersample the pixels that straddle a boundary (or whose footprint is unknown).
    idx = np.flatnonzero(~uniform)
    if idx.size:
        k = _SUPERSAMPLE
        off = (np.arange(k) + 0.5) / k - 0.5
        ox, oy = np.meshgrid(off, off)
        sub = (centres[idx, None, :] + np.stack([ox.ravel(), oy.ravel()], axis=1)[None]).reshape(
            -1, 2
        )
        suv, shit = _plane_coords(_undistort_normalised(camera, sub), T)
        srefl = _shade(suv, shit, cells, half, plate).reshape(idx.size, k * k)
        sval = np.where(
            np.isnan(srefl), bg[idx, None], BLACK_LEVEL + (WHITE_LEVEL - BLACK_LEVEL) * srefl
        )
        value[idx] = sval.mean(axis=1)
    img[y0:y1, x0:x1] = value.reshape(h, w).astype(np.float32)


def marker_visible(
    camera: CameraModel,
    T_cam_marker: NDArray[np.float64],
    spec: MarkerSpec,
    min_cos: float = 0.3,
    *,
    margin_px: float = 10.0,
) -> bool:
    """Whether the marker is in front of, facing, and fully inside the camera's image.

    Parameters
    ----------
    camera : CameraModel
    T_cam_marker : array, shape (4, 4), metres
    spec : MarkerSpec
    min_cos : float
        Least cosine between the marker's z axis and the direction to the camera.
    margin_px : float
        Least distance (pixels) of the four corners from the image border.
    """
    T = np.asarray(T_cam_marker, dtype=np.float64)
    t = T[:3, 3]
    dist = float(np.linalg.norm(t))
    if dist <= 0 or float(T[:3, 2] @ -t) / dist < min_cos:
        return False
    obj = np.c_[marker_corners(spec.size_m), np.ones(4)]
    p_cam = obj @ T.T
    if np.any(p_cam[:, 2] <= 1e-6):
        return False
    xy = p_cam[:, :2] / p_cam[:, 2:3]
    corners = np.array(
        [[0, 0], [camera.width, 0], [0, camera.height], [camera.width, camera.height]]
    )
    r_max = np.max(np.linalg.norm(_undistort_normalised(camera, corners - 0.5), axis=1))
    if np.any(np.linalg.norm(xy, axis=1) > r_max):
        return False
    px = _project(camera, p_cam[:, :3])
    inside = (
        (px[:, 0] >= margin_px)
        & (px[:, 0] <= camera.width - 1 - margin_px)
        & (px[:, 1] >= margin_px)
        & (px[:, 1] <= camera.height - 1 - margin_px)
    )
    return bool(np.all(inside))


def encode_image(gray: NDArray[np.uint8], fmt: str = "jpeg", quality: int = 90) -> bytes:
    """Encode a gray image as ``jpeg`` (with ``quality``, 0..100) or lossless ``png``."""
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", gray, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    elif fmt == "png":
        ok, buf = cv2.imencode(".png", gray)
    else:
        raise ValueError(f"encode_image: unsupported format {fmt!r}, expected 'jpeg' or 'png'")
    if not ok:
        raise ValueError(f"encode_image: OpenCV could not encode a {gray.shape} image as {fmt}")
    return bytes(buf.tobytes())
