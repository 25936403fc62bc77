"""Calibration of a motion-capture system that tracks the knife's rigid body.

The system reports ``T_mocap_body`` (its frame M, the rigid body B) on its own
clock. For every static window w: ``T_world_mocap · T_mocap_body(w) =
T_world_flange(w) · T_flange_body`` — the same AX = ZB as the cameras' with M for
a camera and B for the marker. OpenCV's ``calibrateRobotWorldHandEye`` gives a
start from the windows' mean poses; ``scipy.optimize.least_squares`` refines
``T_world_mocap`` and ``T_body_flange`` on the pose residuals of the windows
(position in mm, rotation in degrees). The clock offset (the system's stamp minus
the robot-clock time) is then the one that best predicts the poses taken while the
flange moves (faster than 1 cm/s) from the flange stream, interpolated at
``t − offset``: a scan of ``±max_time_offset_s`` in 4 ms steps, then a bounded
Brent refinement; the windows and the transforms are redone with the offset. The
per-sample noise of the system (position per axis, rotation per axis) is the RMS
residual of the samples inside the windows; ``align`` weighs the system with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares, minimize_scalar
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.handeye import closed_form, rotation_spread_deg
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.refine import perturb
from cutpipe.calibrate.timeoffset import MIN_MOVING, SCAN_STEP_S, flange_at
from cutpipe.calibrate.windows import StaticWindow, mean_transform
from cutpipe.core.errors import CalibrationError
from cutpipe.core.frames import invert_transform

__all__ = ["MocapCalibration", "calibrate_mocap"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Least samples of the system inside a window for its mean pose.
MIN_SAMPLES = 3
#: The flange moves above this speed where the offset is observable, m/s.
MOVING_M_S = 0.01


@dataclass(frozen=True)
class MocapCalibration:
    """The motion-capture system in the world and the rigid body on the flange.

    Attributes
    ----------
    T_world_mocap : array, shape (4, 4)
    T_body_flange : array, shape (4, 4)
        The flange in the rigid body's frame.
    offset_s : float, s
        The system's stamp minus the robot-clock time of its pose (0 if unobservable).
    observable : bool
        Whether enough samples were taken while the flange moved.
    n_poses, n_moving : int
    residual_mm, residual_deg : float
        RMS over windows of the AX = ZB loop.
    noise_m, noise_rad : float
        The system's per-axis noise: RMS residual of the samples inside the windows.
    """

    T_world_mocap: Array
    T_body_flange: Array
    offset_s: float
    observable: bool
    n_poses: int
    n_moving: int
    residual_mm: float
    residual_deg: float
    noise_m: float
    noise_rad: float

    def arrays(self) -> dict[str, Array]:
        """The calibration's arrays of the system."""
        return {
            "T_world_mocap": self.T_world_mocap,
            "T_body_flange": self.T_body_flange,
            "time_offset_s_mocap": np.array(self.offset_s),
            "mocap_noise_m": np.array(self.noise_m),
            "mocap_noise_rad": np.array(self.noise_rad),
            "mocap_residual_mm": np.array(self.residual_mm),
            "mocap_residual_deg": np.array(self.residual_deg),
        }

    def report(self) -> dict[str, float | int | bool]:
        """The figures, for the calibration's report."""
        return {
            "n_poses": self.n_poses,
            "offset_s": self.offset_s,
            "offset_observable": self.observable,
            "n_moving": self.n_moving,
            "residual_mm": self.residual_mm,
            "residual_deg": self.residual_deg,
            "noise_m": self.noise_m,
            "noise_deg": float(np.rad2deg(self.noise_rad)),
        }


def _residual(T_pred: Array, T_meas: Array) -> Array:
    """Per pose: position difference (mm) and rotation difference (deg), shape (n, 6)."""
    dp = (T_pred[:, :3, 3] - T_meas[:, :3, 3]) * 1e3
    dR = np.einsum("nji,njk->nik", T_meas[:, :3, :3], T_pred[:, :3, :3])
    return np.hstack([dp, np.rad2deg(Rotation.from_matrix(dR).as_rotvec())])


def _solve(T_wf: Array, T_mb: Array) -> tuple[Array, Array]:
    """``T_world_mocap``, ``T_body_flange`` from window pairs: closed form, then refined."""
    T_wm0, T_bf0 = closed_form("rwhe_shah", T_wf, T_mb)

    def fun(x: Array) -> Array:
        T_pred = perturb(T_wm0, x[:6]) @ T_mb @ perturb(T_bf0, x[6:])
        return _residual(T_pred, T_wf).ravel()

    sol = least_squares(fun, np.zeros(12), method="lm", xtol=1e-12, ftol=1e-12)
    return perturb(T_wm0, sol.x[:6]), perturb(T_bf0, sol.x[6:])


def _windows(
    windows: list[StaticWindow], t_ns: IntArray, T_mb: Array, offset_s: float
) -> tuple[list[int], list[IntArray]]:
    """The usable windows and the system's samples inside each (stamps moved by the offset)."""
    t = t_ns - int(round(offset_s * 1e9))
    used, idx = [], []
    for i, w in enumerate(windows):
        if w.reject.startswith(("too short", "moving")):
            continue
        sel = np.flatnonzero((t >= w.t_start_ns) & (t <= w.t_end_ns))
        if sel.size >= MIN_SAMPLES:
            used.append(i)
            idx.append(sel)
    return used, idx


