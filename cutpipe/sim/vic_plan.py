"""The variable-impedance controller's plan and its per-step arithmetic on tuples.

:class:`Plan` is what :meth:`cutpipe.sim.vic_controller.VicController.plan` gives
the tank at the controller's rate and
:meth:`~cutpipe.sim.vic_controller.VicController.apply` reads at every torque
step; the functions are the per-step arithmetic on tuples of floats
(:mod:`cutpipe.core.vec3`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, add, norm, scale

__all__ = ["Frame", "Plan", "capped", "frame_times", "norm_times"]

Array = NDArray[np.float64]
Frame = tuple[Vec3, Vec3, Vec3]


def capped(f: Vec3, f_n: Vec3, v_max: float) -> tuple[Vec3, Vec3]:
    """``f`` and ``f_n`` scaled together so that ``‖f + f_n‖ ≤ v_max`` (directions kept)."""
    v = norm(add(f, f_n))
    if v <= v_max:
        return f, f_n
    return scale(f, v_max / v), scale(f_n, v_max / v)


def norm_times(d: Vec3, e: Vec3) -> float:
    """``‖d ∘ e‖``: the GPR's diagonal damping ``diag(d)`` applied to the direction ``e``."""
    return math.sqrt((d[0] * e[0]) ** 2 + (d[1] * e[1]) ** 2 + (d[2] * e[2]) ** 2)


def frame_times(frame: Frame, l1: float, l2: float, v: Vec3) -> Vec3:
    """``Q diag(l1, l2, l2) Qᵀ v`` for ``Q = [e1 e2 e3]``."""
    (e10, e11, e12), (e20, e21, e22), (e30, e31, e32) = frame
    v0, v1, v2 = v
    a1 = l1 * (e10 * v0 + e11 * v1 + e12 * v2)
    a2 = l2 * (e20 * v0 + e21 * v1 + e22 * v2)
    a3 = l2 * (e30 * v0 + e31 * v1 + e32 * v2)
    return (
        a1 * e10 + a2 * e20 + a3 * e30,
        a1 * e11 + a2 * e21 + a3 * e31,
        a1 * e12 + a2 * e22 + a3 * e32,
    )


@dataclass(frozen=True, eq=False)
class Plan:
    """What :meth:`~cutpipe.sim.vic_controller.VicController.plan` gives the tank: the motion
    ``f_v`` and modulation ``f_n_v`` (m/s) and the damping's frame ``e1, e2, e3`` as tuples,
    ``λ1``, ``λ2`` and ``λ1C``: ``D = Q diag(λ1, λ2, λ2) Qᵀ``, ``D_c`` with ``min(λ1C, λ1)``
    for ``λ1`` (``Q = [e1 e2 e3]``). As arrays: ``f``, ``f_n``, ``e1``, ``D``, ``D_c``."""

    f_v: Vec3
    f_n_v: Vec3
    frame: Frame
    lambda1: float
    lambda2: float
    lambda1c: float

    @property
    def f(self) -> Array:
        return np.array(self.f_v)

    @property
    def f_n(self) -> Array:
        return np.array(self.f_n_v)

    @property
    def e1(self) -> Array:
        return np.array(self.frame[0])

    @property
    def lambda_1v(self) -> float:
        """``λ1V = λ1 − λ1C``."""
        return self.lambda1 - self.lambda1c

    @property
    def D(self) -> Array:
        Q = np.array(self.frame).T
        out: Array = (Q * np.array([self.lambda1, self.lambda2, self.lambda2])) @ Q.T
        return out

    @property
    def D_c(self) -> Array:
        Q = np.array(self.frame).T
        out: Array = (Q * np.array([self.lambda1c, self.lambda2, self.lambda2])) @ Q.T
        return out
