"""The skill's DMP: logistic phase, phase-weighted position and quaternion systems.

The equations: docs/method.md §5.

Phase (closed form of ``τ ṡ = α_s s (1 − s)``, ``α_s = 2 ln(0.01 / 0.99)``)::

    s(t) = 1 / (1 + exp(−(ln 99 + α_s t / τ)))      s(0) = 0.99, s(τ) = 0.01

Position, with ``v = τ ẋ`` and ``f(s) = wᵀ g(s)`` per axis::

    τ ẋ = v
    τ v̇ = K [ s (f(s) − (x − x₀)) + (1 − s)(x_g − x) ] − D v

Orientation the same with ``e₀ = log_q(q ⊗ conj(q₀))`` for ``x − x₀``,
``e_g = log_q(q_g ⊗ conj(q))`` for ``x_g − x``, the state ``η = τ ω`` and
``τ q̇ = ½ (0, η) ⊗ q``. Basis: ``g_n(s) = φ_n(s) / Σ_m φ_m(s)``,
``φ_n(s) = exp(−h_n (s − c_n)²)``, centres at the phases of equally spaced
times, ``h_n = β / (c_{n+1} − c_n)²`` (β = ``width_factor``, 4: a basis
function falls to 1/e half-way to its neighbour).

Integration (both here and in :mod:`cutpipe.skill_runtime`), on a grid of
step ``Δt`` with ``Δu = Δt / τ``, semi-implicit Euler::

    a_i     = K [ s_i (f(s_i) − (x_i − x₀)) + (1 − s_i)(x_g − x_i) ] − D v_i
    v_{i+1} = v_i + Δu a_i,   x_{i+1} = x_i + Δu v_{i+1}
    η_{i+1} = η_i + Δu a_i,   q_{i+1} = exp_q(η_{i+1} Δu) ⊗ q_i     (= exp_q(ω Δt / τ) ⊗ q)

Forcing targets (derivation). Solve the step for the forcing term: with the
reference's backward differences (docs/method.md §4) ``ẋ_i = (x_i − x_{i−1}) / Δt``
and ``ẍ_{i+1} = (ẋ_{i+1} − ẋ_i) / Δt`` we have ``v_i = τ ẋ_i`` and
``a_i = (v_{i+1} − v_i) / Δu = τ² ẍ_{i+1}``, so::

    s_i f(s_i) = y_i = (τ² ẍ_{i+1} + D τ ẋ_i) / K + s_i (x_i − x₀) − (1 − s_i)(x_g − x_i)

(orientation: ``ω`` for ``ẋ``, ``e₀`` and ``e_g`` for the differences). Every
sign follows from moving the spring terms to the target's side; the paper's
printed target has them garbled. Using ``ẍ_{i+1}`` (not ``ẍ_i``) makes the
inversion exact for the discrete rollout: with a perfect ``f`` the rollout on
the learning grid reproduces the reference to rounding. ``w`` is fitted by
locally weighted regression, ``w_n = Σ_i φ_n(s_i) s_i y_i / Σ_i φ_n(s_i) s_i²``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import quat_conj, quat_from_rotvec, quat_mul, rotvec_from_quat
from cutpipe.learn.errors import FitError

__all__ = ["ALPHA_S", "PhaseDMP", "phase"]

Array = NDArray[np.float64]

#: ``α_s = 2 ln(0.01 / 0.99)``: s goes from 0.99 to 0.01 over one τ.
ALPHA_S = 2.0 * np.log(0.01 / 0.99)


def phase(t: Array, tau: float) -> Array:
    """``s(t)``, the solution of ``τ ṡ = α_s s (1 − s)`` with ``s(0) = 0.99``; t in s."""
    out: Array = 1.0 / (1.0 + np.exp(-(np.log(99.0) + ALPHA_S * np.asarray(t) / tau)))
    return out


def basis(s: Array, centers: Array, widths: Array) -> Array:
    """Normalised basis ``g_n(s)``, shape (n, n_basis)."""
    phi = np.exp(-widths[None] * (np.asarray(s)[:, None] - centers[None]) ** 2)
    out: Array = phi / phi.sum(axis=1, keepdims=True)
    return out


class PhaseDMP:
    """Quaternion DMP with the phase-weighted transformation systems of docs/method.md §5.

    Parameters
    ----------
    n_basis : int
        Basis functions per dimension.
    stiffness, damping : float
        ``K`` and ``D`` of both systems (phase-time units, 1 and 1).
    width_factor : float
        β of the basis widths.

    Attributes
    ----------
    tau_ : float, s
    dt_ : float, s
        Step of the learning grid (the default rollout step).
    x0_, x_goal_ : array, shape (3,), m
    q0_, q_goal_ : array, shape (4,)
    centers_, widths_ : array, shape (n_basis,)
    weights_pos_, weights_rot_ : array, shape (n_basis, 3)
        Position (m) and orientation (rad) forcing weights.
    """

    def __init__(
        self,
        n_basis: int = 200,
        stiffness: float = 400.0,
        damping: float = 40.0,
        width_factor: float = 4.0,
    ) -> None:
        self.n_basis = n_basis
        self.stiffness = stiffness
        self.damping = damping
        self.width_factor = width_factor

    def fit(self, t: Array, x_world: Array, quat_wxyz: Array) -> PhaseDMP:
        """Learn from a reference on a uniform grid.

        Parameters
        ----------
        t : array, shape (n,), s, uniform step
        x_world : array, shape (n, 3), m
        quat_wxyz : array, shape (n, 4), sign continuous
        """
        t = np.asarray(t, dtype=np.float64)
        dt = np.diff(t)
        if len(t) < 3 or np.any(dt <= 0) or np.ptp(dt) > 1e-9 * max(1.0, float(t[-1])):
            raise FitError("DMP reference: need >= 3 samples on a uniform, increasing time grid")
        self.tau_ = float(t[-1] - t[0])
        self.dt_ = float(self.tau_ / (len(t) - 1))
        self.x0_, self.x_goal_ = x_world[0].copy(), x_world[-1].copy()
        self.q0_, self.q_goal_ = quat_wxyz[0].copy(), quat_wxyz[-1].copy()
        u = np.linspace(0.0, 1.0, self.n_basis)
        self.centers_ = phase(u, 1.0)
        gaps = np.abs(np.diff(self.centers_))
        self.widths_ = self.width_factor / np.append(gaps, gaps[-1]) ** 2
        s = phase(t - t[0], self.tau_)
        du = self.dt_ / self.tau_
        v = np.zeros_like(x_world)
        v[1:] = np.diff(x_world, axis=0) / du
        eta = np.zeros((len(t), 3))
        eta[1:] = rotvec_from_quat(quat_mul(quat_wxyz[1:], quat_conj(quat_wxyz[:-1]))) / du
        e0 = rotvec_from_quat(quat_mul(quat_wxyz, quat_conj(self.q0_)))
        eg = rotvec_from_quat(quat_mul(self.q_goal_, quat_conj(quat_wxyz)))
        y_pos = self._targets(v, s, du, x_world - self.x0_, self.x_goal_ - x_world)
        y_rot = self._targets(eta, s, du, e0, eg)
        phi = np.exp(-self.widths_[None] * (s[:, None] - self.centers_[None]) ** 2)
        den = phi.T @ (s**2)
        self.weights_pos_ = (phi * s[:, None]).T @ y_pos / den[:, None]
        self.weights_rot_ = (phi * s[:, None]).T @ y_rot / den[:, None]
        return self

    def _targets(self, v: Array, s: Array, du: float, e0: Array, eg: Array) -> Array:
        acc = np.zeros_like(v)
        acc[:-1] = np.diff(v, axis=0) / du
        out: Array = (acc + self.damping * v) / self.stiffness + s[:, None] * e0
        out -= (1.0 - s)[:, None] * eg
        return out

    def forcing(self, s: Array) -> tuple[Array, Array]:
        """``f(s)`` of position (m) and orientation (rad), each shape (n, 3)."""
        g = basis(s, self.centers_, self.widths_)
        return g @ self.weights_pos_, g @ self.weights_rot_

    def rollout(
        self,
        tau: float | None = None,
        x_goal: Array | None = None,
        q_goal: Array | None = None,
        n_steps: int | None = None,
    ) -> tuple[Array, Array, Array, Array]:
        """Integrate from ``(x₀, q₀)`` at rest over ``[0, τ]``.

        Parameters
        ----------
        tau : float, s; default the learned τ
        x_goal : array, shape (3,), m; default the learned goal
        q_goal : array, shape (4,); default the learned goal
        n_steps : int; default the learning grid's (so a new τ only rescales time)

        Returns
        -------
        t (n,) s, x_world (n, 3) m, quat_wxyz (n, 4), s (n,)
        """
        tau = self.tau_ if tau is None else float(tau)
        xg = self.x_goal_ if x_goal is None else np.asarray(x_goal, dtype=np.float64)
        qg = self.q_goal_ if q_goal is None else np.asarray(q_goal, dtype=np.float64)
        n = round(self.tau_ / self.dt_) + 1 if n_steps is None else int(n_steps)
        t = np.linspace(0.0, tau, n)
        s = phase(t, tau)
        fp, fr = self.forcing(s)
        du = 1.0 / (n - 1)
        k, d = self.stiffness, self.damping
        x = np.empty((n, 3))
        q = np.empty((n, 4))
        x[0], q[0] = self.x0_, self.q0_
        v = np.zeros(3)
        eta = np.zeros(3)
        for i in range(n - 1):
            e0 = rotvec_from_quat(quat_mul(q[i], quat_conj(self.q0_)))
            eg = rotvec_from_quat(quat_mul(qg, quat_conj(q[i])))
            ap = k * (s[i] * (fp[i] - (x[i] - self.x0_)) + (1 - s[i]) * (xg - x[i])) - d * v
            ar = k * (s[i] * (fr[i] - e0) + (1 - s[i]) * eg) - d * eta
            v = v + du * ap
            eta = eta + du * ar
            x[i + 1] = x[i] + du * v
            q[i + 1] = quat_mul(quat_from_rotvec(eta * du), q[i])
            q[i + 1] /= np.linalg.norm(q[i + 1])
        return t, x, q, s
