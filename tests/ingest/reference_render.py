"""An independent second marker renderer, used only by tests and benchmarks.

It is built differently from :mod:`cutpipe.synth.render` on purpose, so that
accuracy tests do not validate the detector against the very renderer it was
tuned on:

* the plate is drawn at ``factor`` x resolution in the *undistorted* image by
  ``cv2.warpPerspective`` of a high-resolution texture (a homography),
* the lens distortion is applied by ``cv2.remap`` with maps computed by our
  own Newton inversion of plumb_bob (on the low-resolution grid, then
  bilinearly upsampled, like ``initUndistortRectifyMap`` maps),
* pixels integrate by ``cv2.resize(..., INTER_AREA)`` down to camera resolution,
* the optical blur is a pillbox (defocus disc), not a Gaussian,
* the background is drawn shapes on a gradient, the illumination has a linear
  gradient, the noise is signal-dependent, and the image goes through JPEG.

Also holds :func:`random_marker_pose`, the pose sampler shared by the
detection tests and benchmarks.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import CameraModel, MarkerSpec
from cutpipe.synth.render import marker_visible

__all__ = [
    "distort_normalised",
    "random_marker_pose",
    "render_reference",
    "reference_camera",
    "undistort_newton",
]

Array = NDArray[np.float64]


def reference_camera(width: int = 1280, height: int = 720) -> CameraModel:
    """The camera of the accuracy targets: fx ~ 900 px, plumb_bob k1 = -0.12, k2 = 0.05."""
    K = np.array([[905.0, 0.0, 646.0], [0.0, 902.0, 357.0], [0.0, 0.0, 1.0]])
    D = np.array([-0.12, 0.05, 0.0008, -0.0006, 0.0])
    return CameraModel(K=K, D=D, width=width, height=height)


def random_marker_pose(
    camera: CameraModel,
    spec: MarkerSpec,
    distance_m: float,
    rng: np.random.Generator,
    max_tilt_deg: float = 60.0,
) -> NDArray[np.float64]:
    """A random visible ``T_cam_marker`` at about ``distance_m``, tilted up to ``max_tilt_deg``."""
    fx, fy = camera.K[0, 0], camera.K[1, 1]
    for _ in range(1000):
        z = distance_m * rng.uniform(0.95, 1.05)
        x = z * rng.uniform(-0.7, 0.7) * (camera.width / 2) / fx
        y = z * rng.uniform(-0.7, 0.7) * (camera.height / 2) / fy
        tilt = np.radians(rng.uniform(0.0, max_tilt_deg))
        az = rng.uniform(0, 2 * np.pi)
        R = (
            Rotation.from_euler("x", np.pi)
            * Rotation.from_rotvec(tilt * np.array([np.cos(az), np.sin(az), 0.0]))
            * Rotation.from_euler("z", rng.uniform(-np.pi, np.pi))
        )
        T = np.eye(4)
        T[:3, :3] = R.as_matrix()
        T[:3, 3] = [x, y, z]
        if marker_visible(camera, T, spec, min_cos=0.45, margin_px=30.0):
            return T
    raise RuntimeError("no visible pose found")


def distort_normalised(D: Array, xy: Array) -> Array:
    """plumb_bob distortion of normalised points, shape (..., 2)."""
    k1, k2, p1, p2, k3 = (list(D) + [0.0] * 5)[:5]
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def undistort_newton(D: Array, xy_d: Array, iters: int = 12) -> Array:
    """Invert :func:`distort_normalised` by Newton's method (numerical Jacobian)."""
    xy = xy_d.copy()
    h = 1e-7
    for _ in range(iters):
        f = distort_normalised(D, xy) - xy_d
        jx = (distort_normalised(D, xy + [h, 0]) - distort_normalised(D, xy - [h, 0])) / (2 * h)
        jy = (distort_normalised(D, xy + [0, h]) - distort_normalised(D, xy - [0, h])) / (2 * h)
        det = jx[..., 0] * jy[..., 1] - jy[..., 0] * jx[..., 1]
        dx = (jy[..., 1] * f[..., 0] - jy[..., 0] * f[..., 1]) / det
        dy = (-jx[..., 1] * f[..., 0] + jx[..., 0] * f[..., 1]) / det
        xy[..., 0] -= dx
        xy[..., 1] -= dy
    return xy


