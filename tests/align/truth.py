"""Ground-truth helpers of the align tests and bench: calibration from the truth, errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.align import AlignParams
from cutpipe.align.fusion import Measurement, fuse_poses
from cutpipe.align.measurements import camera_streams
from cutpipe.align.stage import SIGMA_PER_REPROJ
from cutpipe.core.artifacts import Artifact
from cutpipe.core.frames import quat_from_matrix, rotation_from_quat, transform_from_pq
from cutpipe.synth import truth_paths

CAL_KEYS = (
    "T_world_cam1", "T_world_cam2", "T_marker_flange", "T_flange_sensor",
    "force_bias", "torque_bias", "com_sensor_m",
)  # fmt: skip


def calibration_from_truth(recording: Path) -> dict[str, np.ndarray]:
    """The exact calibration of a generated recording, as calibration arrays."""
    truth = json.loads(truth_paths(recording)[0].read_text())
    cal = {k: np.asarray(truth[k], dtype=np.float64) for k in CAL_KEYS}
    cal["mass_kg"] = np.asarray(float(truth["mass_kg"]))
    return cal


def load_truth(recording: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    j, n = truth_paths(recording)
    with np.load(n, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return json.loads(j.read_text()), arrays


def _interp(t_ns: np.ndarray, tz: dict[str, np.ndarray], key: str) -> np.ndarray:
    t = (t_ns - tz["traj_t_ns"][0]).astype(float)
    tt = (tz["traj_t_ns"] - tz["traj_t_ns"][0]).astype(float)
    a = tz[key]
    return np.column_stack([np.interp(t, tt, a[:, i]) for i in range(a.shape[1])])


def pose_rmse(
    t_ns: np.ndarray, p: np.ndarray, q_wxyz: np.ndarray, recording: Path
) -> tuple[float, float]:
    """(mm, deg) RMSE of flange poses against the truth."""
    _, tz = load_truth(recording)
    pt = _interp(t_ns, tz, "traj_x")
    qt = _interp(t_ns, tz, "traj_quat_wxyz")
    ang = (rotation_from_quat(q_wxyz) * rotation_from_quat(qt).inv()).magnitude()
    return float(np.sqrt(np.mean(np.sum((p - pt) ** 2, 1))) * 1e3), float(
        np.rad2deg(np.sqrt(np.mean(ang**2)))
    )


def table_pose_rmse(table: pa.Table, recording: Path) -> tuple[float, float]:
    c = {n: table.column(n).to_numpy() for n in table.column_names if n != "camera"}
    p = np.column_stack([c["x"], c["y"], c["z"]])
    q = np.column_stack([c["qw"], c["qx"], c["qy"], c["qz"]])
    return pose_rmse(c["t_ns"], p, q, recording)


def camera_rmse(recording: Path, obs: pa.Table) -> dict[str, float]:
    """Position RMSE (mm) of each camera alone and of the naive average of both."""
    truth, tz = load_truth(recording)
    T_mf = np.asarray(truth["T_marker_flange"])
    cams = np.asarray(obs.column("camera").to_pylist())
    det = obs.column("detected").to_numpy(zero_copy_only=False)
    t_ns = obs.column("t_ns").to_numpy()
    out: dict[str, float] = {}
    series = {}
    for cam in ("cam1", "cam2"):
        m = (cams == cam) & det
        p = np.column_stack([obs.column(c).to_numpy()[m] for c in "xyz"])
        q = np.column_stack([obs.column(c).to_numpy()[m] for c in ("qw", "qx", "qy", "qz")])
        T = np.asarray(truth[f"T_world_{cam}"]) @ transform_from_pq(p, q) @ T_mf
        e = T[:, :3, 3] - _interp(t_ns[m], tz, "traj_x")
        out[cam] = float(np.sqrt(np.mean(np.sum(e**2, 1))) * 1e3)
        series[cam] = (t_ns[m], T[:, :3, 3])
    # Naive average: each camera's pose held (zero-order) at the other's times, averaged.
    t_all = np.union1d(series["cam1"][0], series["cam2"][0])
    held = []
    for cam in ("cam1", "cam2"):
        t, p = series[cam]
        idx = np.clip(np.searchsorted(t, t_all, side="right") - 1, 0, len(t) - 1)
        held.append(p[idx])
    e = 0.5 * (held[0] + held[1]) - _interp(t_all, tz, "traj_x")
    out["naive_average"] = float(np.sqrt(np.mean(np.sum(e**2, 1))) * 1e3)
    return out


def wrench_rmse(table: pa.Table, recording: Path) -> tuple[float, float]:
    """(N, N·m) RMSE of the demo table's wrench against the true compensated wrench."""
    _, tz = load_truth(recording)
    w = np.column_stack([table.column(c).to_numpy() for c in ("fx", "fy", "fz", "tx", "ty", "tz")])
    wt = _interp(table.column("t_ns").to_numpy(), tz, "wrench_flange_true")
    e = w - wt
    return float(np.sqrt(np.mean(np.sum(e[:, :3] ** 2, 1)))), float(
        np.sqrt(np.mean(np.sum(e[:, 3:] ** 2, 1)))
    )


