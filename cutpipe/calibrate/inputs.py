"""Read the tables of a ``recording`` artifact into the arrays calibration works on."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.calibrate.static import Observations
from cutpipe.core.artifacts import Artifact
from cutpipe.core.camera import CAMERAS, CameraModel
from cutpipe.core.fields import input_path
from cutpipe.core.frames import transform_from_pq

__all__ = ["SessionData", "read_session", "source_name"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

_POSE = ("x", "y", "z")
_QUAT = ("qw", "qx", "qy", "qz")
_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


@dataclass(frozen=True)
class SessionData:
    """What a calibration session provides; ``None`` / empty where a topic is absent.

    Attributes
    ----------
    flange_t_ns : array, shape (n,), int64 ns, or None
    T_world_flange : array, shape (n, 4, 4), or None
    cameras : dict camera -> CameraModel
        Cameras with intrinsics (camera_info).
    observations : dict camera -> Observations
        Detected observations per camera with intrinsics (possibly empty).
    wrench_t_ns : array, shape (m,), int64 ns, or None
    wrench_sensor : array, shape (m, 6), N and N·m in S, or None
    wrench_frames : tuple of str
        The distinct ``frame_id`` values of the wrench table.
    tool_t_ns : array, shape (k,), int64 ns on the motion-capture clock, or None
    T_mocap_body : array, shape (k, 4, 4), or None
        The knife's rigid body in the motion-capture frame (``tool_pose``).
    """

    flange_t_ns: IntArray | None = None
    T_world_flange: Array | None = None
    cameras: dict[str, CameraModel] = field(default_factory=dict)
    observations: dict[str, Observations] = field(default_factory=dict)
    wrench_t_ns: IntArray | None = None
    wrench_sensor: Array | None = None
    wrench_frames: tuple[str, ...] = ()
    tool_t_ns: IntArray | None = None
    T_mocap_body: Array | None = None


def source_name(recording: Artifact) -> str:
    """The recording file an artifact was ingested from (for messages), else its folder."""
    path = input_path(recording.manifest, "recording", recording.path)
    return path or str(recording.path)


def _cols(table: pa.Table, names: tuple[str, ...]) -> Array:
    return np.column_stack([table.column(n).to_numpy() for n in names]).astype(np.float64)


def _pose(table: pa.Table) -> Array:
    return transform_from_pq(_cols(table, _POSE), _cols(table, _QUAT))


def read_session(recording: Artifact) -> SessionData:
    """Read flange pose, camera intrinsics, marker observations and wrench, if present."""
    flange_t: IntArray | None = None
    T_wf: Array | None = None
    if recording.has_table("flange_pose"):
        fp = recording.table("flange_pose")
        if fp.num_rows:
            flange_t = fp.column("t_ns").to_numpy().astype(np.int64)
            T_wf = _pose(fp)
    cameras: dict[str, CameraModel] = {}
    observations: dict[str, Observations] = {}
    if recording.has_table("camera_info"):
        for row in recording.table("camera_info").to_pylist():
            if row["camera"] in CAMERAS:
                cameras[row["camera"]] = CameraModel(
                    K=np.array(row["K"], dtype=np.float64).reshape(3, 3),
                    D=np.array(row["D"], dtype=np.float64),
                    width=int(row["width"]),
                    height=int(row["height"]),
                    distortion_model=str(row["distortion_model"]),
                )
    if cameras and recording.has_table("marker_observations"):
        mo = recording.table("marker_observations")
        cam_col = np.asarray(mo.column("camera").to_pylist(), dtype=object)
        detected = mo.column("detected").to_numpy(zero_copy_only=False).astype(bool)
        corners = _cols(mo, tuple(f"{a}{i}" for i in range(4) for a in ("u", "v")))
        pq = np.hstack([_cols(mo, _POSE), _cols(mo, _QUAT)])
        finite = np.all(np.isfinite(corners), axis=1) & np.all(np.isfinite(pq), axis=1)
        finite &= np.linalg.norm(pq[:, 3:], axis=1) > 0.5
        T_cm = np.full((len(pq), 4, 4), np.nan)
        if finite.any():
            T_cm[finite] = transform_from_pq(pq[finite, :3], pq[finite, 3:])
        t_ns = mo.column("t_ns").to_numpy().astype(np.int64)
        for cam in cameras:
            sel = (cam_col == cam) & detected & finite
            observations[cam] = Observations(t_ns[sel], corners[sel].reshape(-1, 4, 2), T_cm[sel])
    wrench_t: IntArray | None = None
    wrench: Array | None = None
    frames: tuple[str, ...] = ()
    if recording.has_table("wrench"):
        wt = recording.table("wrench")
        if wt.num_rows:
            wrench_t = wt.column("t_ns").to_numpy().astype(np.int64)
            wrench = _cols(wt, _WRENCH)
            frames = tuple(sorted(set(wt.column("frame_id").to_pylist())))
    tool_t: IntArray | None = None
    T_mb: Array | None = None
    if recording.has_table("tool_pose"):
        tp = recording.table("tool_pose")
        if tp.num_rows:
            tool_t = tp.column("t_ns").to_numpy().astype(np.int64)
            T_mb = _pose(tp)
    return SessionData(
        flange_t, T_wf, cameras, observations, wrench_t, wrench, frames, tool_t, T_mb
    )
