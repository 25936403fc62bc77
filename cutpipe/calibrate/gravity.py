"""Gravity and bias identification of the F/T sensor (Kubus, Kröger & Wahl, IROS 2008).

At a static pose the raw wrench in the sensor frame S is

    f_S = f_bias + m g_S,    τ_S = τ_bias + (m c) × g_S,    g_S = R_sensor_world g_world,

linear in the ten unknowns ``θ = (m, m c, f_bias, τ_bias)``. Stacking the six
rows of every static window gives ``A θ = b``, solved by least squares on the
column-scaled design matrix (whose condition number is reported). The method
of KTH's ``force_torque_tools`` is the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.constants import GRAVITY_WORLD

__all__ = ["GravityResult", "design_matrix", "identify_gravity", "gravity_spread_deg"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class GravityResult:
    """Identified tool load and sensor bias, in S.

    Attributes
    ----------
    mass_kg : float, kg
    com_sensor_m : array, shape (3,), m in S
    force_bias : array, shape (3,), N in S
    torque_bias : array, shape (3,), N·m in S
    condition_number : float
        Of the design matrix with unit-norm columns.
    force_rms_n, torque_rms_nm : float
        In-sample RMS residual per component.
    heldout_force_rms_n, heldout_torque_rms_nm : float
        Leave-one-window-out RMS prediction residual per component.
    cone_deg : float, deg
        Largest angle between two gravity directions in S.
    n_poses : int
    """

    mass_kg: float
    com_sensor_m: Array
    force_bias: Array
    torque_bias: Array
    condition_number: float
    force_rms_n: float
    torque_rms_nm: float
    heldout_force_rms_n: float
    heldout_torque_rms_nm: float
    cone_deg: float
    n_poses: int


def _skew(v: Array) -> Array:
    """Cross-product matrices, shape (n, 3, 3), of vectors (n, 3)."""
    z = np.zeros(len(v))
    return np.stack(
        [
            np.stack([z, -v[:, 2], v[:, 1]], axis=-1),
            np.stack([v[:, 2], z, -v[:, 0]], axis=-1),
            np.stack([-v[:, 1], v[:, 0], z], axis=-1),
        ],
        axis=1,
    )


def design_matrix(g_sensor: Array) -> Array:
    """The stacked design matrix of the gravity model.

    Parameters
    ----------
    g_sensor : array, shape (n, 3), m/s², gravity in S at each pose

    Returns
    -------
    array, shape (6 n, 10)
        Columns: m, m c (3), f_bias (3), τ_bias (3); rows per pose fx..fz, tx..tz.
    """
    n = len(g_sensor)
    A = np.zeros((n, 6, 10))
    A[:, :3, 0] = g_sensor
    A[:, :3, 4:7] = np.eye(3)
    A[:, 3:, 1:4] = -_skew(g_sensor)  # (m c) × g = −[g]× (m c)
    A[:, 3:, 7:10] = np.eye(3)
    return A.reshape(6 * n, 10)


def gravity_spread_deg(g_sensor: Array) -> float:
    """Largest angle between two gravity directions, deg."""
    u = g_sensor / np.linalg.norm(g_sensor, axis=1, keepdims=True)
    cos = np.clip(u @ u.T, -1.0, 1.0)
    return float(np.rad2deg(np.arccos(cos.min())))


def _solve(A: Array, b: Array) -> tuple[Array, float]:
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    As = A / scale
    theta_s, *_ = np.linalg.lstsq(As, b, rcond=None)
    s = np.linalg.svd(As, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    return theta_s / scale, cond


def _rms_parts(res: Array) -> tuple[float, float]:
    r = res.reshape(-1, 6)
    return float(np.sqrt(np.mean(r[:, :3] ** 2))), float(np.sqrt(np.mean(r[:, 3:] ** 2)))


def identify_gravity(R_world_sensor: Array, wrench_sensor: Array) -> GravityResult:
    """Identify mass, centre of mass and biases from static mean wrenches.

    Parameters
    ----------
    R_world_sensor : array, shape (n, 3, 3)
        Sensor orientation at each static pose.
    wrench_sensor : array, shape (n, 6), N and N·m in S
        Mean raw wrench at each static pose.

    Returns
    -------
    GravityResult
        The caller checks ``cone_deg``, ``condition_number`` and ``n_poses``.
    """
    g_sensor = np.einsum("nji,j->ni", R_world_sensor, GRAVITY_WORLD)
    A = design_matrix(g_sensor)
    b = wrench_sensor.reshape(-1)
    theta, cond = _solve(A, b)
    f_rms, t_rms = _rms_parts(A @ theta - b)
    n = len(g_sensor)
    held = np.zeros((n, 6))
    if n > 3:
        for i in range(n):
            keep = np.ones(n, dtype=bool)
            keep[i] = False
            rows = np.repeat(keep, 6)
            th_i, _ = _solve(A[rows], b[rows])
            held[i] = A[~rows] @ th_i - b[~rows]
    hf, ht = _rms_parts(held) if n > 3 else (float("nan"), float("nan"))
    m = float(theta[0])
    com = theta[1:4] / m if m != 0 else np.full(3, np.nan)
    return GravityResult(
        mass_kg=m,
        com_sensor_m=com,
        force_bias=theta[4:7].copy(),
        torque_bias=theta[7:10].copy(),
        condition_number=cond,
        force_rms_n=f_rms,
        torque_rms_nm=t_rms,
        heldout_force_rms_n=hf,
        heldout_torque_rms_nm=ht,
        cone_deg=gravity_spread_deg(g_sensor),
        n_poses=n,
    )
