"""Analytic tool motions: ``T_world_flange`` as a function of time.

A motion is evaluated at any time (float seconds from the start of the
recording), so camera frames, wrench samples and the dense truth all read one
exact trajectory; derivatives are central differences of that function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = [
    "Motion",
    "WaypointMotion",
    "acceleration_world",
    "min_jerk",
    "velocity_world",
]

Array = NDArray[np.float64]


class Motion(Protocol):
    """A flange trajectory ``t -> (x_world, R_world_flange)``."""

    @property
    def duration_s(self) -> float:
        """Length of the recording, s."""
        ...

    def pose(self, t_s: Array) -> tuple[Array, Array]:
        """Flange pose at times ``t_s`` (shape (n,), s).

        Returns
        -------
        x_world : array, shape (n, 3), metres
        R_world_flange : array, shape (n, 3, 3)
        """
        ...


def min_jerk(u: Array) -> Array:
    """Minimum-jerk profile ``10u³ − 15u⁴ + 6u⁵`` of ``u`` clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    out: Array = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    return out


def velocity_world(motion: Motion, t_s: Array, h: float = 1e-4) -> Array:
    """Flange velocity, shape (n, 3), m/s, by central differences of ``motion``."""
    xp, _ = motion.pose(t_s + h)
    xm, _ = motion.pose(t_s - h)
    out: Array = (xp - xm) / (2.0 * h)
    return out


def acceleration_world(motion: Motion, t_s: Array, h: float = 1e-3) -> Array:
    """Flange acceleration, shape (n, 3), m/s².

    Analytic when the motion has an ``acceleration`` method, else central
    differences of ``motion.pose``.
    """
    analytic = getattr(motion, "acceleration", None)
    if analytic is not None:
        acc: Array = analytic(t_s)
        return acc
    xp, _ = motion.pose(t_s + h)
    x0, _ = motion.pose(t_s)
    xm, _ = motion.pose(t_s - h)
    out: Array = (xp - 2.0 * x0 + xm) / (h * h)
    return out


@dataclass(frozen=True, eq=False)
class WaypointMotion:
    """Dwell at each pose, move between consecutive poses with minimum jerk.

    Pose ``i`` is held during ``[i (dwell + move), i (dwell + move) + dwell]``;
    position moves along a straight line, orientation along the geodesic,
    both with the minimum-jerk profile.

    Attributes
    ----------
    x_world : array, shape (n_poses, 3), metres
    R_world_flange : array, shape (n_poses, 3, 3)
    dwell_s, move_s : float, s
    """

    x_world: Array
    R_world_flange: Array
    dwell_s: float
    move_s: float

    @property
    def duration_s(self) -> float:
        """Length of the session, s."""
        n = len(self.x_world)
        return n * self.dwell_s + (n - 1) * self.move_s

    def static_windows_s(self) -> Array:
        """Dwell windows ``[start, end]`` per pose, shape (n_poses, 2), s."""
        i = np.arange(len(self.x_world), dtype=np.float64)
        start = i * (self.dwell_s + self.move_s)
        return np.column_stack([start, start + self.dwell_s])

    def _segment(self, t_s: Array) -> tuple[NDArray[np.int64], NDArray[np.int64], Array]:
        """Pose index, next pose index and move fraction in [0, 1] at times ``t_s``."""
        t = np.asarray(t_s, dtype=np.float64)
        n = len(self.x_world)
        period = self.dwell_s + self.move_s
        seg = np.clip(np.floor(t / period).astype(np.int64), 0, n - 1)
        u = np.where(
            seg >= n - 1, 0.0, np.clip((t - seg * period - self.dwell_s) / self.move_s, 0.0, 1.0)
        )
        return seg, np.minimum(seg + 1, n - 1), u

    def acceleration(self, t_s: Array) -> Array:
        """Analytic flange acceleration, shape (n, 3), m/s² (zero in the dwells)."""
        seg, nxt, u = self._segment(t_s)
        s_dd = (60.0 * u - 180.0 * u**2 + 120.0 * u**3) / self.move_s**2
        s_dd = np.where((u > 0.0) & (u < 1.0), s_dd, 0.0)
        out: Array = s_dd[:, None] * (self.x_world[nxt] - self.x_world[seg])
        return out

    def pose(self, t_s: Array) -> tuple[Array, Array]:
        """Flange pose at times ``t_s``, see :meth:`Motion.pose`."""
        seg, nxt, u = self._segment(t_s)
        s = min_jerk(u)
        x = self.x_world[seg] + s[:, None] * (self.x_world[nxt] - self.x_world[seg])
        R_a = self.R_world_flange[seg]
        R_rel = np.einsum("nji,njk->nik", R_a, self.R_world_flange[nxt])
        rv = Rotation.from_matrix(R_rel).as_rotvec() * s[:, None]
        R = np.einsum("nij,njk->nik", R_a, Rotation.from_rotvec(rv).as_matrix())
        return x, R
