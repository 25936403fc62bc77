"""Temporal calibration: each camera's clock offset against the robot's.

A camera stamp ``t`` is taken to show the flange at robot time ``t − δ``
(``δ > 0``: the camera stamps late, e.g. exposure and transport). With the
eye-to-hand calibration fixed, the marker corners of *every* detection -
on the moves between the holds as well as in them - are predicted from the
flange pose interpolated at ``t − δ`` (linear in position, slerp in rotation)
and compared with the detected corners; ``δ`` minimises the soft-L1 cost of
the reprojection residuals, as Kalibr estimates a camera-IMU offset. The
search is a scan of ``[−max, max]`` in :data:`SCAN_STEP_S` steps, then a
bounded Brent refinement (``scipy.optimize.minimize_scalar``) around the best
step. Only detections during motion carry information: with fewer than
:data:`MIN_MOVING` of them the offset is unobservable and left at 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation, Slerp

from cutpipe.calibrate.inputs import SessionData
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.refine import project_corners
from cutpipe.calibrate.static import Observations
from cutpipe.core.camera import CameraModel
from cutpipe.core.config import Config
from cutpipe.core.frames import invert_transform

__all__ = [
    "SCAN_STEP_S",
    "TimeOffset",
    "estimate_time_offset",
    "flange_at",
    "shifted_observations",
    "time_offsets",
    "with_observations",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Step of the coarse scan, s.
SCAN_STEP_S = 0.004
#: Least detections during motion (flange faster than 1 cm/s) for an estimate.
MIN_MOVING = 10


@dataclass(frozen=True)
class TimeOffset:
    """The clock offset of one camera.

    Attributes
    ----------
    offset_s : float, s
        Camera stamp minus robot time of the image (0 when unobservable).
    observable : bool
    n_moving : int
        Detections taken while the flange moved.
    rms_px_zero, rms_px : float, px
        RMS corner residual of the moving detections at offset 0 and at ``offset_s``.
    """

    offset_s: float
    observable: bool
    n_moving: int
    rms_px_zero: float
    rms_px: float


def flange_at(flange_t_ns: IntArray, T_world_flange: Array) -> Callable[[Array], Array]:
    """The flange pose as a function of time: ``f(q_ns) -> (n, 4, 4)``.

    ``q_ns`` (float ns, inside the stream); positions are linear, rotations
    slerp-interpolated.
    """
    t = (flange_t_ns - flange_t_ns[0]).astype(np.float64) * 1e-9
    slerp = Slerp(t, Rotation.from_matrix(T_world_flange[:, :3, :3]))
    p = T_world_flange[:, :3, 3]

    def at(q_ns: Array) -> Array:
        q = (np.asarray(q_ns, dtype=np.float64) - float(flange_t_ns[0])) * 1e-9
        out = np.zeros((len(q), 4, 4))
        out[:, :3, :3] = slerp(q).as_matrix()
        for i in range(3):
            out[:, i, 3] = np.interp(q, t, p[:, i])
        out[:, 3, 3] = 1.0
        return out

    return at


def estimate_time_offset(
    obs: Observations,
    model: CameraModel,
    flange_t_ns: IntArray,
    T_world_flange: Array,
    T_world_cam: Array,
    T_marker_flange: Array,
    size_m: float,
    max_offset_s: float,
    robust_scale_px: float = 1.0,
) -> TimeOffset:
    """Estimate one camera's clock offset from its detections and the flange stream.

    Parameters
    ----------
    obs : Observations
        The camera's detections, stamps on the camera's clock.
    model : CameraModel
    flange_t_ns : array, shape (n,), int64 ns, increasing
    T_world_flange : array, shape (n, 4, 4)
    T_world_cam, T_marker_flange : array, shape (4, 4)
        From the eye-to-hand calibration.
    size_m : float, m
    max_offset_s : float, s
        Search bound.
    robust_scale_px : float, px

    Returns
    -------
    TimeOffset
    """
    bound_ns = int(round(max_offset_s * 1e9))
    keep = (obs.t_ns - bound_ns >= flange_t_ns[0]) & (obs.t_ns + bound_ns <= flange_t_ns[-1])
    t_obs = obs.t_ns[keep]
    corners = obs.corners_px[keep]
    T_cw = invert_transform(T_world_cam)
    T_fm = invert_transform(T_marker_flange)
    if t_obs.size < 2 or max_offset_s <= 0:
        return TimeOffset(0.0, False, 0, float("nan"), float("nan"))
    # Flange speed at each detection: only moving ones carry the offset.
    at = flange_at(flange_t_ns, T_world_flange)
    T0, T1 = at(t_obs - 5e6), at(t_obs + 5e6)
    moving = np.linalg.norm(T1[:, :3, 3] - T0[:, :3, 3], axis=1) / 0.01 > 0.01
    n_moving = int(moving.sum())
    t_m, c_m = t_obs[moving], corners[moving]

    def residual(delta: float) -> Array:
        q = t_m.astype(np.float64) - delta * 1e9
        T = at(q)
        out: Array = (project_corners(T_cw, T, T_fm, model, size_m) - c_m).reshape(-1)
        return out

    def cost(delta: float) -> float:
        r = residual(delta) / robust_scale_px
        return float(np.sum(np.sqrt(1.0 + r * r) - 1.0))

    if n_moving < MIN_MOVING:
        return TimeOffset(0.0, False, n_moving, float("nan"), float("nan"))
    rms0 = float(np.sqrt(np.mean(residual(0.0) ** 2)))
    grid = np.arange(-max_offset_s, max_offset_s + 0.5 * SCAN_STEP_S, SCAN_STEP_S)
    costs = np.array([cost(float(d)) for d in grid])
    k = int(np.argmin(costs))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    sol = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-5})
    delta = float(sol.x)
    return TimeOffset(delta, True, n_moving, rms0, float(np.sqrt(np.mean(residual(delta) ** 2))))


def shifted_observations(
    observations: dict[str, Observations], offsets: dict[str, TimeOffset]
) -> dict[str, Observations]:
    """Observations with their stamps moved onto the robot clock (``t − δ``)."""
    out = {}
    for cam, o in observations.items():
        d = int(round(offsets[cam].offset_s * 1e9)) if cam in offsets else 0
        out[cam] = Observations(o.t_ns - d, o.corners_px, o.T_cam_marker)
    return out


def with_observations(data: SessionData, obs: dict[str, Observations]) -> SessionData:
    """``data`` with other observations."""
    return SessionData(
        data.flange_t_ns, data.T_world_flange, data.cameras, obs,
        data.wrench_t_ns, data.wrench_sensor, data.wrench_frames,
    )  # fmt: skip


def time_offsets(
    data: SessionData,
    T_world_cam: dict[str, np.ndarray],
    T_marker_flange: np.ndarray,
    config: Config,
    params: CalibrateParams,
    size_m: float | None = None,
) -> dict[str, TimeOffset]:
    """The offset of every calibrated camera (``size_m``: the side the transforms are
    for, default ``[marker] size_m``)."""
    assert data.flange_t_ns is not None and data.T_world_flange is not None
    return {
        cam: estimate_time_offset(
            data.observations[cam],
            data.cameras[cam],
            data.flange_t_ns,
            data.T_world_flange,
            T,
            T_marker_flange,
            size_m or config.marker.size_m,
            params.max_time_offset_s,
            params.robust_scale_px,
        )  # fmt: skip
        for cam, T in T_world_cam.items()
    }
