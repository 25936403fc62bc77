"""Joint reprojection refinement of the eye-to-hand calibration.

One nonlinear least-squares problem over every marker detection of every
camera inside the static windows: the four marker corners are carried into
camera k by ``T_camK_world · T_world_flange · T_flange_marker`` and projected
with the camera's intrinsics and distortion (``cv2.projectPoints``); the
residuals are the differences to the detected (distorted) corners, in pixels,
under a soft-L1 loss. The unknowns are ``T_flange_marker`` and every
``T_camK_world``, each as a rotation vector and a translation around the
current estimate.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import CameraModel, marker_corners
from cutpipe.core.frames import invert_transform, transform_from_rt

__all__ = ["CameraDetections", "perturb", "project_corners", "refine_hand_eye"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class CameraDetections:
    """The detections of one camera, each tied to its static window.

    Attributes
    ----------
    model : CameraModel
    window : array, shape (n,), int
        Index of each detection's window in the ``T_world_flange`` stack.
    corners_px : array, shape (n, 4, 2), px
    """

    model: CameraModel
    window: IntArray
    corners_px: Array


def project_corners(
    T_cam_world: Array,
    T_world_flange: Array,
    T_flange_marker: Array,
    model: CameraModel,
    size_m: float,
) -> Array:
    """Project the marker corners of every flange pose into one camera.

    Parameters
    ----------
    T_cam_world : array, shape (4, 4)
    T_world_flange : array, shape (n, 4, 4)
    T_flange_marker : array, shape (4, 4)
    model : CameraModel
    size_m : float, m

    Returns
    -------
    array, shape (n, 4, 2), px (distorted image)
    """
    T_cam_marker = T_cam_world @ T_world_flange @ T_flange_marker
    p_marker = marker_corners(size_m)
    p_cam = (
        np.einsum("nij,kj->nki", T_cam_marker[:, :3, :3], p_marker) + T_cam_marker[:, None, :3, 3]
    )
    uv, _ = cv2.projectPoints(p_cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), model.K, model.D)
    return np.asarray(uv, dtype=np.float64).reshape(-1, 4, 2)


def perturb(T: Array, delta: Array) -> Array:
    R = Rotation.from_rotvec(delta[:3]).as_matrix() @ T[:3, :3]
    return transform_from_rt(R, T[:3, 3] + delta[3:])


@dataclass(frozen=True)
class RefineResult:
    """Outcome of :func:`refine_hand_eye` (world-from-camera poses, marker-to-flange)."""

    T_world_cam: dict[str, Array]
    T_marker_flange: Array
    residuals_px: dict[str, Array]
    nfev: int
    success: bool


def refine_hand_eye(
    T_world_flange: Array,
    detections: Mapping[str, CameraDetections],
    T_world_cam0: Mapping[str, Array],
    T_marker_flange0: Array,
    size_m: float,
    robust_scale_px: float = 1.0,
) -> RefineResult:
    """Refine every ``T_world_camK`` and ``T_marker_flange`` on the corner reprojection error.

    Parameters
    ----------
    T_world_flange : array, shape (n_windows, 4, 4)
        Mean flange pose of each static window.
    detections : dict camera -> CameraDetections
        Only the cameras to calibrate.
    T_world_cam0 : dict camera -> array, shape (4, 4)
        Start values.
    T_marker_flange0 : array, shape (4, 4)
        Start value.
    size_m : float, m
        Marker side.
    robust_scale_px : float, px
        ``f_scale`` of the soft-L1 loss.

    Returns
    -------
    RefineResult
        Residuals are per camera, shape (n, 4, 2), px, at the solution.
    """
    cams = list(detections)
    T_cam_world0 = {c: invert_transform(T_world_cam0[c]) for c in cams}
    T_flange_marker0 = invert_transform(T_marker_flange0)

    def unpack(x: Array) -> tuple[Array, dict[str, Array]]:
        T_fm = perturb(T_flange_marker0, x[:6])
        T_cw = {c: perturb(T_cam_world0[c], x[6 + 6 * i : 12 + 6 * i]) for i, c in enumerate(cams)}
        return T_fm, T_cw

    def residuals(x: Array) -> dict[str, Array]:
        T_fm, T_cw = unpack(x)
        out = {}
        for c in cams:
            d = detections[c]
            uv = project_corners(T_cw[c], T_world_flange[d.window], T_fm, d.model, size_m)
            out[c] = uv - d.corners_px
        return out

    def fun(x: Array) -> Array:
        return np.concatenate([r.ravel() for r in residuals(x).values()])

    x0 = np.zeros(6 + 6 * len(cams))
    sol = least_squares(
        fun,
        x0,
        method="trf",
        loss="soft_l1",
        f_scale=robust_scale_px,
        x_scale="jac",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=200,
    )
    T_fm, T_cw = unpack(sol.x)
    return RefineResult(
        T_world_cam={c: invert_transform(T_cw[c]) for c in cams},
        T_marker_flange=invert_transform(T_fm),
        residuals_px=residuals(sol.x),
        nfev=int(sol.nfev),
        success=bool(sol.success),
    )
