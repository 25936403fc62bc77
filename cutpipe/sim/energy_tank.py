"""The energy tank of Wu & Billard (eqs. (18)–(21), (27)–(29)), after Kronander & Billard.

The desired motion ``f = f_c + f_r + f_n`` (conservative, non-conservative,
modulation); here ``f_c = 0`` (SEDS is not a gradient field: all of the DS
goes through the tank) and the damping eigenvalue along the motion is split
``λ1 = λ1C + λ1V(t)``. Per step, with ``D = Q Λ Qᵀ`` and its constant part
``D_C = Q diag(λ1C, λ2, λ3) Qᵀ`` (the driving gain per direction; the paper
writes the scalar λ1C, which is this along ``e1``)::

    z_d = ẋᵀ D ẋ,  z_r = ẋᵀ D_C f_r,  z_n = ẋᵀ D_C f_n,
    f_β = f_c + β'_r f_r + β'_n f_n,                               (19)
    ω = λ1V f_β / x_t  if s_m − θ_s < s < s_m, else 0              (20)
    ṡ = α(s) z_d − β_r z_r − β_n z_n − x_t ẋ_t,  ẋ_t = ωᵀ ẋ       (18)
    F_c = −D ẋ + D_C f_β + ω x_t                                  (21)

α, β, β' as (27)–(29). So ``ẋᵀF_c + ṡ = −(1 − α) z_d − (β − β') z ≤ 0``: the
energy the controller puts into the robot never exceeds what the tank held.
In discrete time the tank is integrated with the same ``ẋ`` the power is
measured with, and an extraction that would take ``s`` below 0 in this step
(or beyond ``s_m`` an insertion) counts as the tank being empty (full): the
β of that term is 0, as (28) prescribes at the boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, dot, vec3

__all__ = ["EnergyTank", "TankStep", "alpha"]

Array = NDArray[np.float64]


def alpha(s: float, s_max: float, theta: float) -> float:
    """α(s) of eq. (27): 1 below ``s_m − θ_s``, a cosine ramp to 0 at ``s_m``."""
    lo = s_max - theta
    if s < lo:
        return 1.0
    if s > s_max:
        return 0.0
    return 0.5 * (1.0 + math.cos(math.pi * (s - lo) / theta))


@dataclass(frozen=True)
class TankStep:
    """One step of the tank: the control force (3,) N and the powers, W."""

    force: Array
    s: float
    power_in: float  # ẋᵀ F_c
    z_d: float


class EnergyTank:
    """The tank state ``s`` (J) and ``x_t``; :meth:`step` gives ``F_c`` of eq. (21).

    Parameters
    ----------
    s_max, theta, s0 : float, J
        ``s_m``, ``θ_s`` and ``s(0)``.
    enabled : bool
        False: no bookkeeping, ``F_c = −D ẋ + D_C f + λ1V f`` (the law without the
        tank, which is not passive: the check of the energy it injects can fail).
    """

    def __init__(self, s_max: float, theta: float, s0: float, enabled: bool = True) -> None:
        self.s_max, self.theta, self.s = s_max, theta, s0
        self.s0 = s0
        self.x_t = 1.0
        self.enabled = enabled

    def step(
        self,
        xdot: Array,
        D: Array,
        D_c: Array,
        f_r: Array,
        f_n: Array,
        lambda_1v: float,
        e1: Array,
        dt: float,
    ) -> TankStep:
        """Advance by ``dt``; return ``F_c`` (3,) N in W.

        Parameters
        ----------
        xdot : (3,) m/s; D, D_c : (3, 3) N·s/m; f_r, f_n : (3,) m/s; lambda_1v : N·s/m;
        e1 : (3,) the unit direction of λ1 (the desired motion).
        """
        v = vec3(xdot)
        F, s, power, z_d = self.advance(
            v, vec3(D @ xdot), vec3(D_c @ f_r), vec3(D_c @ f_n), vec3(f_r), vec3(f_n),
            lambda_1v, vec3(e1), dt,
        )  # fmt: skip
        return TankStep(np.array(F), s, power, z_d)

    def advance(
        self,
        xdot: Vec3,
        D_xdot: Vec3,
        Dc_fr: Vec3,
        Dc_fn: Vec3,
        f_r: Vec3,
        f_n: Vec3,
        lambda_1v: float,
        e1: Vec3,
        dt: float,
    ) -> tuple[Vec3, float, float, float]:
        """:meth:`step` on tuples, given the products ``D ẋ``, ``D_C f_r`` and ``D_C f_n``
        (the law is linear in them): ``F_c``, ``s``, ``ẋᵀF_c`` and ``z_d``."""
        z_d = dot(xdot, D_xdot)
        if not self.enabled:
            fe = lambda_1v * (dot(f_r, e1) + dot(f_n, e1))
            F = (
                -D_xdot[0] + (Dc_fr[0] + Dc_fn[0]) + fe * e1[0],
                -D_xdot[1] + (Dc_fr[1] + Dc_fn[1]) + fe * e1[1],
                -D_xdot[2] + (Dc_fr[2] + Dc_fn[2]) + fe * e1[2],
            )
            return F, self.s, dot(xdot, F), z_d
        s, sm = self.s, self.s_max
        z_r = dot(xdot, Dc_fr)
        z_n = dot(xdot, Dc_fn)
        a = alpha(s, sm, self.theta)
        b_r = self._beta(s, z_r, dt)
        b_n = self._beta(s - dt * b_r * z_r, z_n, dt)
        bp_r = 1.0 if z_r < 0 else b_r
        bp_n = 1.0 if z_n < 0 else b_n
        # λ1V acts along e1: drive = λ1V (f_β·e1) e1, f_β = β'_r f_r + β'_n f_n
        g = lambda_1v * (bp_r * dot(f_r, e1) + bp_n * dot(f_n, e1))
        s_after = s + dt * (a * z_d - b_r * z_r - b_n * z_n)
        w = 0.0  # ω = w e1
        e1_v = dot(e1, xdot)
        if sm - self.theta < s < sm and s_after - dt * g * e1_v >= 0.0:
            w = g / self.x_t
        x_t_dot = w * e1_v
        wx = w * self.x_t
        F = (
            -D_xdot[0] + (bp_r * Dc_fr[0] + bp_n * Dc_fn[0]) + wx * e1[0],
            -D_xdot[1] + (bp_r * Dc_fr[1] + bp_n * Dc_fn[1]) + wx * e1[1],
            -D_xdot[2] + (bp_r * Dc_fr[2] + bp_n * Dc_fn[2]) + wx * e1[2],
        )
        self.s = s_after - dt * self.x_t * x_t_dot
        self.x_t = max(self.x_t + dt * x_t_dot, 1e-6)
        return F, self.s, dot(xdot, F), z_d

    def _beta(self, s: float, z: float, dt: float) -> float:
        """β of eq. (28), with the step's own change: 0 if it would empty (overfill) the tank."""
        if z > 0 and s - dt * z < 0:
            return 0.0
        if z < 0 and s - dt * z > self.s_max:
            return 0.0
        return 1.0