def _background(camera: CameraModel, rng: np.random.Generator) -> NDArray[np.float32]:
    w, h = camera.width, camera.height
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    a, b = rng.uniform(-40, 40, 2)
    bg = (120 + a * (xx / w - 0.5) + b * (yy / h - 0.5)).astype(np.float32)
    for _ in range(40):
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(5, 90)), int(rng.integers(5, 90)))
        cv2.ellipse(
            bg, c, axes, float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(50, 190)), -1
        )
    bg += rng.normal(0, 6, bg.shape).astype(np.float32)
    return np.asarray(cv2.GaussianBlur(bg, (0, 0), 1.5), dtype=np.float32)


def _pillbox(radius: float) -> NDArray[np.float32]:
    """A normalised defocus disc kernel of ``radius`` pixels (area-sampled)."""
    r = int(np.ceil(radius)) + 1
    s = 8
    g = (np.arange(-r * s, (r + 1) * s) + 0.5) / s - 0.5
    xx, yy = np.meshgrid(g, g)
    disc = (xx**2 + yy**2 <= radius**2).astype(np.float32)
    k = cv2.resize(disc, (2 * r + 1, 2 * r + 1), interpolation=cv2.INTER_AREA)
    return np.asarray(k / k.sum(), dtype=np.float32)


