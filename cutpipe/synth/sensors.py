"""Sensor models: the F/T sensor and the two cameras.

The sensor reads the sum of the external wrenches on the tool below it, at
the origin of S and in S: gravity ``m g``, the inertial term ``−m a`` (centre
of mass approximated by the flange acceleration) and the contact force at the
blade point, plus the bias and white noise. Cameras render the marker at
their own frame times; a frame where the marker is not visible (or occluded)
shows the background only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.constants import GRAVITY_WORLD
from cutpipe.core.frames import invert_transform
from cutpipe.synth.scene import Scene

__all__ = [
    "ImageRenderParams",
    "camera_frame_times_ns",
    "contact_wrench_flange",
    "gravity_wrench_sensor",
    "image_frames",
    "load_wrench_sensor",
    "make_background",
    "T_cam_marker_series",
]

Array = NDArray[np.float64]
ProgressFn = Callable[[int], None]


def _R_world_sensor(scene: Scene, R_world_flange: Array) -> Array:
    out: Array = R_world_flange @ scene.T_flange_sensor[:3, :3]
    return out


def load_wrench_sensor(scene: Scene, R_world_flange: Array, a_world: Array) -> Array:
    """Gravity and inertial load of the tool at S, in S: ``m R_sensor_world (g − a)``.

    Parameters
    ----------
    R_world_flange : array, shape (n, 3, 3)
    a_world : array, shape (n, 3), m/s²
        Pass zeros for the gravity load alone.

    Returns
    -------
    wrench_sensor : array, shape (n, 6), N and N·m (``fx, fy, fz, tx, ty, tz``)
    """
    R_ws = _R_world_sensor(scene, R_world_flange)
    f = scene.mass_kg * np.einsum("nji,nj->ni", R_ws, GRAVITY_WORLD[None, :] - a_world)
    tau = np.cross(scene.com_sensor_m[None, :], f)
    out: Array = np.hstack([f, tau])
    return out


def gravity_wrench_sensor(scene: Scene, R_world_flange: Array) -> Array:
    """Gravity load ``(m R_sensor_world g, c × m R_sensor_world g)``, shape (n, 6)."""
    return load_wrench_sensor(scene, R_world_flange, np.zeros((len(R_world_flange), 3)))


def contact_wrench_sensor(scene: Scene, R_world_flange: Array, force_world: Array) -> Array:
    """Contact force at the blade point as a wrench at S, in S, shape (n, 6)."""
    R_ws = _R_world_sensor(scene, R_world_flange)
    f = np.einsum("nji,nj->ni", R_ws, force_world)
    T_sensor_flange = invert_transform(scene.T_flange_sensor)
    p = T_sensor_flange[:3, :3] @ scene.p_blade_flange + T_sensor_flange[:3, 3]
    out: Array = np.hstack([f, np.cross(p[None, :], f)])
    return out


def contact_wrench_flange(scene: Scene, R_world_flange: Array, force_world: Array) -> Array:
    """Contact force at the blade point as a wrench at E, in E, shape (n, 6).

    This is the true compensated wrench: what the pipeline should recover
    after moving the raw wrench to E and removing bias and gravity.
    """
    f = np.einsum("nji,nj->ni", R_world_flange, force_world)
    out: Array = np.hstack([f, np.cross(scene.p_blade_flange[None, :], f)])
    return out


def camera_frame_times_ns(
    t0_ns: int, duration_s: float, rate_hz: float, phase_s: float
) -> NDArray[np.int64]:
    """Frame stamps of one camera, ns: ``t0 + phase + j / rate`` within the recording."""
    n = int(np.floor((duration_s - phase_s) * rate_hz)) + 1
    j = np.arange(max(n, 0), dtype=np.int64)
    t = t0_ns + int(round(phase_s * 1e9)) + np.round(j * (1e9 / rate_hz)).astype(np.int64)
    out: NDArray[np.int64] = t[t <= t0_ns + int(round(duration_s * 1e9))]
    return out


def T_cam_marker_series(scene: Scene, cam: int, x_world: Array, R_world_flange: Array) -> Array:
    """True ``T_camK_marker`` for flange poses, shape (n, 4, 4); ``cam`` is 0 or 1."""
    n = len(x_world)
    T_world_flange = np.zeros((n, 4, 4))
    T_world_flange[:, :3, :3] = R_world_flange
    T_world_flange[:, :3, 3] = x_world
    T_world_flange[:, 3, 3] = 1.0
    out: Array = invert_transform(scene.T_world_cam[cam]) @ T_world_flange @ scene.T_flange_marker
    return out


def make_background(width: int, height: int, rng: np.random.Generator) -> NDArray[np.uint8]:
    """A smooth grey background with a few soft blobs, shape (height, width), uint8."""
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    gx, gy = rng.uniform(-40.0, 40.0, size=2)
    img = 120.0 + gx * (xx / width - 0.5) + gy * (yy / height - 0.5)
    for _ in range(4):
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        r = rng.uniform(0.1, 0.3) * width
        img += rng.uniform(-30.0, 30.0) * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * r * r))
    out: NDArray[np.uint8] = np.clip(np.round(img), 0, 255).astype(np.uint8)
    return out


@dataclass(frozen=True)
class ImageRenderParams:
    """Rendering and encoding of the camera images."""

    blur_px: float = 0.6
    noise_std: float = 2.0
    jpeg_quality: int = 90


def image_frames(
    scene: Scene,
    cam: int,
    T_cam_marker: Array,
    visible: NDArray[np.bool_],
    background: NDArray[np.uint8],
    rng: np.random.Generator,
    params: ImageRenderParams,
    progress: ProgressFn | None = None,
) -> Iterator[bytes]:
    """Render and JPEG-encode the frames of one camera, lazily, in order.

    Parameters
    ----------
    T_cam_marker : array, shape (n, 4, 4)
    visible : array, shape (n,), bool
        Frames where this is False show the background (plus noise) only.
    rng : numpy Generator
        Used in frame order, so the output depends only on its seed.
    progress : callable, optional
        Called with 1 after each frame.
    """
    from cutpipe.synth.render import encode_image, render_marker_image

    camera = scene.cameras[cam]
    background_f = background.astype(np.float32)
    for T, vis in zip(T_cam_marker, visible, strict=True):
        if vis:
            gray = render_marker_image(
                camera,
                T,
                scene.marker,
                rng,
                blur_px=params.blur_px,
                noise_std=params.noise_std,
                background=background_f,
            )
        else:
            noise = rng.normal(0.0, params.noise_std, size=background.shape)
            gray = np.clip(np.round(background + noise), 0, 255).astype(np.uint8)
        yield encode_image(gray, fmt="jpeg", quality=params.jpeg_quality)
        if progress is not None:
            progress(1)
