"""Fusion of the two cameras' flange poses: error-state Kalman filter and RTS smoother.

Model
-----
Nominal state ``(p, v, R, ω)``: flange position and velocity in W (m, m/s),
orientation ``R_world_flange`` and angular velocity in W (rad/s), constant
velocity in both: ``p ← p + v dt``, ``R ← exp(ω dt) R``. The filter runs on
the 12-dimensional error state ``(δp, δv, δθ, δω)`` with ``R_true =
exp([δθ]×) R``: orientation never passes through Euler angles or a global
chart, the error is re-injected into the nominal state after every update.
Process noise is white acceleration (``accel_noise``, m²/s³) and white
angular acceleration (``ang_accel_noise``, rad²/s³), the discretised
Singer-free CV model ``[[q dt³/3, q dt²/2], [q dt²/2, q dt]]`` per axis.

Why a linear KF (``filterpy.kalman.KalmanFilter``) and not a UKF: in error
coordinates both the transition and the measurement ``(δp, δθ)`` are
linear (``H`` selects them); the only nonlinearity, composing rotations, is
done exactly in the nominal state. A UKF would spend 25 sigma points per step
to linearise something that is already linear.

Measurements are the per-camera flange poses, asynchronous, each with its own
covariance from the PnP geometry (:mod:`cutpipe.align.measurements`). A
detection whose innovation has a squared Mahalanobis distance above
``gate_chi2`` (6 degrees of freedom) is rejected: that catches the IPPE
ambiguity flips, which are degrees away from the prediction. A flip is a
single frame; when ``MAX_REJECTED_RUN`` detections in a row fail the gate it is
the prediction that is lost (a fast move during an occlusion), not the camera,
and the next detection is taken to re-acquire the track. After the
forward pass a Rauch–Tung–Striebel smoother runs over the whole recording on
the same error-state linearisation (the difference between smoothed and
predicted nominal states is taken with ``log`` on SO(3)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["FusedPoses", "Measurement", "fuse_poses"]

Array = NDArray[np.float64]

#: Consecutive gated-out detections after which the next one is accepted (re-acquisition).
MAX_REJECTED_RUN = 3


@dataclass(frozen=True, eq=False)
class Measurement:
    """Time-ordered detections of all cameras, pooled.

    Attributes
    ----------
    t_ns : array, shape (n,), int64 ns
    camera : array, shape (n,), int
        Index of the camera that made each detection.
    p_world : array, shape (n, 3), metres
        Flange position seen by the camera.
    R_world_flange : array, shape (n, 3, 3)
    cov : array, shape (n, 6, 6)
        Covariance of ``(δp, δθ)`` in W, m² and rad².
    """

    t_ns: NDArray[np.int64]
    camera: NDArray[np.int64]
    p_world: Array
    R_world_flange: Array
    cov: Array


@dataclass(frozen=True, eq=False)
class FusedPoses:
    """The smoothed flange pose on the output grid.

    Attributes
    ----------
    t_ns : array, shape (m,), int64 ns
    p_world : array, shape (m, 3), metres
    v_world : array, shape (m, 3), m/s
    R_world_flange : array, shape (m, 3, 3)
    omega_world : array, shape (m, 3), rad/s
    pos_std_m : array, shape (m,)
        sqrt of the trace of the smoothed position covariance, m.
    rot_std_rad : array, shape (m,)
        sqrt of the trace of the smoothed orientation covariance, rad.
    accepted : array, shape (n,), bool
        Per measurement: passed the gate.
    """

    t_ns: NDArray[np.int64]
    p_world: Array
    v_world: Array
    R_world_flange: Array
    omega_world: Array
    pos_std_m: Array
    rot_std_rad: Array
    accepted: NDArray[np.bool_]


def _so3_exp(rotvec: Array) -> Array:
    m: Array = Rotation.from_rotvec(rotvec).as_matrix()
    return m


def _so3_log(R: Array) -> Array:
    v: Array = Rotation.from_matrix(R).as_rotvec()
    return v


def _transition(dt: float, omega: Array, q_pos: float, q_rot: float) -> tuple[Array, Array]:
    """Error-state transition F (12, 12) and process noise Q (12, 12) over ``dt`` s."""
    F = np.eye(12)
    F[0:3, 3:6] = dt * np.eye(3)
    F[6:9, 6:9] = _so3_exp(omega * dt)
    F[6:9, 9:12] = dt * np.eye(3)
    Q = np.zeros((12, 12))
    for i, q in ((0, q_pos), (6, q_rot)):
        Q[i : i + 3, i : i + 3] = q * dt**3 / 3.0 * np.eye(3)
        Q[i : i + 3, i + 3 : i + 6] = Q[i + 3 : i + 6, i : i + 3] = q * dt**2 / 2.0 * np.eye(3)
        Q[i + 3 : i + 6, i + 3 : i + 6] = q * dt * np.eye(3)
    return F, Q


def _inject(x: Array, R: Array, d: Array) -> tuple[Array, Array]:
    """Nominal ``(p, v, ·, ω)`` vector (12,) and R (3, 3) plus an error ``d`` (12,)."""
    out = x + d
    out[6:9] = 0.0
    return out, _so3_exp(d[6:9]) @ R


def fuse_poses(
    meas: Measurement,
    grid_ns: NDArray[np.int64],
    accel_noise: float,
    ang_accel_noise: float,
    gate_chi2: float,
) -> FusedPoses:
    """Filter the pooled detections forward, smooth backward, sample on ``grid_ns``.

    Parameters
    ----------
    meas : Measurement
        At least one detection, sorted by time.
    grid_ns : array, shape (m,), int64 ns
        Output times, sorted, within the span of the detections.
    accel_noise, ang_accel_noise : float
        Process noise spectral densities, m²/s³ and rad²/s³.
    gate_chi2 : float
        Squared Mahalanobis gate of a detection (6 dof).
    """
    n = len(meas.t_ns)
    # Events: grid points (-1) and measurements (index), in time order; a
    # measurement at a grid time is applied before that grid point is read.
    ev_t = np.concatenate([meas.t_ns, grid_ns])
    ev_m = np.concatenate([np.arange(n), np.full(len(grid_ns), -1)])
    order = np.lexsort((ev_m < 0, ev_t))
    ev_t, ev_m = ev_t[order], ev_m[order]
    n_ev = len(ev_t)

    kf = KalmanFilter(dim_x=12, dim_z=6)
    kf.H = np.zeros((6, 12))
    kf.H[0:3, 0:3] = np.eye(3)
    kf.H[3:6, 6:9] = np.eye(3)
    kf.P = np.diag(
        np.r_[np.diag(meas.cov[0])[:3], [0.5**2] * 3, np.diag(meas.cov[0])[3:], [2.0**2] * 3]
    )
    nominal = np.zeros(12)
    nominal[0:3] = meas.p_world[0]
    R = meas.R_world_flange[0].copy()

    xs_f = np.zeros((n_ev, 12))  # filtered nominal (p, v, -, ω)
    Rs_f = np.zeros((n_ev, 3, 3))
    Ps_f = np.zeros((n_ev, 12, 12))
    xs_p = np.zeros((n_ev, 12))  # predicted nominal at each event
    Rs_p = np.zeros((n_ev, 3, 3))
    Ps_p = np.zeros((n_ev, 12, 12))
    Fs = np.zeros((n_ev, 12, 12))
    accepted = np.zeros(n, dtype=bool)
    t_prev = ev_t[0]
    run = 0  # detections rejected in a row
    for k in range(n_ev):
        dt = (ev_t[k] - t_prev) * 1e-9
        t_prev = ev_t[k]
        F, Q = _transition(dt, nominal[9:12], accel_noise, ang_accel_noise)
        kf.x = np.zeros(12)
        kf.predict(F=F, Q=Q)
        nominal[0:3] += dt * nominal[3:6]
        R = _so3_exp(nominal[9:12] * dt) @ R
        Fs[k], xs_p[k], Rs_p[k], Ps_p[k] = F, nominal, R, kf.P
        j = ev_m[k]
        if j >= 0:
            y = np.r_[meas.p_world[j] - nominal[0:3], _so3_log(meas.R_world_flange[j] @ R.T)]
            S = kf.H @ kf.P @ kf.H.T + meas.cov[j]
            if k == 0 or run >= MAX_REJECTED_RUN or float(y @ np.linalg.solve(S, y)) <= gate_chi2:
                kf.update(y, R=meas.cov[j])
                nominal, R = _inject(nominal, R, kf.x)
                kf.x = np.zeros(12)
                accepted[j] = True
                run = 0
            else:
                run += 1
        xs_f[k], Rs_f[k], Ps_f[k] = nominal, R, kf.P

    # Rauch–Tung–Striebel, backward, on the error state.
    xs_s, Rs_s, Ps_s = xs_f.copy(), Rs_f.copy(), Ps_f.copy()
    for k in range(n_ev - 2, -1, -1):
        G = np.linalg.solve(Ps_p[k + 1], Fs[k + 1] @ Ps_f[k]).T
        d = np.r_[
            xs_s[k + 1, 0:6] - xs_p[k + 1, 0:6],
            _so3_log(Rs_s[k + 1] @ Rs_p[k + 1].T),
            xs_s[k + 1, 9:12] - xs_p[k + 1, 9:12],
        ]
        xs_s[k], Rs_s[k] = _inject(xs_f[k], Rs_f[k], G @ d)
        Ps_s[k] = Ps_f[k] + G @ (Ps_s[k + 1] - Ps_p[k + 1]) @ G.T

    g = ev_m < 0
    Pg = Ps_s[g]
    return FusedPoses(
        t_ns=ev_t[g],
        p_world=xs_s[g, 0:3],
        v_world=xs_s[g, 3:6],
        R_world_flange=Rs_s[g],
        omega_world=xs_s[g, 9:12],
        pos_std_m=np.sqrt(np.clip(np.trace(Pg[:, 0:3, 0:3], axis1=1, axis2=2), 0.0, None)),
        rot_std_rad=np.sqrt(np.clip(np.trace(Pg[:, 6:9, 6:9], axis1=1, axis2=2), 0.0, None)),
        accepted=accepted,
    )
