"""The ``calibrate`` stage: a ``recording`` artifact in, a ``calibration`` artifact out.

Pure apart from reading its input artifact: no writing, no printing. Each part
(hand-eye, gravity) runs when its topics are present; a part that cannot run
for want of its topics is left out with a warning, unless ``only`` asks for it,
and a session that cannot identify what it has is refused with one line
naming the file and what to record.

Decisions where the issue leaves a choice:

- A wrench whose ``frame_id`` differs from ``[tool] sensor_frame`` is always
  refused (never a silent partial calibration): the config and the data
  contradict each other and only the user can say which is right.
- A camera that sees the marker in fewer than ``min_poses_hand_eye`` static
  poses is left out with a warning; the other camera and the marker are still
  calibrated. No camera with enough poses is an error.
- Without ``[tool] T_flange_sensor`` gravity is skipped with a warning (an
  error under ``--only gravity``).
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from cutpipe.calibrate.inputs import SessionData, read_session, source_name
from cutpipe.calibrate.marker_size import describe, size_warning
from cutpipe.calibrate.mocap import calibrate_mocap
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.parts import never_still, run_gravity, run_hand_eye, windows_table
from cutpipe.calibrate.static import find_static_windows
from cutpipe.calibrate.timeoffset import (
    TimeOffset,
    shifted_observations,
    time_offsets,
    with_observations,
)
from cutpipe.core.artifacts import Artifact, ArtifactData
from cutpipe.core.camera import CAMERAS
from cutpipe.core.config import Config
from cutpipe.core.errors import CalibrationError

__all__ = ["ONLY", "calibrate"]

#: Values of ``--only``.
ONLY = ("hand-eye", "gravity")
#: Camera offsets above this redo the windows and hand-eye on the robot clock, s.
REDO_OFFSET_S = 5e-4


def _check_inputs(
    data: SessionData,
    config: Config,
    only: str | None,
    where: str,
    warnings: list[str],
    missing: dict[str, str],
) -> tuple[bool, bool]:
    """Decide which parts run; refuse what cannot run although asked for.

    ``missing`` gets, for every part left out, what is missing and what to add.
    """
    if only is not None and only not in ONLY:
        raise CalibrationError(f"--only must be one of {', '.join(ONLY)}, got {only!r}")
    has_cams = bool(data.observations)
    has_wrench = data.wrench_sensor is not None
    has_mocap = data.tool_t_ns is not None  # the knife tracked by motion capture
    run_he = only in (None, "hand-eye") and has_cams
    run_g = only in (None, "gravity") and has_wrench
    if only == "hand-eye" and not has_cams and not has_mocap:
        raise CalibrationError(
            f"{where}: no camera_info / marker_observations: hand-eye needs the camera topics "
            f"({config.topics.cam1_image}, {config.topics.cam2_image} and their camera_info)"
        )
    if only == "gravity" and not has_wrench:
        raise CalibrationError(
            f"{where}: no wrench ({config.topics.wrench}): gravity identification needs the "
            "F/T topic"
        )
    if only is None and not has_cams and not has_wrench and not has_mocap:
        raise CalibrationError(
            f"{where}: neither camera topics nor an F/T topic ({config.topics.wrench}): "
            "nothing to calibrate"
        )
    if only is None and not has_cams and not has_mocap:
        warnings.append("no camera topics: hand-eye skipped (T_world_cam*, T_marker_flange absent)")
        missing["hand-eye"] = (
            f"no camera topics ({config.topics.cam1_image}, {config.topics.cam2_image}): "
            "record them, or set [topics] in --config"
        )
    if only is None and not has_wrench:
        warnings.append("no F/T topic: gravity skipped (bias, mass, centre of mass absent)")
        missing["gravity"] = (
            f"no F/T topic ({config.topics.wrench}): record it, or set [topics] wrench in --config"
        )
    if run_g and config.sensor_frame is not None:
        wrong = [f for f in data.wrench_frames if f != config.sensor_frame]
        if wrong:
            raise CalibrationError(
                f"{where}: {config.topics.wrench} column frame_id is {wrong[0]!r}, the config's "
                f"[tool] sensor_frame is {config.sensor_frame!r}: record the wrench in the sensor "
                "frame or correct the config"
            )
    if run_g and config.T_flange_sensor is None:
        if only == "gravity":
            config.flange_sensor()  # raises the ConfigError naming [tool] T_flange_sensor
        warnings.append("[tool] T_flange_sensor not in the config: gravity skipped")
        missing["gravity"] = (
            "no [tool] T_flange_sensor: add it (4x4, m) to a config and rerun with --config FILE"
        )
        run_g = False
    return run_he, run_g


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def calibrate(
    recording: Artifact, config: Config, params: CalibrateParams, only: str | None = None
) -> ArtifactData:
    """Calibrate the cameras, the marker and the F/T sensor from one calibration session.

    Parameters
    ----------
    recording : Artifact
        A ``recording`` artifact (flange pose, and camera and/or wrench tables).
    config : Config
        ``marker``, ``[tool] T_flange_sensor`` and ``sensor_frame`` are used.
    params : CalibrateParams
    only : {"hand-eye", "gravity"} or None
        Run one part only; None runs every part whose topics are present.

    Returns
    -------
    ArtifactData
        Kind ``calibration``: npz ``calibration`` and table ``static_windows``.

    Raises
    ------
    CalibrationError
        One line naming the file and what to record.
    """
    where = source_name(recording)
    data = read_session(recording)
    warnings: list[str] = []
    if data.flange_t_ns is None or data.T_world_flange is None:
        raise CalibrationError(
            f"{where}: no flange pose ({config.topics.flange_pose}): a calibration session "
            "needs the robot's T_world_flange; record the flange pose topic"
        )
    missing: dict[str, str] = {}
    run_he, run_g = _check_inputs(data, config, only, where, warnings, missing)
    search = find_static_windows(
        data.flange_t_ns,
        data.T_world_flange,
        params,
        data.observations if run_he else None,
        data.wrench_t_ns if run_g else None,
        data.wrench_sensor if run_g else None,
    )
    windows = search.windows
    if not any(not w.reject for w in windows):
        raise CalibrationError(f"{where}: {never_still(search, data.flange_t_ns)}")
    arrays: dict[str, np.ndarray] = {}
    residuals: dict[str, float | None] = {}
    report: dict[str, Any] = {"parts": {}}
    he_used: list[int] = []
    g_used: list[int] = []
    for k, cam in enumerate(CAMERAS, start=1):
        if run_he and cam in data.cameras:
            m = data.cameras[cam]
            arrays[f"K{k}"] = m.K.astype(np.float64)
            arrays[f"D{k}"] = m.D.astype(np.float64)
            arrays[f"image_size{k}"] = np.array([m.width, m.height], dtype=np.int64)
    offsets: dict[str, TimeOffset] = {}
    if run_he:
        he, he_used = run_hand_eye(windows, data, config, params, where, warnings)
        if params.max_time_offset_s > 0:
            offsets = time_offsets(
                data, he.T_world_cam, he.T_marker_flange, config, params, he.size_m
            )
            if any(abs(o.offset_s) > REDO_OFFSET_S for o in offsets.values()):
                # Again with the detections on the robot clock.
                search = find_static_windows(
                    data.flange_t_ns,
                    data.T_world_flange,
                    params,
                    shifted_observations(data.observations, offsets),
                    data.wrench_t_ns if run_g else None,
                    data.wrench_sensor if run_g else None,
                )
                windows = search.windows
                shifted = with_observations(data, shifted_observations(data.observations, offsets))
                he, he_used = run_hand_eye(windows, shifted, config, params, where, warnings)
        for cam, o in offsets.items():
            arrays[f"time_offset_s_{cam}"] = np.array(o.offset_s)
            if not o.observable:
                warnings.append(
                    f"{cam}: time offset unobservable ({o.n_moving} detections while moving, "
                    "need 10): set to 0; record the marker in view during the moves"
                )
        for cam, T in he.T_world_cam.items():
            arrays[f"T_world_{cam}"] = T
            residuals[f"reproj_rms_px_{cam}"] = he.reproj_rms_px[cam]
        arrays["T_marker_flange"] = he.T_marker_flange
        arrays["marker_size_m"] = np.array(he.size_m)
        if (est := he.marker_size) is not None:
            arrays["marker_size_est_m"] = np.array(est.est_m)
            arrays["marker_size_se_m"] = np.array(est.se_m)
            arrays["marker_size_observability"] = np.array(est.observability)
            report["marker_size"] = {
                **est.as_dict(),
                "used_m": he.size_m,
                "text": describe(est, he.size_m),
            }
            if (line := size_warning(est)) is not None:
                warnings.append(line)
        n = he.n_poses
        mm = np.sqrt(sum(he.pose_residual_mm[c] ** 2 * n[c] for c in n) / sum(n.values()))
        deg = np.sqrt(sum(he.pose_residual_deg[c] ** 2 * n[c] for c in n) / sum(n.values()))
        residuals["pose_residual_mm"] = float(mm)
        residuals["pose_residual_deg"] = float(deg)
        report["time_offsets"] = {
            c: {
                "offset_s": o.offset_s,
                "observable": o.observable,
                "n_moving": o.n_moving,
                "rms_px_at_zero": _finite(o.rms_px_zero),
                "rms_px": _finite(o.rms_px),
            }
            for c, o in offsets.items()
        }
        report["hand_eye"] = {
            "cameras": sorted(he.T_world_cam),
            "start": he.start,
            "n_poses": he.n_poses,
            "n_detections": he.n_detections,
            "pose_residual_mm": he.pose_residual_mm,
            "pose_residual_deg": he.pose_residual_deg,
        }
    run_mocap = only in (None, "hand-eye") and data.tool_t_ns is not None
    if run_mocap:
        assert data.tool_t_ns is not None and data.T_mocap_body is not None
        mc = calibrate_mocap(
            windows, data.flange_t_ns, data.T_world_flange, data.tool_t_ns, data.T_mocap_body,
            params, where,
        )  # fmt: skip
        arrays.update(mc.arrays())
        report["mocap"] = mc.report()
        residuals.update(mocap_residual_mm=mc.residual_mm, mocap_residual_deg=mc.residual_deg)
        if not mc.observable and params.max_time_offset_s > 0:
            warnings.append(
                f"motion capture: time offset unobservable ({mc.n_moving} samples while moving, "
                "need 10): set to 0; record the moves with the rigid body tracked"
            )
    if run_g:
        T_flange_sensor = config.flange_sensor()
        arrays["T_flange_sensor"] = T_flange_sensor
        g, g_used = run_gravity(windows, T_flange_sensor, params, where)
        arrays["force_bias"] = g.force_bias
        arrays["torque_bias"] = g.torque_bias
        arrays["mass_kg"] = np.array(g.mass_kg)
        arrays["com_sensor_m"] = g.com_sensor_m
        residuals.update(
            wrench_residual_n=g.force_rms_n,
            wrench_residual_nm=g.torque_rms_nm,
            heldout_wrench_residual_n=g.heldout_force_rms_n,
            heldout_wrench_residual_nm=g.heldout_torque_rms_nm,
            condition_number=g.condition_number,
        )
        report["gravity"] = {"n_poses": g.n_poses, "cone_deg": g.cone_deg}
    elif config.T_flange_sensor is not None:
        arrays["T_flange_sensor"] = config.flange_sensor()
    for name, v in residuals.items():
        if v is not None and np.isfinite(v):  # a residual that could not be computed: left out
            arrays[name] = np.array(v, dtype=np.float64)
    table = windows_table(windows, set(he_used), set(g_used), run_he, run_g, params)
    reasons = Counter(r for r in table.column("reason").to_pylist() if r != "ok")
    used = sum(table.column("used").to_pylist())
    report["parts"] = {"hand_eye": bool(run_he), "gravity": bool(run_g), "mocap": run_mocap}
    report["missing"] = {
        part: (f"not asked (--only {only})" if only is not None else missing.get(part, "failed"))
        for part, ran in (("hand-eye", run_he or run_mocap), ("gravity", run_g))
        if not ran
    }
    report["windows"] = {
        "thresholds": search.as_dict(),
        "found": len(windows),
        "used": used,
        "rejected": len(windows) - used,
        "used_hand_eye": len(he_used),
        "used_gravity": len(g_used),
        "reasons": dict(reasons),
    }
    report["residuals"] = {k: _finite(v) if v is not None else None for k, v in residuals.items()}
    report["warnings"] = warnings
    return ArtifactData("calibration", {"static_windows": table}, {"calibration": arrays}, report)
