"""The align stage, pure: recording + calibration -> ``demo``; demos -> ``aligned_set``.

The pose comes from the cameras, from a motion-capture system (``tool_pose``,
with a calibration of it), or from both, each with its own noise.

Refused (:class:`AlignError`): no marker observations (and no motion capture) or
no wrench, the marker (without motion capture) seen in too small a share of the
frames, a gap between detections longer than ``max_gap_s``, a calibration
without the transforms or the load, demos whose raw wrench came in different
frames. A single demo is aligned onto itself
with a warning (DTW needs two).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.align.damping import resample_damping, warp_damping
from cutpipe.align.dtw import TOOL_POINT_ITERATIONS, dtw_align, warp_series
from cutpipe.align.errors import AlignError
from cutpipe.align.fusion import Measurement, fuse_poses
from cutpipe.align.measurements import camera_streams, mocap_stream
from cutpipe.align.params import AlignParams
from cutpipe.align.trim import active_span
from cutpipe.align.wrench import compensated_wrench_flange, lowpass_wrench
from cutpipe.core.artifacts import Artifact, ArtifactData
from cutpipe.core.config import Config
from cutpipe.core.fields import input_path, optional_field
from cutpipe.core.frames import continuous_quat_signs, quat_from_matrix
from cutpipe.vic.errors import VicError
from cutpipe.vic.phases import PhaseParams, phases_table, segment_phases, warp_phases

__all__ = ["align_demo", "align_set", "check_recording", "demo_name"]

Array = NDArray[np.float64]
POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")
WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")
#: Corner noise per RMS PnP reprojection residual, measured on generated demos
#: (normalised errors against the truth), used when ``corner_noise_px = 0``.
SIGMA_PER_REPROJ = 1.1
CAL_KEYS = ("T_marker_flange", "force_bias", "torque_bias", "mass_kg", "com_sensor_m")
#: The calibration entries the gravity identification gives (it needs [tool] T_flange_sensor).
GRAVITY_KEYS = ("force_bias", "torque_bias", "mass_kg", "com_sensor_m")


def demo_name(recording: Artifact) -> str:
    """The name of a demo: the stem of the recording it was ingested from."""
    src = input_path(recording.manifest, "recording", recording.path)
    return Path(src).stem if src else recording.path.name


def _col(table: pa.Table, name: str) -> NDArray[Any]:
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False))


def _mocap_figures(recording: Artifact, where: str) -> dict[str, Any]:
    frames = set(_col(recording.table("wrench"), "frame_id").tolist())
    if len(frames) != 1:
        raise AlignError(f"{where}: wrench comes in several frames {sorted(frames)}")
    t = np.unique(_col(recording.table("tool_pose"), "t_ns").astype(np.int64))
    if t.size < 2:
        raise AlignError(f"{where}: tool_pose has {t.size} samples; align needs 2 or more")
    seen = (
        _col(recording.table("marker_observations"), "detected").astype(bool)
        if recording.has_table("marker_observations")
        else np.zeros(0, dtype=bool)
    )
    return {
        "visible_share": float(seen.mean()) if seen.size else 0.0,
        "frames": int(seen.size),
        "detections": int(seen.sum()),
        "longest_gap_s": float(np.diff(t).max() * 1e-9),
        "wrench_frame_id": frames.pop(),
        "mocap_samples": int(t.size),
    }


def check_recording(
    recording: Artifact, params: AlignParams, calibrated_mocap: bool = False
) -> dict[str, Any]:
    """Refuse a recording the filter cannot follow; return its visibility figures.

    With a ``tool_pose`` table and a calibration of the motion capture
    (``calibrated_mocap``), the cameras' visibility is not needed.
    """
    where = f"{demo_name(recording)} ({recording.path})"
    mocap = recording.has_table("tool_pose") and calibrated_mocap
    for table in ("marker_observations", "wrench"):
        if not recording.has_table(table) and not (mocap and table == "marker_observations"):
            raise AlignError(f"{where}: recording has no {table} table; align needs it")
    if mocap:  # the motion capture carries the pose: the cameras' visibility is not needed
        return _mocap_figures(recording, where)
    obs = recording.table("marker_observations")
    t_ns = _col(obs, "t_ns").astype(np.int64)
    det = _col(obs, "detected").astype(bool)
    share = float(det.mean()) if det.size else 0.0
    if share < params.min_visible_share or det.sum() < 2:
        raise AlignError(
            f"{where}: marker seen in {share:.0%} of {det.size} camera frames "
            f"({int(det.sum())}), below [align] min_visible_share = {params.min_visible_share:g}"
        )
    t_det = np.unique(t_ns[det])
    gaps = np.diff(t_det) * 1e-9
    k = int(np.argmax(gaps)) if gaps.size else 0
    if gaps.size and gaps[k] > params.max_gap_s:
        start = (t_det[k] - t_ns.min()) * 1e-9
        raise AlignError(
            f"{where}: no marker detection for {gaps[k]:.2f} s from t = {start:.2f} s to "
            f"{start + gaps[k]:.2f} s, longer than [align] max_gap_s = {params.max_gap_s:g}"
        )
    frames = set(_col(recording.table("wrench"), "frame_id").tolist())
    if len(frames) != 1:
        raise AlignError(f"{where}: wrench comes in several frames {sorted(frames)}")
    return {
        "visible_share": share,
        "frames": int(det.size),
        "detections": int(det.sum()),
        "longest_gap_s": float(gaps.max()) if gaps.size else 0.0,
        "wrench_frame_id": frames.pop(),
    }


def check_calibration(
    cal: Mapping[str, Any], config: Config, where: str = "calibration"
) -> dict[str, Array]:
    """The arrays align needs; refuses a calibration that lacks a part, saying how to redo it."""
    mocap = "T_world_mocap" in cal and "T_body_flange" in cal
    missing = [k for k in CAL_KEYS if k not in cal and not (mocap and k == "T_marker_flange")]
    cams = [c for c in ("cam1", "cam2") if f"T_world_{c}" in cal] or (["mocap"] if mocap else [])
    if missing or not cams:
        if any(k in GRAVITY_KEYS for k in missing):
            raise AlignError(
                f"{where}: no gravity part (bias, mass): rerun cutpipe calibrate with --config "
                "naming [tool] T_flange_sensor"
            )
        lacks = missing + ([] if cams else ["T_world_cam1/T_world_cam2"])
        raise AlignError(
            f"{where}: calibration lacks {', '.join(lacks)}: rerun cutpipe calibrate on a "
            "session the cameras see"
        )
    out = {k: np.asarray(v, dtype=np.float64) for k, v in cal.items() if k != "mass_kg"}
    out["mass_kg"] = np.asarray(float(np.asarray(cal["mass_kg"])))
    if "T_flange_sensor" not in cal:
        out["T_flange_sensor"] = config.flange_sensor()
    elif config.T_flange_sensor is not None and not np.allclose(
        config.flange_sensor(), out["T_flange_sensor"], atol=1e-9
    ):
        raise AlignError(
            f"{config.source or 'config'}: [tool] T_flange_sensor differs from the one the "
            "calibration was identified with"
        )
    return out


def _span(t_ns: NDArray[np.int64]) -> str:
    return f"{int(t_ns[0])}-{int(t_ns[-1])} ns"


def _overlap_warnings(grid: NDArray[np.int64], w_ns: NDArray[np.int64], step_ns: int) -> list[str]:
    """Say where the wrench and the cameras do not cover each other (cropped to the overlap)."""
    out = []
    head = (int(w_ns[0]) - int(grid[0])) * 1e-9
    tail = (int(grid[-1]) - int(w_ns[-1])) * 1e-9
    for what, late, dt in (("starts", "after", head), ("stops", "before", tail)):
        if abs(dt) * 1e9 > step_ns:
            first, second = (
                ("the wrench", "the cameras") if dt > 0 else ("the cameras", "the wrench")
            )
            out.append(f"{first} {what} {abs(dt):.2f} s {late} {second}: cropped to their overlap")
    return out


def align_demo(
    recording: Artifact, calibration: Mapping[str, Any], config: Config, params: AlignParams
) -> ArtifactData:
    """Fused pose and compensated wrench of one demo on a uniform grid (a ``demo`` artifact).

    Parameters
    ----------
    recording : Artifact
        A ``recording`` artifact of a demonstration.
    calibration : mapping of str to array
        The arrays of a ``calibration`` artifact (``T_world_cam1``,
        ``T_world_cam2``, ``T_marker_flange``, ``force_bias``, ``torque_bias``,
        ``mass_kg``, ``com_sensor_m``, optionally ``T_flange_sensor``).
    config : Config
    params : AlignParams
    """
    figures = check_recording(recording, params, "T_world_mocap" in calibration)
    cal = check_calibration(calibration, config)
    T_world_cam = {c: cal[f"T_world_{c}"] for c in ("cam1", "cam2") if f"T_world_{c}" in cal}
    streams = []
    if T_world_cam and recording.has_table("marker_observations"):
        streams = camera_streams(
            recording.table("marker_observations"),
            recording.table("camera_info"),
            T_world_cam,
            cal["T_marker_flange"],
            float(np.asarray(cal.get("marker_size_m", config.marker.size_m))),
            config.marker.size_m,
        )
    if recording.has_table("tool_pose") and "T_world_mocap" in cal:
        streams.append(
            mocap_stream(
                recording.table("tool_pose"), cal["T_world_mocap"], cal["T_body_flange"],
                float(cal["mocap_noise_m"]), float(cal["mocap_noise_rad"]),
            )
        )  # fmt: skip
    # Camera stamps onto the robot clock (the offsets calibrate estimated).
    offsets = {
        s.camera: float(np.asarray(cal.get(f"time_offset_s_{s.camera}", 0.0))) for s in streams
    }
    streams = [
        replace(s, t_ns=s.t_ns - int(round(offsets[s.camera] * 1e9)))
        for s in streams
        if len(s.t_ns)
    ]
    if not streams:
        raise AlignError(f"{demo_name(recording)}: no detection from a calibrated camera")
    sigmas = {
        s.camera: 1.0  # the motion capture's covariance is absolute
        if s.camera == "mocap"
        else params.corner_noise_px
        or max(SIGMA_PER_REPROJ * float(np.sqrt(np.mean(s.reproj_px**2))), 1e-3)
        for s in streams
    }
    t_all = np.concatenate([s.t_ns for s in streams])
    order = np.argsort(t_all, kind="stable")
    meas = Measurement(
        t_ns=t_all[order],
        camera=np.concatenate([np.full(len(s.t_ns), k) for k, s in enumerate(streams)])[order],
        p_world=np.concatenate([s.T_world_flange[:, :3, 3] for s in streams])[order],
        R_world_flange=np.concatenate([s.T_world_flange[:, :3, :3] for s in streams])[order],
        cov=np.concatenate([s.cov_unit * sigmas[s.camera] ** 2 for s in streams])[order],
    )
    step_ns = int(round(1e9 / params.rate_hz))
    grid = np.arange(meas.t_ns[0], meas.t_ns[-1] + 1, step_ns, dtype=np.int64)
    fused = fuse_poses(meas, grid, params.accel_noise, params.ang_accel_noise, params.gate_chi2)

    wt = recording.table("wrench")
    w_ns = _col(wt, "t_ns").astype(np.int64)
    raw = np.column_stack([_col(wt, c).astype(np.float64) for c in WRENCH])
    filtered = lowpass_wrench(
        w_ns, raw, params.wrench_cutoff_hz, params.wrench_filter_order, demo_name(recording)
    )
    inside = (grid >= w_ns[0]) & (grid <= w_ns[-1])
    warnings = _overlap_warnings(grid, w_ns, step_ns)
    if inside.sum() < 2:
        raise AlignError(
            f"{demo_name(recording)}: the wrench ({_span(w_ns)}) and the marker detections "
            f"({_span(grid)}) do not overlap"
        )
    wrench = compensated_wrench_flange(
        w_ns, filtered, grid[inside], fused.R_world_flange[inside], cal["T_flange_sensor"],
        cal["force_bias"], cal["torque_bias"], float(cal["mass_kg"]), cal["com_sensor_m"],
    )  # fmt: skip
    speed = np.linalg.norm(fused.v_world[inside], axis=1)
    a, b = active_span(
        speed, np.linalg.norm(wrench[:, :3], axis=1), params.rate_hz,
        params.trim_speed_m_s, params.trim_force_n, params.trim_margin_s,
    )  # fmt: skip
    sel = np.flatnonzero(inside)[a:b]
    quat = continuous_quat_signs(quat_from_matrix(fused.R_world_flange[sel]))
    seen = {}
    for k, s in enumerate(streams):
        used = s.t_ns[fused.accepted[meas.camera == k]]
        bins = np.unique((used - grid[0] + step_ns // 2) // step_ns)
        seen[s.camera] = np.isin(np.arange(len(grid)), bins)[sel]
    cols: dict[str, Any] = {
        "t_ns": grid[sel],
        "t": (grid[sel] - grid[sel][0]) * 1e-9,
        **{c: fused.p_world[sel, i] for i, c in enumerate("xyz")},
        **{c: quat[:, i] for i, c in enumerate(("qw", "qx", "qy", "qz"))},
        **{c: wrench[a:b, i] for i, c in enumerate(WRENCH)},
        "cam1": seen.get("cam1", np.zeros(len(sel), bool)),
        "cam2": seen.get("cam2", np.zeros(len(sel), bool)),
        "pos_std_m": fused.pos_std_m[sel],
        "rot_std_rad": fused.rot_std_rad[sel],
    }
    poses = []
    for s in streams:
        q = continuous_quat_signs(quat_from_matrix(s.T_world_flange[:, :3, :3]))
        poses.append(
            {
                "t_ns": s.t_ns, "camera": [s.camera] * len(s.t_ns),
                **{c: s.T_world_flange[:, i, 3] for i, c in enumerate("xyz")},
                **{c: q[:, i] for i, c in enumerate(("qw", "qx", "qy", "qz"))},
            }
        )  # fmt: skip
    camera_poses = pa.concat_tables([pa.table(p) for p in poses])
    report = {
        "name": demo_name(recording),
        **figures,
        "samples": len(sel),
        "trimmed_head_s": float(a / params.rate_hz),
        "trimmed_tail_s": float((int(inside.sum()) - b) / params.rate_hz),
        "corner_noise_px": {k: float(v) for k, v in sigmas.items() if k != "mocap"},
        "time_offset_s": offsets,
        "rejected": {
            s.camera: int((~fused.accepted[meas.camera == k]).sum()) for k, s in enumerate(streams)
        },
        "warnings": warnings,
    }
    tables = {"demo": pa.table(cols), "camera_poses": camera_poses}
    if recording.has_table("arm_damping"):
        damping = recording.table("arm_damping")
        tables["arm_damping"] = resample_damping(damping, grid[sel], cols["t"])
    x_sel = fused.p_world[sel]
    try:
        ph = segment_phases(cols["t"], x_sel, wrench[a:b, :3], PhaseParams(), report["name"])
        tables["phases"] = phases_table(report["name"], cols["t"], ph)
        report["phases"] = {"cut_start": ph.cut_start, "cut_end": ph.cut_end}
    except VicError as err:  # a demo without contact still gives a DMP skill
        report["warnings"].append(f"no phases: {err}")
    return ArtifactData("demo", tables, {}, report)


def _columns(table: pa.Table, names: Sequence[str]) -> dict[str, Array]:
    return {n: np.asarray(table.column(n).to_numpy(), dtype=np.float64) for n in names}


def align_set(demos: Sequence[Artifact], params: AlignParams) -> ArtifactData:
    """DTW-align the demos of one scenario onto the medoid's time axis (``aligned_set``).

    Parameters
    ----------
    demos : list of Artifact
        ``demo`` artifacts of one scenario (at least one).
    params : AlignParams
    """
    if not demos:
        raise AlignError("no demos to align")
    names = [optional_field(d.manifest, "report.name", str, d.path, d.path.name) for d in demos]
    frames = {
        n: optional_field(d.manifest, "report.wrench_frame_id", object, d.path, None)
        for n, d in zip(names, demos, strict=True)
    }
    if len(set(frames.values())) > 1:
        raise AlignError(
            "demos have wrench in different frames: "
            + ", ".join(f"{n}: {f}" for n, f in frames.items())
        )
    if len(set(names)) != len(names):
        names = [f"{n}#{i}" for i, n in enumerate(names)]
    series = [_columns(d.table("demo"), ("t", *POSE, *WRENCH)) for d in demos]
    res = dtw_align(
        series,
        params.dtw_features,
        lowpass_s=params.dtw_lowpass_s,
        tool_point_iterations=TOOL_POINT_ITERATIONS if params.dtw_tool_point else 0,
    )
    ref = series[res.reference]
    q_ref = np.array([ref[c][0] for c in ("qw", "qx", "qy", "qz")])
    M = len(ref["t"])
    parts, path_parts, phase_parts = [], [], []
    warnings: list[str] = []
    for name, s, j, path in zip(names, series, res.j_of_i, res.paths, strict=True):
        try:
            xs = np.column_stack([s["x"], s["y"], s["z"]])
            fs = np.column_stack([s["fx"], s["fy"], s["fz"]])
            ph = warp_phases(segment_phases(s["t"], xs, fs, PhaseParams(), name), j)
            phase_parts.append(phases_table(name, ref["t"], ph))
        except VicError as err:
            warnings.append(f"no phases: {err}")
        if np.dot([s[c][0] for c in ("qw", "qx", "qy", "qz")], q_ref) < 0:
            s = {k: (-v if k in ("qw", "qx", "qy", "qz") else v) for k, v in s.items()}
        w = warp_series({k: s[k] for k in (*POSE, *WRENCH)}, j)
        parts.append(
            pa.table({"demo": [name] * M, "k": np.arange(M, dtype=np.int32), "t": ref["t"], **w})
        )
        path_parts.append(
            pa.table({"demo": [name] * len(path), "i": path[:, 0].astype(np.int32),
                      "j": path[:, 1].astype(np.int32)})
        )  # fmt: skip
    if len(demos) == 1:
        warnings.append("a single demo: DTW needs two, it is kept as it is")
    report = {
        "demos": names,
        "reference": names[res.reference],
        "M": M,
        "dtw_distances": res.distances.tolist(),
        "dtw_features": list(params.dtw_features),
        "dtw_tool_point_m": res.tool_point.tolist(),
        "wrench_frame_id": next(iter(frames.values())),
        "warnings": warnings,
    }
    tables = {"aligned": pa.concat_tables(parts), "paths": pa.concat_tables(path_parts)}
    if all(d.has_table("arm_damping") for d in demos):
        tables["arm_damping"] = warp_damping(
            [d.table("arm_damping") for d in demos], names, res.j_of_i
        )
    if phase_parts:
        tables["phases"] = pa.concat_tables(phase_parts)
    return ArtifactData("aligned_set", tables, {}, report)
