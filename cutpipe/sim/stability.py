"""The admittance update of one 50 Hz step against the contact, and its stability bounds.

The admittance (docs/method.md §6) in the task coordinates of the flange
(a twist x in E: linear velocity of the flange origin, angular velocity) is
``D ė = F − F_ff − K e`` with e the deviation X_m − X_r. Over a step Δt the
flange moves by ``x = Δt J θ̇_r + Δe``.

Explicit (the old scheme, ``[simulate] admittance_update = "explicit"``): the
force measured at the step's start, ``Δe = Δt D⁻¹ (F_k − F_ff − K e_k)``.
Along one contact spring of stiffness k and damping c on a point of the tool
(direction n, lever r, both in E) the force is ``F = −(k + c/Δt) a aᵀ x``,
``a = [n; r × n]``; the mobility of the point under D is ``m = aᵀ D⁻¹ a`` and
the recurrence ``x_{n+1} = x_n − m (Δt (k + K) x_n + c (x_n − x_{n−1}))`` is
stable (Jury) while

    ρ = Δt (k + K) m + 2 c m < 2,   i.e.   k < k_max = (2 − 2 c m − Δt K/D) / (Δt m)   (1)

(:func:`contact_rho` evaluates ρ against all springs at once; :func:`board_bound`
gives k_max at a pose). With D = 2√(K M_c) = 63 N·s/m (M_c = 2 kg, K = 500
N/m) and a point 0.1 m from the flange (rotation adds to the mobility),
k_max is a few thousand N/m: a plastic board (10⁵–10⁶ N/m) is far beyond it.

Implicit (the default, ``"implicit"``): backward Euler, the force at the end
of the step, ``(D/Δt + K) Δe = F_{k+1} − F_ff − K e_k``. The contact at the end
pose is the measured force at the start, continued along the springs it
engages (``F_{k+1} = F_k − S x``, ``S = Σ (k_i + c_i/Δt) a_i a_iᵀ``), except
the board's normal spring, which is unilateral: it is solved exactly at the end
pose (the board engaged if and only if the end pose penetrates it with a
non-negative force; one linear solve per case). Along one spring the
amplification is ``z = (1 + c m) / (1 + Δt (k + K) m + c m)`` ∈ (0, 1) for every
k, c ≥ 0: no stability bound on the board's stiffness, and no ringing (z > 0). The
update stands for an admittance that runs far faster than its 50 Hz commands
(a UR5e's servo loop is 500 Hz, an F/T sensor 1 kHz): the admittance–board
subsystem settles in D / (k m⁻¹) ≈ 0.1 ms, and backward Euler is the L-stable
limit of it over the command period. What is left finite is the solve's
conditioning: the board adds ``(k + c/Δt) m`` relative to 1 to the system's
diagonal, and float64 keeps 1e-6 relative accuracy of the step while

    (k + c/Δt) m Δt ≤ 1e-6 / ε = 4.5e9                                          (2)

(ε the float64 epsilon): :func:`board_bound` with ``implicit=True``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

__all__ = ["IMPLICIT_COND_LIMIT", "board_bound", "contact_rho", "implicit_step", "lever_rows"]

Array = NDArray[np.float64]

#: ``(k + c/Δt) m Δt`` beyond which the implicit step loses 1e-6 relative accuracy, eq. (2).
IMPLICIT_COND_LIMIT = 1e-6 / float(np.finfo(np.float64).eps)


def lever_rows(X: pin.SE3, points: Array, dirs: Array) -> Array:
    """``a_i = [n_i; r_i × n_i]`` in E (rows, shape (m, 6)) for points and directions in W."""
    R, p = X.rotation, X.translation
    n = np.atleast_2d(dirs) @ R
    r = (np.atleast_2d(points) - p) @ R
    out: Array = np.hstack([n, np.cross(r, n)])
    return out


def contact_rho(adm_K: Array, adm_D: Array, X: pin.SE3, springs: Array, dt: float) -> float:
    """The explicit update's stability index against the contact's springs (stable: < 2), eq. (1).

    For several springs, ``Δt λ_max(D^-½ K_env D^-½) + 2 λ_max(D^-½ C_env D^-½) + Δt
    max_i K_i / D_i``.

    Parameters
    ----------
    adm_K, adm_D : arrays, shape (6,)
        The admittance's stiffness and damping per axis of E.
    X : pin.SE3
        The flange pose in W.
    springs : array, shape (m, 8)
        k (N/m), c (N·s/m), point (W), unit direction (W).
    dt : float, s
    """
    a = lever_rows(X, springs[:, 2:5], springs[:, 5:8]) / np.sqrt(adm_D)
    gram = a @ a.T
    rho = dt * float(np.max(adm_K / adm_D))
    for col, scale in ((0, dt), (1, 2.0)):
        w = np.sqrt(springs[:, col])
        if w.any():
            rho += scale * float(np.linalg.eigvalsh(w[:, None] * gram * w[None, :])[-1])
    return rho


def board_bound(
    adm_K: Array, adm_D: Array, X: pin.SE3, point: Array, c: float, dt: float, implicit: bool
) -> float:
    """The largest board stiffness (N/m) at ``point`` (W, normal +z): eq. (1) or (2)."""
    a = lever_rows(X, point, np.array([0.0, 0.0, 1.0]))[0]
    m = float(a @ (a / adm_D))
    if implicit:
        return IMPLICIT_COND_LIMIT / (m * dt) - c / dt
    k_adm = float(np.max(adm_K / adm_D)) * dt  # the admittance's own part of ρ
    return max(0.0, (2.0 - 2.0 * c * m - k_adm) / (dt * m))


def implicit_step(
    adm_K: Array,
    adm_D: Array,
    rhs_free: Array,
    S: Array,
    board: tuple[Array, float, float, float] | None,
    dt: float,
) -> tuple[Array, bool]:
    """The step's task displacement x (E twist times Δt) of the implicit update.

    Solves ``(D/Δt + K + S) x = rhs_free [+ f_b(x) a]`` with the board's normal
    force ``f_b(x) = k p0 − (k + c/Δt) aᵀ x`` engaged if and only if the end
    pose penetrates (``p0 − aᵀ x > 0``) with ``f_b ≥ 0``.

    Parameters
    ----------
    adm_K, adm_D : arrays, shape (6,)
    rhs_free : array, shape (6,)
        ``(D/Δt + K) Δt J θ̇_r + F_k − F_board,k − F_ff − K e_k``.
    S : array, shape (6, 6)
        The contact's linearised stiffness (without the board's normal spring).
    board : (a, k, c, p0) or None
        The board's lever row a (6,), stiffness, damping and the tip's
        penetration at the step's start (m, < 0 above the board).
    dt : float, s

    Returns
    -------
    x : array, shape (6,)
    engaged : bool
        Whether the board is in contact at the end pose.
    """
    A = np.diag(adm_D / dt + adm_K) + S
    x: Array = np.asarray(np.linalg.solve(A, rhs_free), dtype=np.float64)
    if board is None:
        return x, False
    a, k, c, p0 = board
    if p0 - float(a @ x) <= 0.0:
        return x, False
    kc = k + c / dt
    x1: Array = np.asarray(
        np.linalg.solve(A + kc * np.outer(a, a), rhs_free + k * p0 * a), dtype=np.float64
    )
    if k * p0 - kc * float(a @ x1) < 0.0:
        return x, False
    return x1, True
