"""Eye-to-hand calibration of the two fixed cameras and the marker on the flange.

For every static window w and camera k: ``T_world_camK · T_camK_marker(w) =
T_world_flange(w) · T_flange_marker``. The closed forms of OpenCV give a
start (``calibrateRobotWorldHandEye``, AX = ZB with A = T_marker_camK,
X = T_camK_world, Z = T_marker_flange, B = T_flange_world; and
``calibrateHandEye`` in its eye-to-hand form, ``T_flange_world`` in place of
the gripper pose, which returns T_world_camK), and one joint reprojection
refinement (:mod:`cutpipe.calibrate.refine`) finishes. The marker's side is then
estimated with the transforms (:mod:`cutpipe.calibrate.marker_size`); the
transforms returned are those of the configured side unless asked for the
estimate's (and it is observable).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.marker_size import MarkerSizeEstimate, estimate_marker_size
from cutpipe.calibrate.refine import CameraDetections, project_corners, refine_hand_eye
from cutpipe.calibrate.static import Observations, StaticWindow, mean_transform
from cutpipe.core.camera import CameraModel
from cutpipe.core.frames import invert_transform, transform_from_rt

__all__ = [
    "CLOSED_FORMS",
    "HandEyeResult",
    "calibrate_hand_eye",
    "closed_form",
    "rotation_spread_deg",
]

Array = NDArray[np.float64]

#: OpenCV closed forms by name: (function, method flag).
CLOSED_FORMS: dict[str, tuple[str, int]] = {
    "rwhe_shah": ("rwhe", cv2.CALIB_ROBOT_WORLD_HAND_EYE_SHAH),
    "rwhe_li": ("rwhe", cv2.CALIB_ROBOT_WORLD_HAND_EYE_LI),
    "he_tsai": ("he", cv2.CALIB_HAND_EYE_TSAI),
    "he_park": ("he", cv2.CALIB_HAND_EYE_PARK),
    "he_horaud": ("he", cv2.CALIB_HAND_EYE_HORAUD),
    "he_andreff": ("he", cv2.CALIB_HAND_EYE_ANDREFF),
    "he_daniilidis": ("he", cv2.CALIB_HAND_EYE_DANIILIDIS),
}


class HandEyeInputError(ValueError):
    """Raised for sessions hand-eye cannot identify; the stage words the message."""


@dataclass(frozen=True)
class HandEyeResult:
    """Eye-to-hand calibration and its residuals.

    Attributes
    ----------
    T_world_cam : dict camera -> array, shape (4, 4)
    T_marker_flange : array, shape (4, 4)
    closed_forms : dict method -> camera -> (T_world_cam, T_marker_flange)
        The OpenCV closed forms' results, per camera (NaN where one failed).
    start : str
        The closed form the refinement started from (per camera, ``cam:method``).
    reproj_rms_px : dict camera -> float, px
        RMS corner reprojection error over every detection.
    pose_residual_mm, pose_residual_deg : dict camera -> float
        RMS over windows of ``T_world_camK · T_camK_marker · T_marker_flange`` against
        ``T_world_flange``: translation (mm) and rotation (deg).
    n_poses, n_detections : dict camera -> int
    marker_size : MarkerSizeEstimate or None
        The side the robot's motion gives, with its standard error and observability.
    size_m : float, m
        The side the transforms are for: the configured one, or the estimate.
    """

    T_world_cam: dict[str, Array]
    T_marker_flange: Array
    closed_forms: dict[str, dict[str, tuple[Array, Array]]] = field(default_factory=dict)
    start: str = ""
    reproj_rms_px: dict[str, float] = field(default_factory=dict)
    pose_residual_mm: dict[str, float] = field(default_factory=dict)
    pose_residual_deg: dict[str, float] = field(default_factory=dict)
    n_poses: dict[str, int] = field(default_factory=dict)
    n_detections: dict[str, int] = field(default_factory=dict)
    marker_size: MarkerSizeEstimate | None = None
    size_m: float = 0.0


def rotation_spread_deg(R_world_flange: Array) -> Array:
    """RMS spread of orientations about their three principal axes, largest first.

    Parameters
    ----------
    R_world_flange : array, shape (n, 3, 3)

    Returns
    -------
    array, shape (3,), deg
    """
    mean = Rotation.from_matrix(R_world_flange).mean()
    rv = (mean.inv() * Rotation.from_matrix(R_world_flange)).as_rotvec()
    s = np.linalg.svd(rv, compute_uv=False) / np.sqrt(max(len(rv), 1))
    out = np.zeros(3)
    out[: s.size] = np.rad2deg(s)
    return out


def closed_form(method: str, T_world_flange: Array, T_cam_marker: Array) -> tuple[Array, Array]:
    """One OpenCV closed form on per-window pose pairs of one camera.

    Parameters
    ----------
    method : str
        A key of :data:`CLOSED_FORMS`.
    T_world_flange : array, shape (n, 4, 4)
    T_cam_marker : array, shape (n, 4, 4)

    Returns
    -------
    T_world_cam, T_marker_flange : array, shape (4, 4) each
    """
    func, flag = CLOSED_FORMS[method]
    T_flange_world = invert_transform(T_world_flange)
    if func == "rwhe":
        T_marker_cam = invert_transform(T_cam_marker)
        R_x, t_x, R_z, t_z = cv2.calibrateRobotWorldHandEye(
            list(T_marker_cam[:, :3, :3]),
            list(T_marker_cam[:, :3, 3:]),
            list(T_flange_world[:, :3, :3]),
            list(T_flange_world[:, :3, 3:]),
            method=flag,
        )
        T_cam_world = transform_from_rt(R_x, t_x)
        return invert_transform(T_cam_world), transform_from_rt(R_z, t_z)
    R_x, t_x = cv2.calibrateHandEye(
        list(T_flange_world[:, :3, :3]),
        list(T_flange_world[:, :3, 3:]),
        list(T_cam_marker[:, :3, :3]),
        list(T_cam_marker[:, :3, 3:]),
        method=flag,
    )
    T_world_cam = transform_from_rt(R_x, t_x)
    T_marker_flange = mean_transform(
        invert_transform(T_cam_marker) @ invert_transform(T_world_cam) @ T_world_flange
    )
    return T_world_cam, T_marker_flange


def _robust_mean(T: Array, max_deg: float = 3.0) -> Array:
    """Mean PnP pose of one window, without the detections whose rotation is off by > max_deg.

    IPPE has a two-fold ambiguity for a small square marker seen nearly
    face-on; a flipped solution in a few frames must not bias the closed form.
    """
    rots = Rotation.from_matrix(T[:, :3, :3])
    for _ in range(2):
        ref = Rotation.from_matrix(mean_transform(T)[:3, :3])
        keep = (ref.inv() * rots).magnitude() <= np.deg2rad(max_deg)
        if not keep.any() or keep.all():
            break
        T, rots = T[keep], rots[keep]
    return mean_transform(T)


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(x.reshape(-1, 2) ** 2, axis=1)))) if x.size else 0.0


def _reproj(
    T_world_cam: Array, T_marker_flange: Array, T_wf: Array, d: CameraDetections, size_m: float
) -> Array:
    uv = project_corners(
        invert_transform(T_world_cam),
        T_wf[d.window],
        invert_transform(T_marker_flange),
        d.model,
        size_m,
    )
    return uv - d.corners_px


def calibrate_hand_eye(
    windows: Sequence[StaticWindow],
    cameras: Mapping[str, tuple[CameraModel, Observations]],
    size_m: float,
    robust_scale_px: float = 1.0,
    use_estimated_size: bool = False,
) -> HandEyeResult:
    """Calibrate every given camera and ``T_marker_flange`` from static windows.

    Parameters
    ----------
    windows : sequence of StaticWindow
        The windows to use (each with detections of at least one given camera).
    cameras : dict camera -> (CameraModel, Observations)
        The cameras to calibrate; each must see the marker in >= 3 windows.
    size_m : float, m
        Marker side (``[marker] size_m``; the PnP poses were solved with it).
    robust_scale_px : float, px
    use_estimated_size : bool
        Return the transforms of the estimated side when it is observable
        (``[calibrate] marker_size = "estimate"``); else those of ``size_m``.

    Returns
    -------
    HandEyeResult
    """
    T_wf = np.stack([w.T_world_flange for w in windows])
    dets: dict[str, CameraDetections] = {}
    pairs: dict[str, tuple[Array, Array]] = {}
    for cam, (model, obs) in cameras.items():
        wins = [i for i, w in enumerate(windows) if w.n_detections(cam)]
        if len(wins) < 3:
            raise HandEyeInputError(f"{cam} sees the marker in {len(wins)} static poses")
        idx = np.concatenate([windows[i].detections[cam] for i in wins])
        win = np.concatenate([np.full(windows[i].n_detections(cam), i) for i in wins])
        dets[cam] = CameraDetections(model, win.astype(np.int64), obs.corners_px[idx])
        T_cm = np.stack([_robust_mean(obs.T_cam_marker[windows[i].detections[cam]]) for i in wins])
        pairs[cam] = (T_wf[wins], T_cm)

    closed: dict[str, dict[str, tuple[Array, Array]]] = {}
    for method in CLOSED_FORMS:
        closed[method] = {}
        for cam, (T_wf_c, T_cm) in pairs.items():
            try:
                closed[method][cam] = closed_form(method, T_wf_c, T_cm)
            except cv2.error:
                closed[method][cam] = (np.full((4, 4), np.nan), np.full((4, 4), np.nan))

    # Start: per camera the closed form with the smallest reprojection error.
    start_cam: dict[str, Array] = {}
    start_z: list[Array] = []
    names = []
    for cam, d in dets.items():
        best, best_rms = "", np.inf
        for method, res in closed.items():
            T_world_cam, T_marker_flange = res[cam]
            if not np.all(np.isfinite(T_world_cam)):
                continue
            rms = _rms(_reproj(T_world_cam, T_marker_flange, T_wf, d, size_m))
            if rms < best_rms:
                best, best_rms = method, rms
        if not best:
            raise HandEyeInputError(f"every OpenCV closed form failed for {cam}")
        start_cam[cam], z = closed[best][cam]
        start_z.append(z)
        names.append(f"{cam}:{best}")
    costs = [
        sum(_rms(_reproj(start_cam[c], z, T_wf, d, size_m)) for c, d in dets.items())
        for z in start_z
    ]
    z0 = start_z[int(np.argmin(costs))]

    ref = refine_hand_eye(T_wf, dets, start_cam, z0, size_m, robust_scale_px)
    est = estimate_marker_size(
        T_wf, dets, ref.T_world_cam, ref.T_marker_flange, size_m, robust_scale_px
    )
    side, T_wc, T_mf = size_m, ref.T_world_cam, ref.T_marker_flange
    if use_estimated_size and est.observable:
        side, T_wc, T_mf = est.est_m, est.T_world_cam, est.T_marker_flange

    pose_mm: dict[str, float] = {}
    pose_deg: dict[str, float] = {}
    reproj: dict[str, float] = {}
    for cam, (T_wf_c, T_cm) in pairs.items():
        T_cm = T_cm.copy()
        T_cm[:, :3, 3] *= side / size_m  # a PnP translation scales with the side
        T_pred = T_wc[cam] @ T_cm @ T_mf
        dp = np.linalg.norm(T_pred[:, :3, 3] - T_wf_c[:, :3, 3], axis=1)
        dR = np.einsum("nji,njk->nik", T_pred[:, :3, :3], T_wf_c[:, :3, :3])
        ang = Rotation.from_matrix(dR).magnitude()
        pose_mm[cam] = float(np.sqrt(np.mean(dp**2)) * 1e3)
        pose_deg[cam] = float(np.rad2deg(np.sqrt(np.mean(ang**2))))
        reproj[cam] = _rms(_reproj(T_wc[cam], T_mf, T_wf, dets[cam], side))
    return HandEyeResult(
        T_world_cam=T_wc,
        T_marker_flange=T_mf,
        closed_forms=closed,
        start=", ".join(names),
        reproj_rms_px=reproj,
        pose_residual_mm=pose_mm,
        pose_residual_deg=pose_deg,
        n_poses={c: len(p[0]) for c, p in pairs.items()},
        n_detections={c: int(d.window.size) for c, d in dets.items()},
        marker_size=est,
        size_m=float(side),
    )
