"""Per-camera flange poses in the world and their covariance from the PnP geometry.

Each detection gives ``T_camK_marker``; the flange pose it implies is
``T_world_flange = T_world_camK · T_camK_marker · T_marker_flange``. Its
covariance comes from the first-order error of a planar PnP on the four
corners: with corner pixel noise σ and the 8x6 Jacobian ``J`` of the corner
projections with respect to a small motion ``(δt, δφ)`` of the marker in the
camera frame, ``Σ_cam = σ² (JᵀJ)⁻¹``. That is the textbook behaviour made
exact: lateral error ∝ z/f, depth error ∝ z²/(f·s), and both grow as the
marker tilts away from the camera (its image shrinks along the tilt), with
the position–orientation correlation PnP really has. It is then carried to
the flange in the world by the adjoint of the chain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.core.camera import marker_corners
from cutpipe.core.frames import transform_from_pq

__all__ = ["CameraStream", "camera_streams", "mocap_stream", "pnp_covariance_cam"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CameraStream:
    """The detections of one camera, as flange poses in the world.

    Attributes
    ----------
    camera : str
        ``cam1`` or ``cam2``.
    t_ns : array, shape (n,), int64 ns
    T_world_flange : array, shape (n, 4, 4), metres
    cov_unit : array, shape (n, 6, 6)
        Covariance of ``(δp_world, δθ_world)`` (m, rad; left perturbation in W)
        for a corner noise of 1 px; scale by σ².
    reproj_px : array, shape (n,), px
        RMS corner reprojection error of each PnP solution.
    n_frames : int
        Frames of this camera, detected or not.
    """

    camera: str
    t_ns: NDArray[np.int64]
    T_world_flange: Array
    cov_unit: Array
    reproj_px: Array
    n_frames: int


def _skew(v: Array) -> Array:
    """Cross-product matrices of vectors, shape (..., 3) -> (..., 3, 3)."""
    out = np.zeros((*v.shape, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def pnp_covariance_cam(T_cam_marker: Array, fx: float, fy: float, size_m: float) -> Array:
    """First-order PnP covariance of square-marker poses for 1 px corner noise.

    Parameters
    ----------
    T_cam_marker : array, shape (n, 4, 4), metres
    fx, fy : float
        Focal lengths, px.
    size_m : float
        Side of the marker square, m.

    Returns
    -------
    cov_cam : array, shape (n, 6, 6)
        Covariance of ``(δt, δφ)``, the marker's small motion in the camera
        frame (``p ↦ exp(δφ) p + δt``), m and rad.
    """
    corners = marker_corners(size_m)
    X = np.einsum("nij,cj->nci", T_cam_marker[:, :3, :3], corners) + T_cam_marker[:, None, :3, 3]
    Z = X[..., 2]
    d_pix = np.zeros((*X.shape[:2], 2, 3))
    d_pix[..., 0, 0] = fx / Z
    d_pix[..., 0, 2] = -fx * X[..., 0] / Z**2
    d_pix[..., 1, 1] = fy / Z
    d_pix[..., 1, 2] = -fy * X[..., 1] / Z**2
    d_X = np.concatenate([np.broadcast_to(np.eye(3), (*X.shape[:2], 3, 3)), -_skew(X)], axis=-1)
    J = (d_pix @ d_X).reshape(len(X), 8, 6)
    info = np.einsum("nki,nkj->nij", J, J)
    cov: Array = np.linalg.inv(info)
    return cov


def _cam_to_world_flange(T_world_cam: Array, T_cam_flange: Array) -> Array:
    """Jacobian (n, 6, 6) from the marker motion in the camera to the flange error in W."""
    R_wc = T_world_cam[:3, :3]
    n = len(T_cam_flange)
    A = np.zeros((n, 6, 6))
    A[:, :3, :3] = R_wc
    A[:, :3, 3:] = -R_wc @ _skew(T_cam_flange[:, :3, 3])
    A[:, 3:, 3:] = R_wc
    return A


def _column(table: pa.Table, name: str) -> NDArray[np.float64]:
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False), dtype=np.float64)


def mocap_stream(
    tool_pose: pa.Table,
    T_world_mocap: Array,
    T_body_flange: Array,
    noise_m: float,
    noise_rad: float,
) -> CameraStream:
    """The motion-capture samples as flange poses in W, with their covariance.

    ``T_world_flange = T_world_mocap · T_mocap_body · T_body_flange``; the system's noise
    (per axis, ``noise_m`` in position and ``noise_rad`` in rotation, isotropic) is carried to
    the flange: ``δp_flange = δp_body − [r]× δθ`` with r the flange's offset from the body in W.
    ``cov_unit`` is the covariance itself (σ = 1); ``reproj_px`` is 0.
    """
    p = np.column_stack([_column(tool_pose, c) for c in ("x", "y", "z")])
    q = np.column_stack([_column(tool_pose, c) for c in ("qw", "qx", "qy", "qz")])
    T_world_body = T_world_mocap @ transform_from_pq(p, q / np.linalg.norm(q, axis=1)[:, None])
    T_wf = T_world_body @ T_body_flange
    r = T_wf[:, :3, 3] - T_world_body[:, :3, 3]
    J = np.zeros((len(p), 6, 6))
    J[:, :3, :3] = np.eye(3)
    J[:, :3, 3:] = -_skew(r)
    J[:, 3:, 3:] = np.eye(3)
    base = np.diag([noise_m**2] * 3 + [noise_rad**2] * 3)
    cov = J @ base @ np.swapaxes(J, 1, 2)
    return CameraStream(
        camera="mocap",
        t_ns=tool_pose.column("t_ns").to_numpy().astype(np.int64),
        T_world_flange=T_wf,
        cov_unit=0.5 * (cov + np.swapaxes(cov, 1, 2)),
        reproj_px=np.zeros(len(p)),
        n_frames=len(p),
    )


def camera_streams(
    observations: pa.Table,
    camera_info: pa.Table,
    T_world_cam: dict[str, Array],
    T_marker_flange: Array,
    size_m: float,
    pnp_size_m: float | None = None,
) -> list[CameraStream]:
    """The detections of each camera that has a calibrated pose, as flange poses in W.

    Parameters
    ----------
    observations : pyarrow Table
        ``marker_observations`` of a recording artifact.
    camera_info : pyarrow Table
        ``camera_info`` of the recording (the intrinsics the poses were solved with).
    T_world_cam : dict of str to array (4, 4)
        ``{"cam1": T_world_cam1, ...}``; a camera missing here is left out.
    T_marker_flange : array, shape (4, 4)
    size_m : float
        Side of the marker square the calibration's transforms are for, m.
    pnp_size_m : float, optional
        The side the recording's PnP poses were solved with (``[marker] size_m``), m;
        their translations are scaled by ``size_m / pnp_size_m``. Default ``size_m``.
    """
    cams = observations.column("camera").to_numpy(zero_copy_only=False)
    detected = observations.column("detected").to_numpy(zero_copy_only=False).astype(bool)
    t_ns = observations.column("t_ns").to_numpy().astype(np.int64)
    info_cams = camera_info.column("camera").to_pylist()
    out = []
    for cam in sorted(set(cams.tolist())):
        if cam not in T_world_cam or cam not in info_cams:
            continue
        K = np.asarray(camera_info.column("K")[info_cams.index(cam)].as_py()).reshape(3, 3)
        frames = cams == cam
        m = frames & detected
        p = np.column_stack([_column(observations, c)[m] for c in ("x", "y", "z")])
        p *= size_m / (pnp_size_m or size_m)  # a PnP translation scales with the side
        q = np.column_stack([_column(observations, c)[m] for c in ("qw", "qx", "qy", "qz")])
        finite = np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(q), axis=1)
        T_cam_marker = transform_from_pq(
            p[finite], q[finite] / np.linalg.norm(q[finite], axis=1)[:, None]
        )
        T_cam_flange = T_cam_marker @ T_marker_flange
        cov_cam = pnp_covariance_cam(T_cam_marker, float(K[0, 0]), float(K[1, 1]), size_m)
        A = _cam_to_world_flange(T_world_cam[cam], T_cam_flange)
        cov = A @ cov_cam @ np.swapaxes(A, 1, 2)
        out.append(
            CameraStream(
                camera=str(cam),
                t_ns=t_ns[m][finite],
                T_world_flange=T_world_cam[cam] @ T_cam_flange,
                cov_unit=0.5 * (cov + np.swapaxes(cov, 1, 2)),
                reproj_px=_column(observations, "reproj_px")[m][finite],
                n_frames=int(frames.sum()),
            )
        )
    return out