def _phase(t_ns: np.ndarray, tz: dict[str, np.ndarray]) -> np.ndarray:
    t0 = tz["traj_t_ns"][0]
    return np.interp(
        (t_ns - t0).astype(float), (tz["traj_t_ns"] - t0).astype(float), tz["traj_phase"]
    )


def correspondence_error(
    ref_t_ns: np.ndarray, ref_rec: Path, t_ns: np.ndarray, rec: Path, j_of_i: np.ndarray
) -> np.ndarray:
    """|recovered - true| demo index per reference sample, where the phase is not idle."""
    phi_ref = _phase(ref_t_ns, load_truth(ref_rec)[1])
    phi = np.maximum.accumulate(_phase(t_ns, load_truth(rec)[1]))
    ok = (phi_ref > 0.01) & (phi_ref < 0.99)
    j_true = np.interp(phi_ref, phi + np.arange(len(phi)) * 1e-12, np.arange(len(phi)))
    return np.abs(j_of_i - j_true)[ok]


def _measurements(streams: list[Any]) -> Measurement:
    t = np.concatenate([s.t_ns for s in streams])
    o = np.argsort(t, kind="stable")
    sig = [SIGMA_PER_REPROJ * np.sqrt(np.mean(s.reproj_px**2)) for s in streams]
    return Measurement(
        t[o], np.concatenate([np.full(len(s.t_ns), i) for i, s in enumerate(streams)])[o],
        np.concatenate([s.T_world_flange[:, :3, 3] for s in streams])[o],
        np.concatenate([s.T_world_flange[:, :3, :3] for s in streams])[o],
        np.concatenate([s.cov_unit * g**2 for s, g in zip(streams, sig, strict=True)])[o],
    )  # fmt: skip


def fused_at_camera_frames(
    recording: Path, artifact: Artifact, marker_size_m: float, params: AlignParams | None = None
) -> dict[str, tuple[float, float, float]]:
    """Per camera, position RMSE (mm) against the truth (true calibration).

    Returns ``camera -> (raw, fused, alone)``: the camera's own detections at
    its frames, the fusion of both cameras at the same instants, and the
    fusion of that camera alone on a 50 Hz grid.
    """
    p = params or AlignParams()
    cal = calibration_from_truth(recording)
    streams = camera_streams(
        artifact.table("marker_observations"), artifact.table("camera_info"),
        {c: cal[f"T_world_{c}"] for c in ("cam1", "cam2")}, cal["T_marker_flange"],
        marker_size_m,
    )  # fmt: skip
    both = _measurements(streams)
    lo, hi = max(s.t_ns[0] for s in streams), min(s.t_ns[-1] for s in streams)
    grid = np.arange(lo, hi, 20_000_000, dtype=np.int64)
    out = {}
    for s in streams:
        m = (s.t_ns >= lo) & (s.t_ns <= hi)
        T = s.T_world_flange[m]
        raw = pose_rmse(s.t_ns[m], T[:, :3, 3], quat_from_matrix(T[:, :3, :3]), recording)[0]
        f = fuse_poses(both, s.t_ns[m], p.accel_noise, p.ang_accel_noise, p.gate_chi2)
        fused = pose_rmse(f.t_ns, f.p_world, quat_from_matrix(f.R_world_flange), recording)[0]
        a = fuse_poses(_measurements([s]), grid, p.accel_noise, p.ang_accel_noise, p.gate_chi2)
        alone = pose_rmse(a.t_ns, a.p_world, quat_from_matrix(a.R_world_flange), recording)[0]
        out[s.camera] = (raw, fused, alone)
    return out
