"""What the views and the report draw, read out of artifacts once (no drawing here).

Every function takes an opened :class:`~cutpipe.core.artifacts.Artifact` and
returns plain numpy arrays, so the rerun views (:mod:`cutpipe.viz.rrd`) and the
matplotlib report (:mod:`cutpipe.report`) show exactly the same numbers. Time is
float seconds: from the first stamp of a recording, or the ``t`` column of a
demo.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.core.fields import input_path, optional_field
from cutpipe.core.frames import invert_transform, transform_from_pq

__all__ = [
    "CalibrationScene",
    "DemoTrack",
    "MarkerTrack",
    "RecordingData",
    "WrenchTrack",
    "calibration_scene",
    "demo_track",
    "input_artifact",
    "recording_data",
]

Array = NDArray[np.float64]
CAMERAS = ("cam1", "cam2")


def _cols(table: pa.Table, names: tuple[str, ...]) -> Array:
    return np.column_stack([table.column(n).to_numpy() for n in names]).astype(np.float64)


POS = ("x", "y", "z")
QUAT = ("qw", "qx", "qy", "qz")
FORCE = ("fx", "fy", "fz")
TORQUE = ("tx", "ty", "tz")


@dataclass(frozen=True)
class WrenchTrack:
    """A wrench series: t (n,) s, force (n, 3) N, torque (n, 3) N·m, in ``frame``."""

    t: Array
    force: Array
    torque: Array
    frame: str


@dataclass(frozen=True)
class MarkerTrack:
    """One camera's marker observations.

    t (n,) s; detected (n,) bool; corners_px (n, 4, 2), NaN when not detected;
    x_cam (n, 3) m, T_camK_marker position; reproj_px (n,); image size (w, h) px.
    """

    t: Array
    detected: NDArray[np.bool_]
    corners_px: Array
    x_cam: Array
    reproj_px: Array
    size_px: tuple[int, int]


@dataclass(frozen=True)
class RecordingData:
    """A recording: its marker tracks by camera, the raw wrench, the flange pose."""

    t0_ns: int
    markers: dict[str, MarkerTrack]
    wrench: WrenchTrack | None
    flange_t: Array | None
    flange_T: Array | None  # (n, 4, 4), T_world_flange


def recording_data(art: Artifact) -> RecordingData:
    """Everything a recording view shows; time from the first stamp of any table."""
    tables: dict[str, pa.Table] = {}
    for name in ("wrench", "flange_pose", "marker_observations"):
        if art.has_table(name):
            tables[name] = art.table(name)
    starts = [int(t.column("t_ns").to_numpy().min()) for t in tables.values() if t.num_rows]
    t0 = min(starts) if starts else 0

    def secs(t: pa.Table) -> Array:
        out: Array = (t.column("t_ns").to_numpy() - t0).astype(np.float64) * 1e-9
        return out

    markers: dict[str, MarkerTrack] = {}
    sizes: dict[str, tuple[int, int]] = {}
    if art.has_table("camera_info"):
        info = art.table("camera_info").to_pylist()
        sizes = {str(r["camera"]): (int(r["width"]), int(r["height"])) for r in info}
    if "marker_observations" in tables:
        obs = tables["marker_observations"]
        cams = np.asarray(obs.column("camera").to_pylist(), dtype=object)
        corners_names = tuple(f"{a}{i}" for i in range(4) for a in ("u", "v"))
        for cam in sorted(set(cams.tolist())):
            sel = obs.filter(pa.array(cams == cam))
            markers[str(cam)] = MarkerTrack(
                t=secs(sel),
                detected=sel.column("detected").to_numpy(zero_copy_only=False).astype(bool),
                corners_px=_cols(sel, corners_names).reshape(-1, 4, 2),
                x_cam=_cols(sel, POS),
                reproj_px=_cols(sel, ("reproj_px",))[:, 0],
                size_px=sizes.get(str(cam), (0, 0)),
            )
    wrench = None
    if "wrench" in tables and tables["wrench"].num_rows:
        w = tables["wrench"]
        frame = str(w.column("frame_id")[0].as_py())
        wrench = WrenchTrack(secs(w), _cols(w, FORCE), _cols(w, TORQUE), frame or "S")
    flange_t = flange_T = None
    if "flange_pose" in tables and tables["flange_pose"].num_rows:
        fp = tables["flange_pose"]
        flange_t, flange_T = secs(fp), transform_from_pq(_cols(fp, POS), _cols(fp, QUAT))
    return RecordingData(t0, markers, wrench, flange_t, flange_T)


@dataclass(frozen=True)
class CalibrationScene:
    """A calibration in the world: cameras, the static flange and marker poses, residuals.

    cameras : name -> (T_world_camK (4, 4), K (3, 3), (width, height) px)
    T_world_flange, T_world_marker : (n, 4, 4), one per used static window
    residuals : name -> value (units in the name)
    """

    cameras: dict[str, tuple[Array, Array, tuple[int, int]]]
    T_world_flange: Array
    T_world_marker: Array | None
    residuals: dict[str, float]
    windows: list[dict[str, Any]] = field(default_factory=list)


def calibration_scene(art: Artifact) -> CalibrationScene:
    """The cameras, static poses and residuals of a ``calibration`` artifact."""
    a = art.arrays("calibration")
    cameras = {}
    for k in (1, 2):
        if f"T_world_cam{k}" in a and f"K{k}" in a:
            size = a.get(f"image_size{k}", np.array([0, 0]))
            cameras[f"cam{k}"] = (a[f"T_world_cam{k}"], a[f"K{k}"], (int(size[0]), int(size[1])))
    win = art.table("static_windows")
    T_wf = transform_from_pq(_cols(win, POS), _cols(win, QUAT)).reshape(-1, 4, 4)
    T_wm = None
    if "T_marker_flange" in a:
        T_wm = T_wf @ invert_transform(a["T_marker_flange"])
    residuals = {
        k: float(v)
        for k, v in sorted(a.items())
        if v.shape == () and k not in ("mass_kg",) and np.isfinite(v)
    }
    if "mass_kg" in a:
        residuals["mass_kg"] = float(a["mass_kg"])
    return CalibrationScene(cameras, T_wf, T_wm, residuals, win.to_pylist())


@dataclass(frozen=True)
class DemoTrack:
    """A demo: t (n,) s, x (n, 3) m, quat_wxyz (n, 4), wrench (n, 6) at E; cameras' own poses.

    cameras : name -> (t (m,) s on the demo's axis, x (m, 3) m, quat_wxyz (m, 4))
    std : (n, 2), position std m and orientation std rad
    """

    name: str
    t: Array
    x: Array
    quat_wxyz: Array
    wrench: Array
    cameras: dict[str, tuple[Array, Array, Array]]
    std: Array


def demo_track(art: Artifact) -> DemoTrack:
    """The fused trajectory, the wrench and each camera's own estimate of a ``demo``."""
    d = art.table("demo")
    t_ns0 = int(d.column("t_ns")[0].as_py()) if d.num_rows else 0
    t = _cols(d, ("t",))[:, 0]
    t_off = float(t[0]) if len(t) else 0.0
    cameras: dict[str, tuple[Array, Array, Array]] = {}
    if art.has_table("camera_poses"):
        cp = art.table("camera_poses")
        cams = np.asarray(cp.column("camera").to_pylist(), dtype=object)
        for cam in sorted(set(cams.tolist())):
            sel = cp.filter(pa.array(cams == cam))
            tc = (sel.column("t_ns").to_numpy() - t_ns0).astype(np.float64) * 1e-9 + t_off
            cameras[str(cam)] = (tc, _cols(sel, POS), _cols(sel, QUAT))
    name = optional_field(art.manifest, "report.name", str, art.path, art.path.name)
    return DemoTrack(
        name=name,
        t=t,
        x=_cols(d, POS),
        quat_wxyz=_cols(d, QUAT),
        wrench=_cols(d, FORCE + TORQUE),
        cameras=cameras,
        std=_cols(d, ("pos_std_m", "rot_std_rad")),
    )


def input_artifact(art: Artifact, name: str, kind: str) -> Artifact | None:
    """The input ``name`` of ``art`` if it can still be found in its store, else None.

    Found through :func:`cutpipe.core.follow.find_input`: an input found outside
    the store, or with another content hash than the recorded one, is refused.
    """
    from cutpipe.core.follow import find_input

    if input_path(art.manifest, name, art.path) is None:
        return None
    return find_input(art, name, kind)
