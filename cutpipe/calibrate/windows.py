"""The static windows of a calibration session and the observations inside them (data only).

Found by :func:`cutpipe.calibrate.static.find_static_windows`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.frames import transform_from_rt

__all__ = ["Observations", "StaticSearch", "StaticWindow", "mean_transform", "median_period_s"]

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
    """One static window (or rejected candidate) of the flange.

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
    reject : str
        Empty for a usable window; else why every part rejects it, with numbers
        (``too short (...)`` or ``moving (...)``).
    """

    t_start_ns: int
    t_end_ns: int
    T_world_flange: Array
    detections: dict[str, IntArray] = field(default_factory=dict)
    wrench_sensor: Array | None = None
    n_wrench: int = 0
    reject: str = ""

    @property
    def duration_s(self) -> float:
        return (self.t_end_ns - self.t_start_ns) * 1e-9

    @property
    def too_short(self) -> bool:
        """Rejected by every part (too short or moving)."""
        return bool(self.reject)

    def n_detections(self, camera: str) -> int:
        idx = self.detections.get(camera)
        return 0 if idx is None else int(idx.size)


@dataclass(frozen=True)
class StaticSearch:
    """The windows of a session and the thresholds they were found with.

    Attributes
    ----------
    windows : list of StaticWindow
        In time order, rejected candidates included.
    max_speed_m_s, max_angular_speed_deg_s, speed_window_s, min_static_s : float
        The values used (estimated unless set in ``[calibrate]``).
    speed_noise_m_s, angular_noise_deg_s : float
        The robust speed-noise estimates.
    """

    windows: list[StaticWindow]
    max_speed_m_s: float
    max_angular_speed_deg_s: float
    speed_window_s: float
    min_static_s: float
    speed_noise_m_s: float
    angular_noise_deg_s: float

    def as_dict(self) -> dict[str, float]:
        return {
            "max_speed_m_s": self.max_speed_m_s,
            "max_angular_speed_deg_s": self.max_angular_speed_deg_s,
            "speed_window_s": self.speed_window_s,
            "min_static_s": self.min_static_s,
            "speed_noise_m_s": self.speed_noise_m_s,
            "angular_noise_deg_s": self.angular_noise_deg_s,
        }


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


def median_period_s(t_ns: IntArray) -> float:
    """Median sample period of a stamp series, s (NaN for fewer than two distinct stamps)."""
    d: NDArray[np.float64] = np.diff(np.asarray(t_ns, dtype=np.int64)).astype(np.float64)
    d = d[d > 0]
    return float(np.median(d)) * 1e-9 if d.size else float("nan")