def _offset(
    flange_t_ns: IntArray,
    T_world_flange: Array,
    t_ns: IntArray,
    T_mb: Array,
    T_wm: Array,
    T_bf: Array,
    max_offset_s: float,
) -> tuple[float, int]:
    """The clock offset that best predicts the moving samples, and their count."""
    at = flange_at(flange_t_ns, T_world_flange)
    span = (t_ns >= flange_t_ns[0] + max_offset_s * 1e9) & (
        t_ns <= flange_t_ns[-1] - max_offset_s * 1e9
    )
    t = t_ns[span].astype(np.float64)
    h = 0.02e9
    v = np.linalg.norm(at(t + h)[:, :3, 3] - at(t - h)[:, :3, 3], axis=1) / 0.04
    moving = v > MOVING_M_S
    n_moving = int(moving.sum())
    if n_moving < MIN_MOVING or max_offset_s <= 0:
        return 0.0, n_moving
    t, meas = t[moving], T_mb[span][moving]
    T_wm_inv, T_fb = invert_transform(T_wm), invert_transform(T_bf)

    def cost(d: float) -> float:
        pred = T_wm_inv @ at(t - d * 1e9) @ T_fb
        return float(np.sum((pred[:, :3, 3] - meas[:, :3, 3]) ** 2))

    grid = np.arange(-max_offset_s, max_offset_s + 0.5 * SCAN_STEP_S, SCAN_STEP_S)
    best = float(grid[int(np.argmin([cost(d) for d in grid]))])
    lo, hi = max(best - SCAN_STEP_S, -max_offset_s), min(best + SCAN_STEP_S, max_offset_s)
    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    return float(res.x), n_moving


def calibrate_mocap(
    windows: list[StaticWindow],
    flange_t_ns: IntArray,
    T_world_flange: Array,
    tool_t_ns: IntArray,
    T_mocap_body: Array,
    params: CalibrateParams,
    where: str,
) -> MocapCalibration:
    """Calibrate the motion-capture system from the static windows and the moves.

    Parameters
    ----------
    windows : list of StaticWindow
        Of the flange stream.
    flange_t_ns : array, shape (n,), int64 ns
    T_world_flange : array, shape (n, 4, 4)
    tool_t_ns : array, shape (m,), int64 ns, the system's clock
    T_mocap_body : array, shape (m, 4, 4)
    params : CalibrateParams
        ``min_poses_hand_eye``, ``min_rotation_spread_deg``, ``max_time_offset_s``.
    where : str

    Raises
    ------
    CalibrationError
        Too few static windows with samples of the system, or rotations too poorly spread.
    """
    offset, n_moving = 0.0, 0
    for _ in range(2):
        used, idx = _windows(windows, tool_t_ns, T_mocap_body, offset)
        need = params.min_poses_hand_eye
        if len(used) < need:
            raise CalibrationError(
                f"{where}: the motion-capture calibration needs at least {need} static poses "
                f"with samples of the tool's rigid body, found {len(used)}: record still poses "
                "with the rigid body tracked"
            )
        T_wf = np.stack([windows[i].T_world_flange for i in used])
        spread = rotation_spread_deg(T_wf[:, :3, :3])
        if spread[1] < params.min_rotation_spread_deg:
            raise CalibrationError(
                f"{where}: rotation-poor session for the motion capture: the static "
                f"orientations spread {spread[1]:.2f} deg about their second axis ([calibrate] "
                f"min_rotation_spread_deg = {params.min_rotation_spread_deg:g}): record poses "
                "tilted about two axes"
            )
        T_mb = np.stack([mean_transform(T_mocap_body[s]) for s in idx])
        T_wm, T_bf = _solve(T_wf, T_mb)
        if params.max_time_offset_s <= 0:
            break
        new, n_moving = _offset(
            flange_t_ns, T_world_flange, tool_t_ns, T_mocap_body, T_wm, T_bf,
            params.max_time_offset_s,
        )  # fmt: skip
        if abs(new - offset) < 5e-4:
            offset = new
            break
        offset = new
    res = _residual(T_wm @ T_mb @ T_bf, T_wf)
    T_pred_body = invert_transform(T_wm)[None] @ T_wf @ invert_transform(T_bf)[None]
    per_sample = np.concatenate(
        [_residual(np.repeat(T_pred_body[k : k + 1], len(s), 0), T_mocap_body[s]) for k, s in
         enumerate(idx)]
    )  # fmt: skip
    return MocapCalibration(
        T_world_mocap=T_wm,
        T_body_flange=T_bf,
        offset_s=offset,
        observable=n_moving >= MIN_MOVING,
        n_poses=len(used),
        n_moving=n_moving,
        residual_mm=float(np.sqrt(np.mean(np.sum(res[:, :3] ** 2, axis=1)))),
        residual_deg=float(np.sqrt(np.mean(np.sum(res[:, 3:] ** 2, axis=1)))),
        noise_m=float(np.sqrt(np.mean(per_sample[:, :3] ** 2)) * 1e-3),
        noise_rad=float(np.deg2rad(np.sqrt(np.mean(per_sample[:, 3:] ** 2)))),
    )
