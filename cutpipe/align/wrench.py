"""The wrench of a demo: low-pass, resample, S → E, bias and tool gravity removed.

The raw wrench ``(f_S, τ_S)`` is filtered with a zero-phase Butterworth
low-pass (``sosfiltfilt``: no lag against the poses), interpolated onto the
pose grid, stripped of the sensor bias and of the tool's gravity load
``f_g = m R_sensor_world g``, ``τ_g = c × f_g`` (``R_sensor_world`` from the
fused orientation) and moved to the flange with the adjoint of
``T_flange_sensor``: ``f_E = R_flange_sensor f_S``, ``τ_E = R_flange_sensor
τ_S + p × f_E`` with ``p`` the sensor origin in E. Both steps are linear, so
removing the load in S before the transform equals removing it in E after.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, sosfiltfilt

from cutpipe.align.errors import AlignError
from cutpipe.core.constants import GRAVITY_WORLD

__all__ = ["DEFAULT_CUTOFF_HZ", "GRAVITY_WORLD", "compensated_wrench_flange", "lowpass_wrench"]

#: Default cut-off of the wrench low-pass, Hz, and its largest share of the F/T rate.
DEFAULT_CUTOFF_HZ = 80.0
MAX_CUTOFF_SHARE = 0.4

Array = NDArray[np.float64]


def lowpass_wrench(
    t_ns: NDArray[np.int64],
    wrench: Array,
    cutoff_hz: float | None,
    order: int,
    where: str = "wrench",
) -> Array:
    """Zero-phase Butterworth low-pass of a wrench series, on any sampling.

    The series is interpolated onto a uniform grid at its median rate (the
    filter's design rate), filtered there and read back at its own stamps, so
    dropped samples and jittered stamps do not bend the filter's time axis.

    Parameters
    ----------
    t_ns : array, shape (n,), int64 ns
        Sample stamps, increasing (any spacing; the rate is the median period).
    wrench : array, shape (n, 6), N and N·m
    cutoff_hz : float or None
        None: :data:`DEFAULT_CUTOFF_HZ`, at most ``MAX_CUTOFF_SHARE`` times the rate.
    order : int

    Returns
    -------
    wrench_filtered : array, shape (n, 6)
    """
    if len(t_ns) < 2:
        raise AlignError(f"{where}: {len(t_ns)} wrench samples, need at least 2")
    d = np.diff(t_ns)
    fs = 1e9 / float(np.median(d[d > 0])) if np.any(d > 0) else float("nan")
    if cutoff_hz is None:
        cutoff_hz = min(DEFAULT_CUTOFF_HZ, MAX_CUTOFF_SHARE * fs)
    if cutoff_hz >= 0.5 * fs:
        raise AlignError(
            f"{where}: [align] wrench_cutoff_hz = {cutoff_hz:g} Hz is not below the Nyquist "
            f"frequency {0.5 * fs:g} Hz of the {fs:g} Hz wrench"
        )
    sos = butter(order, cutoff_hz, btype="low", fs=fs, output="sos")
    t = (t_ns - t_ns[0]).astype(np.float64) * 1e-9
    uniform = np.arange(0.0, t[-1] + 0.5 / fs, 1.0 / fs)
    w = np.column_stack([np.interp(uniform, t, wrench[:, i]) for i in range(wrench.shape[1])])
    padlen = min(3 * (2 * len(sos) + 1) * 2, len(uniform) - 1)
    f = sosfiltfilt(sos, w, axis=0, padlen=padlen)
    out: Array = np.column_stack([np.interp(t, uniform, f[:, i]) for i in range(f.shape[1])])
    return out


def compensated_wrench_flange(
    t_ns: NDArray[np.int64],
    wrench_sensor: Array,
    grid_ns: NDArray[np.int64],
    R_world_flange: Array,
    T_flange_sensor: Array,
    force_bias: Array,
    torque_bias: Array,
    mass_kg: float,
    com_sensor_m: Array,
) -> Array:
    """The contact wrench at E in E on the pose grid.

    Parameters
    ----------
    t_ns : array, shape (n,), int64 ns
    wrench_sensor : array, shape (n, 6), N and N·m
        Filtered raw wrench at S in S.
    grid_ns : array, shape (m,), int64 ns
    R_world_flange : array, shape (m, 3, 3)
        Fused orientation on the grid.
    T_flange_sensor : array, shape (4, 4), metres
    force_bias, torque_bias : array, shape (3,), N and N·m, in S
    mass_kg : float
    com_sensor_m : array, shape (3,), metres, in S

    Returns
    -------
    wrench_flange : array, shape (m, 6): ``fx, fy, fz`` N and ``tx, ty, tz`` N·m at E in E
    """
    t_rel = (t_ns - t_ns[0]).astype(np.float64)
    g_rel = (grid_ns - t_ns[0]).astype(np.float64)
    w = np.column_stack([np.interp(g_rel, t_rel, wrench_sensor[:, i]) for i in range(6)])
    R_flange_sensor = T_flange_sensor[:3, :3]
    R_world_sensor = R_world_flange @ R_flange_sensor
    force_gravity_sensor = mass_kg * np.einsum("nji,j->ni", R_world_sensor, GRAVITY_WORLD)
    torque_gravity_sensor = np.cross(com_sensor_m[None, :], force_gravity_sensor)
    force_sensor = w[:, :3] - force_bias - force_gravity_sensor
    torque_sensor = w[:, 3:] - torque_bias - torque_gravity_sensor
    force_flange = force_sensor @ R_flange_sensor.T
    torque_flange = torque_sensor @ R_flange_sensor.T + np.cross(
        T_flange_sensor[:3, 3][None, :], force_flange
    )
    out: Array = np.hstack([force_flange, torque_flange])
    return out