def render_reference(
    camera: CameraModel,
    T_cam_marker: Array,
    spec: MarkerSpec,
    rng: np.random.Generator,
    *,
    margin_cells: float = 1.0,
    blur_px: float = 0.8,
    noise_std: float = 2.5,
    gain: float = 1.0,
    gradient: float = 0.15,
    jpeg_quality: int = 80,
    factor: int = 8,
) -> NDArray[np.uint8]:
    """Render the marker with the independent pipeline; returns the JPEG-decoded gray image.

    ``blur_px`` is the radius of the defocus disc divided by 1.5 (so a similar
    edge width to a Gaussian of that sigma); ``gradient`` the relative
    illumination change across the image.
    """
    F = factor
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec.dictionary))
    n = int(d.markerSize) + 2
    tpc = 32  # texels per cell
    cells = cv2.aruco.generateImageMarker(d, spec.marker_id, n, borderBits=1)
    tex = np.kron(cells.astype(np.float32) / 255.0, np.ones((tpc, tpc), np.float32))
    m = int(round(margin_cells * tpc))
    tex = cv2.copyMakeBorder(tex, m, m, m, m, cv2.BORDER_CONSTANT, value=1.0)
    Np = tex.shape[0]
    texel = spec.size_m / (n * tpc)
    img = _background(camera, rng)
    T = np.asarray(T_cam_marker, dtype=np.float64)
    R, t = T[:3, :3], T[:3, 3]
    half = Np * texel / 2
    if float(R[:, 2] @ -t) > 0:
        # ROI in the distorted image.
        edge = np.linspace(-half, half, 9)
        ring = np.array(
            [[u, v, 0.0] for u in edge for v in (-half, half)]
            + [[u, v, 0.0] for v in edge for u in (-half, half)]
        )
        p_cam = ring @ R.T + t
        px, _ = cv2.projectPoints(p_cam, np.zeros(3), np.zeros(3), camera.K, camera.D)
        px = px.reshape(-1, 2)
        pad = int(np.ceil(2 * blur_px)) + 6
        x0 = max(int(np.floor(px[:, 0].min())) - pad, 0)
        y0 = max(int(np.floor(px[:, 1].min())) - pad, 0)
        x1 = min(int(np.ceil(px[:, 0].max())) + pad + 1, camera.width)
        y1 = min(int(np.ceil(px[:, 1].max())) + pad + 1, camera.height)
        w, h = x1 - x0, y1 - y0
        # Undistortion map on the low-res grid with one extra pixel around, then upsampled.
        gx, gy = np.meshgrid(np.arange(x0 - 1, x1 + 1.0), np.arange(y0 - 1, y1 + 1.0))
        Kinv = np.linalg.inv(camera.K)
        xd = np.stack([Kinv[0, 0] * gx + Kinv[0, 2], Kinv[1, 1] * gy + Kinv[1, 2]], axis=-1)
        xu = undistort_newton(camera.D, xd)
        qx = camera.K[0, 0] * xu[..., 0] + camera.K[0, 2]
        qy = camera.K[1, 1] * xu[..., 1] + camera.K[1, 2]
        size = ((w + 2) * F, (h + 2) * F)
        mx = cv2.resize(qx.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)[F:-F, F:-F]
        my = cv2.resize(qy.astype(np.float32), size, interpolation=cv2.INTER_LINEAR)[F:-F, F:-F]
        # Canvas: the undistorted image at F x resolution over the map's range.
        q0x, q0y = float(np.floor(mx.min())) - 2, float(np.floor(my.min())) - 2
        cw = int(np.ceil((mx.max() - q0x + 3) * F))
        ch = int(np.ceil((my.max() - q0y + 3) * F))
        S = np.array([[F, 0, (0.5 - q0x) * F - 0.5], [0, F, (0.5 - q0y) * F - 0.5], [0, 0, 1]])
        A = np.array(
            [[texel, 0, (0.5 - Np / 2) * texel], [0, -texel, (Np / 2 - 0.5) * texel], [0, 0, 1]]
        )
        M = S @ camera.K @ np.column_stack([R[:, 0], R[:, 1], t]) @ A
        plate = cv2.warpPerspective(
            tex,
            M,
            (cw, ch),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0.0,
        )
        alpha = cv2.warpPerspective(
            np.ones_like(tex),
            M,
            (cw, ch),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0.0,
        )
        cx = ((mx - q0x + 0.5) * F - 0.5).astype(np.float32)
        cy = ((my - q0y + 0.5) * F - 0.5).astype(np.float32)
        plate_d = cv2.remap(plate, cx, cy, cv2.INTER_LINEAR, borderValue=0.0)
        alpha_d = cv2.remap(alpha, cx, cy, cv2.INTER_LINEAR, borderValue=0.0)
        bg_hi = cv2.resize(img[y0:y1, x0:x1], (w * F, h * F), interpolation=cv2.INTER_NEAREST)
        black, white = 30.0, 215.0
        hi = alpha_d * (black + (white - black) * plate_d) + (1 - alpha_d) * bg_hi
        img[y0:y1, x0:x1] = cv2.resize(hi, (w, h), interpolation=cv2.INTER_AREA)
    if blur_px > 0:
        img = cv2.filter2D(img, -1, _pillbox(1.5 * blur_px), borderType=cv2.BORDER_REFLECT)
    hh, ww = img.shape
    yy, xx = np.mgrid[0:hh, 0:ww].astype(np.float32)
    ang = rng.uniform(0, 2 * np.pi)
    illum = 1 + gradient * ((xx / ww - 0.5) * np.cos(ang) + (yy / hh - 0.5) * np.sin(ang))
    img = img * illum * np.float32(gain)
    img += (
        rng.standard_normal(img.shape).astype(np.float32)
        * np.float32(noise_std)
        * np.sqrt(np.maximum(img, 0) / 128.0)
    )
    gray = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    ok, buf = cv2.imencode(".jpg", gray, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
    assert ok
    out: NDArray[np.uint8] = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return out
