"""The two parts of calibration on the static windows, with their refusals.

Each part checks that the session can identify what it asks for (enough
static poses, enough rotation, well-spread gravity directions, a well
conditioned design) and refuses with one line naming the file and saying
what to record; otherwise it returns its result and the windows it used.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.calibrate.gravity import GravityResult, identify_gravity
from cutpipe.calibrate.handeye import HandEyeResult, calibrate_hand_eye, rotation_spread_deg
from cutpipe.calibrate.inputs import SessionData
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.static import MIN_WRENCH_SAMPLES, StaticSearch, StaticWindow
from cutpipe.core.camera import CAMERAS
from cutpipe.core.config import Config
from cutpipe.core.errors import CalibrationError
from cutpipe.core.frames import pq_from_transform

__all__ = ["census", "never_still", "run_gravity", "run_hand_eye", "windows_table"]


def never_still(search: StaticSearch, t_ns: np.ndarray) -> str:
    """The refusal of a session without one usable static window, with its numbers."""
    dur = (int(t_ns[-1]) - int(t_ns[0])) * 1e-9
    head = (
        f"no static pose in {dur:.1f} s of flange poses: the flange is never still for "
        f"{search.min_static_s:.2f} s ([calibrate] min_static_s) below "
        f"{search.max_speed_m_s * 1e3:.2f} mm/s and {search.max_angular_speed_deg_s:.2f} deg/s "
        "([calibrate] max_speed_m_s, max_angular_speed_deg_s; its speed noise "
        f"{search.speed_noise_m_s * 1e3:.3f} mm/s)"
    )
    if search.windows:
        head += f"; {census(search.windows, None, False)}"
    return head + ": record still poses (hold each for 0.3 s or more)"


def census(windows: list[StaticWindow], cams: list[str] | None, wrench: bool) -> str:
    """Counts of the windows per reason, with numbers and the key to change.

    Parameters
    ----------
    windows : list of StaticWindow
    cams : cameras whose detections count (hand-eye), or None
    wrench : count windows with too few wrench samples (gravity)
    """
    short = [w for w in windows if w.reject.startswith("too short")]
    moving = [w for w in windows if w.reject.startswith("moving")]
    ok = [w for w in windows if not w.reject]
    parts = []
    if short:
        lo, hi = min(w.duration_s for w in short), max(w.duration_s for w in short)
        m = short[0].reject.rsplit("min_static_s ", 1)[-1].rstrip(")")
        parts.append(
            f"{len(short)} too short ({lo:.2f}-{hi:.2f} s < {m}; [calibrate] min_static_s)"
        )
    if moving:
        parts.append(
            f"{len(moving)} moving ({moving[0].reject[len('moving (') : -1]}; [calibrate] "
            "max_speed_m_s, max_angular_speed_deg_s)"
        )
    if cams is not None:
        blind = [w for w in ok if not any(w.n_detections(c) for c in cams)]
        if blind:
            per = ", ".join(f"{c} {sum(1 for w in ok if not w.n_detections(c))}" for c in cams)
            parts.append(f"{len(blind)} without a marker detection (per camera: {per})")
    if wrench:
        few = [w for w in ok if w.n_wrench < MIN_WRENCH_SAMPLES]
        if few:
            parts.append(
                f"{len(few)} with too few wrench samples (< {MIN_WRENCH_SAMPLES}, "
                f"fewest {min(w.n_wrench for w in few)})"
            )
    return f"{len(windows)} static windows" + (": " + ", ".join(parts) if parts else "")


def run_hand_eye(
    windows: list[StaticWindow],
    data: SessionData,
    config: Config,
    params: CalibrateParams,
    where: str,
    warnings: list[str],
) -> tuple[HandEyeResult, list[int]]:
    """Eye-to-hand calibration of every camera that sees the marker in enough poses.

    Returns the result and the indices of the windows used; cameras left out
    are named in ``warnings``.
    """
    ok = [i for i, w in enumerate(windows) if not w.too_short]
    seen = [i for i in ok if any(windows[i].n_detections(c) for c in data.observations)]
    need = params.min_poses_hand_eye
    if len(seen) < need:
        raise CalibrationError(
            f"{where}: hand-eye needs at least {need} static poses with the marker seen, found "
            f"{len(seen)} (of {census(windows, list(data.observations), False)}): record at "
            f"least {need} (15-20 recommended) still poses, tilted about two axes, in view of "
            "the cameras"
        )
    spread = rotation_spread_deg(np.stack([windows[i].T_world_flange[:3, :3] for i in seen]))
    if spread[1] < params.min_rotation_spread_deg:
        raise CalibrationError(
            f"{where}: rotation-poor session: the static orientations spread {spread[1]:.2f} deg "
            f"about their second axis ([calibrate] min_rotation_spread_deg = "
            f"{params.min_rotation_spread_deg:g}); hand-eye is unobservable from (near) pure "
            "translations: record poses tilted by +-20 deg or more about at least two axes"
        )
    cams = {}
    for cam in CAMERAS:
        if cam not in data.observations:
            continue
        n = sum(1 for i in seen if windows[i].n_detections(cam))
        if n == 0:
            warnings.append(f"{cam} never sees the marker in a static pose: {cam} not calibrated")
        elif n < need:
            warnings.append(
                f"{cam} sees the marker in only {n} static poses (min {need}): {cam} not calibrated"
            )
        else:
            cams[cam] = (data.cameras[cam], data.observations[cam])
    if not cams:
        raise CalibrationError(
            f"{where}: no camera sees the marker in {need} static poses: check the marker "
            f"([marker] id {config.marker.marker_id}, {config.marker.dictionary}) and the views"
        )
    used = [i for i in seen if any(windows[i].n_detections(c) for c in cams)]
    res = calibrate_hand_eye(
        [windows[i] for i in used],
        cams,
        config.marker.size_m,
        params.robust_scale_px,
        use_estimated_size=params.marker_size == "estimate",
    )
    return res, used


def run_gravity(
    windows: list[StaticWindow], T_flange_sensor: np.ndarray, params: CalibrateParams, where: str
) -> tuple[GravityResult, list[int]]:
    """Gravity and bias identification; returns the result and the windows used."""
    used = [
        i
        for i, w in enumerate(windows)
        if not w.reject and w.wrench_sensor is not None and w.n_wrench >= MIN_WRENCH_SAMPLES
    ]
    need = params.min_poses_gravity
    if len(used) < need:
        raise CalibrationError(
            f"{where}: gravity identification needs at least {need} static poses with wrench "
            f"samples, found {len(used)} (of {census(windows, None, True)}): record at least "
            f"{need} (15 recommended) still poses in well-spread orientations"
        )
    R_world_sensor = (
        np.stack([windows[i].T_world_flange for i in used])[:, :3, :3] @ (T_flange_sensor[:3, :3])
    )
    wrench = np.stack([windows[i].wrench_sensor for i in used])  # type: ignore[misc]
    res = identify_gravity(R_world_sensor, wrench)
    if res.cone_deg < params.min_gravity_cone_deg:
        raise CalibrationError(
            f"{where}: orientations too poorly spread for gravity identification: the gravity "
            f"directions in the sensor frame span {res.cone_deg:.1f} deg ([calibrate] "
            f"min_gravity_cone_deg = {params.min_gravity_cone_deg:g}): record poses tilted by "
            "+-30 deg or more about two axes"
        )
    if not res.condition_number <= params.max_condition:
        raise CalibrationError(
            f"{where}: gravity identification ill-conditioned: condition number "
            f"{res.condition_number:.3g} > [calibrate] max_condition = {params.max_condition:g}: "
            "record more static poses in well-spread orientations"
        )
    return res, used


def windows_table(
    windows: list[StaticWindow],
    he: set[int],
    g: set[int],
    run_he: bool,
    run_g: bool,
    params: CalibrateParams,
) -> pa.Table:
    """The ``static_windows`` table: every window, whether a part used it, and why not."""
    rows: dict[str, list[Any]] = {
        k: []
        for k in (
            "t_start_ns",
            "t_end_ns",
            "x",
            "y",
            "z",
            "qw",
            "qx",
            "qy",
            "qz",
            "n_cam1",
            "n_cam2",
            "n_wrench",
            "used_hand_eye",
            "used_gravity",
            "used",
            "reason",
        )
    }
    for i, w in enumerate(windows):
        p, q = pq_from_transform(w.T_world_flange)
        reasons = []
        if w.reject:
            reasons.append(w.reject)
        else:
            if run_he and i not in he:
                per = ", ".join(f"{c} {w.n_detections(c)}" for c in w.detections)
                reasons.append(f"no marker detection in a calibrated camera ({per})")
            if run_g and i not in g:
                reasons.append(f"too few wrench samples ({w.n_wrench} < {MIN_WRENCH_SAMPLES})")
        vals = [
            w.t_start_ns,
            w.t_end_ns,
            *p,
            *q,
            w.n_detections("cam1"),
            w.n_detections("cam2"),
            w.n_wrench,
            i in he,
            i in g,
            i in he or i in g,
            "; ".join(reasons) or "ok",
        ]
        for k, v in zip(rows, vals, strict=True):
            rows[k].append(v)
    types = {
        "t_start_ns": pa.int64(),
        "t_end_ns": pa.int64(),
        "n_cam1": pa.int32(),
        "n_cam2": pa.int32(),
        "n_wrench": pa.int32(),
    }
    return pa.table({k: pa.array(v, type=types.get(k)) for k, v in rows.items()})
