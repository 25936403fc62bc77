"""Static windows of a calibration session: where the robot holds the tool still.

The flange speed and angular speed are measured by central differences over
``speed_window_s`` of the flange pose stream; a run of samples below both
thresholds is a static window. Its ends are trimmed by ``trim_s`` (settling
and motion onset) and it must then last ``min_static_s``. Per window: the
mean flange pose (the chordal L2 rotation mean), the marker detections of each
camera inside it and the mean wrench.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.core.camera import CAMERAS
from cutpipe.core.frames import transform_from_rt

__all__ = ["Observations", "StaticWindow", "find_static_windows", "mean_transform"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Observations:
    """The detected marker observations of one camera.

    Attributes
    ----------
    t_ns : array, shape (n,), int64 ns
    corners_px : array, shape (n, 4, 2), px (distorted image, detectMarkers order)
    T_cam_marker : array, shape (n, 4, 4), metres (PnP pose of each detection)
    """

    t_ns: IntArray
    corners_px: Array
    T_cam_marker: Array


@dataclass(frozen=True)
class StaticWindow:
    """One static window of the flange.

    Attributes
    ----------
    t_start_ns, t_end_ns : int, ns
        The window after trimming.
    T_world_flange : array, shape (4, 4)
        Mean flange pose in the window.
    detections : dict camera -> int array
        Indices into that camera's :class:`Observations` inside the window.
    wrench_sensor : array, shape (6,) or None
        Mean raw wrench (fx, fy, fz N, tx, ty, tz N·m) in S, None without samples.
    n_wrench : int
        Wrench samples inside the window.
    too_short : bool
        Shorter than ``min_static_s`` after trimming (rejected by every part).
    """

    t_start_ns: int
    t_end_ns: int
    T_world_flange: Array
    detections: dict[str, IntArray] = field(default_factory=dict)
    wrench_sensor: Array | None = None
    n_wrench: int = 0
    too_short: bool = False

    @property
    def duration_s(self) -> float:
        return (self.t_end_ns - self.t_start_ns) * 1e-9

    def n_detections(self, camera: str) -> int:
        idx = self.detections.get(camera)
        return 0 if idx is None else int(idx.size)


def mean_transform(T: Array) -> Array:
    """Mean of rigid transforms: mean translation, chordal L2 mean rotation.

    Parameters
    ----------
    T : array, shape (n, 4, 4)

    Returns
    -------
    array, shape (4, 4)
    """
    R = Rotation.from_matrix(T[:, :3, :3]).mean().as_matrix()
    return transform_from_rt(R, T[:, :3, 3].mean(axis=0))


def _speeds(t_ns: IntArray, T_world_flange: Array, span_s: float) -> tuple[Array, Array]:
    """Linear (m/s) and angular (rad/s) speed per sample, central differences over ``span_s``."""
    t = (t_ns - t_ns[0]) * 1e-9
    lo = np.searchsorted(t, t - 0.5 * span_s, side="left")
    hi = np.searchsorted(t, t + 0.5 * span_s, side="right") - 1
    lo = np.minimum(lo, np.arange(t.size))
    hi = np.maximum(hi, np.arange(t.size))
    same = hi == lo
    hi = np.where(same & (hi < t.size - 1), hi + 1, hi)
    lo = np.where(same & (hi == lo) & (lo > 0), lo - 1, lo)
    dt = np.maximum(t[hi] - t[lo], 1e-9)
    p = T_world_flange[:, :3, 3]
    speed = np.linalg.norm(p[hi] - p[lo], axis=1) / dt
    R = T_world_flange[:, :3, :3]
    R_rel = np.einsum("nji,njk->nik", R[lo], R[hi])
    ang = Rotation.from_matrix(R_rel).magnitude() / dt
    return speed, np.asarray(ang, dtype=np.float64)


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Inclusive index ranges of the True runs of ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def find_static_windows(
    t_ns: IntArray,
    T_world_flange: Array,
    params: CalibrateParams,
    observations: Mapping[str, Observations] | None = None,
    wrench_t_ns: IntArray | None = None,
    wrench_sensor: Array | None = None,
) -> list[StaticWindow]:
    """Find the static windows of a flange pose stream.

    Parameters
    ----------
    t_ns : array, shape (n,), int64 ns, increasing
    T_world_flange : array, shape (n, 4, 4)
    params : CalibrateParams
    observations : dict camera -> Observations, optional
    wrench_t_ns : array, shape (m,), int64 ns, optional
    wrench_sensor : array, shape (m, 6), N and N·m in S, optional

    Returns
    -------
    list of StaticWindow, in time order (too-short ones included, flagged)
    """
    if t_ns.size < 2:
        return []
    speed, ang = _speeds(t_ns, T_world_flange, params.speed_window_s)
    still = (speed < params.max_speed_m_s) & (ang < np.deg2rad(params.max_angular_speed_deg_s))
    trim_ns = int(round(params.trim_s * 1e9))
    windows: list[StaticWindow] = []
    for i0, i1 in _runs(still):
        t0, t1 = int(t_ns[i0]) + trim_ns, int(t_ns[i1]) - trim_ns
        inside = (t_ns >= t0) & (t_ns <= t1)
        if not inside.any():
            # Nothing left after trimming: report the untrimmed run as too short.
            sel = slice(i0, i1 + 1)
            windows.append(
                StaticWindow(
                    int(t_ns[i0]),
                    int(t_ns[i1]),
                    mean_transform(T_world_flange[sel]),
                    too_short=True,
                )
            )
            continue
        too_short = (t1 - t0) * 1e-9 < params.min_static_s
        dets: dict[str, IntArray] = {}
        for cam in CAMERAS:
            obs = (observations or {}).get(cam)
            if obs is not None:
                dets[cam] = np.flatnonzero((obs.t_ns >= t0) & (obs.t_ns <= t1)).astype(np.int64)
        w_mean: Array | None = None
        n_w = 0
        if wrench_t_ns is not None and wrench_sensor is not None:
            in_w = (wrench_t_ns >= t0) & (wrench_t_ns <= t1)
            n_w = int(in_w.sum())
            if n_w:
                w_mean = wrench_sensor[in_w].mean(axis=0)
        windows.append(
            StaticWindow(
                t0, t1, mean_transform(T_world_flange[inside]), dets, w_mean, n_w, too_short
            )
        )
    return windows
