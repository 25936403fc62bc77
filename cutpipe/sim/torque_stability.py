"""The torque loop's step, linearised: its spectral radius, the stability bound on its rate.

Frozen at a pose (``M``, ``J``), the loop of :mod:`cutpipe.sim.torque_loop` is
linear in the joint deviation ``δq`` and rate ``q̇``: explicit generalised
forces ``−K δq − C q̇`` with

    K = K_r J_ωᵀJ_ω + K_c,     C = J_vᵀ D J_v + C_c

(the rotational spring; the Cartesian damping ``D`` of the controller, which
its tank applies at the step's own velocity; the contact's springs
``K_c = Σ k_i a_iᵀa_i``, ``C_c = Σ c_i a_iᵀa_i``), the loop's own damping
``B`` implicit and a share θ of the contact linearly implicit::

    A = M + Δt B + θ (Δt C_c + Δt² K_c),   G = Δt A⁻¹
    q̇' = q̇ − G (K δq + (C + B + θ Δt K_c) q̇),   δq' = δq + Δt q̇'

The step is stable while the spectral radius of this (2n × 2n) map is ≤ 1
(1 itself: the free translations, which nothing but the DS holds, drift
neutrally; 1 + 1e-9 is the tolerance).
For one mass ``m`` on a spring ``k`` and damper ``d`` (all explicit) this is
the Jury condition ``Δt² k/m + 2 Δt d/m < 4`` (``tests/vic/test_torque_loop.py``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["spring_rows", "step_matrix", "spectral_radius"]

Array = NDArray[np.float64]


def spring_rows(springs: Array, p: Array, J: Array) -> Array:
    """Joint-space rows ``a_i`` (m, n) of springs (m, 8: k, c, point, direction; W), for a
    flange at ``p`` (W, m) with the W-aligned Jacobian ``J`` (6, n): the generalised force of
    a unit force along the spring's direction at its point."""
    pts, n = springs[:, 2:5], springs[:, 5:8]
    r = pts - p
    m = np.column_stack(
        [
            r[:, 1] * n[:, 2] - r[:, 2] * n[:, 1],
            r[:, 2] * n[:, 0] - r[:, 0] * n[:, 2],
            r[:, 0] * n[:, 1] - r[:, 1] * n[:, 0],
        ]
    )
    out: Array = np.hstack([n, m]) @ J
    return out


def step_matrix(
    M: Array,
    J: Array,
    dt: float,
    D: Array,
    k_rot: float,
    B: Array,
    rows: Array | None = None,
    k: Array | None = None,
    c: Array | None = None,
    theta: float = 1.0,
) -> Array:
    """The linearised step (2n, 2n) on ``(δq, q̇)`` (see the module).

    Parameters
    ----------
    M : (n, n) kg·m²; J : (6, n) W-aligned; dt : s; D : (3, 3) N·s/m (Cartesian damping);
    k_rot : N·m/rad; B : (n, n) the loop's implicit damping;
    rows : (m, n) :func:`spring_rows`; k, c : (m,) N/m, N·s/m; theta : the implicit share.
    """
    n = M.shape[0]
    J_v, J_w = J[:3], J[3:]
    K_c = np.zeros((n, n))
    C_c = np.zeros((n, n))
    if rows is not None and k is not None and len(rows):
        cc = np.zeros(len(rows)) if c is None else c
        K_c = rows.T @ (k[:, None] * rows)
        C_c = rows.T @ (cc[:, None] * rows)
    K = k_rot * J_w.T @ J_w + K_c
    C = J_v.T @ D @ J_v + C_c
    A = M + dt * B + theta * (dt * C_c + dt * dt * K_c)
    G = dt * np.linalg.inv(A)
    eye = np.eye(n)
    dq_q = -G @ K
    dq_dq = eye - G @ (C + B + theta * dt * K_c)
    top = np.hstack([eye + dt * dq_q, dt * dq_dq])
    bottom = np.hstack([dq_q, dq_dq])
    out: Array = np.vstack([top, bottom])
    return out


def spectral_radius(S: Array) -> float:
    """Largest eigenvalue modulus of a step matrix (< 1: stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(S))))
