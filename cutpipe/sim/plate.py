"""The rigid plate under the block: a spring-damper on the knife's tip, with smoothed friction.

Normal: the edge's tip (its lower end point) below the plate surface by δ
meets ``F_n = max(0, k δ + c δ̇)`` up (world z).

Friction: a tangential (horizontal) pre-slip spring of stiffness ``k_t`` in
series with a Coulomb slider of strength ``μ_p F_n``. The spring's stretch
``s`` (2-vector in W) accumulates the tip's horizontal displacement while
the tip is on the plate; the force is ``−k_t s``, and ``|s|`` is capped at
``μ_p F_n / k_t`` (the slider slips). Sliding steadily the force is ``μ_p
F_n`` against the motion, as Coulomb friction; reversing, it passes through
zero along the spring instead of jumping by ``2 μ_p F_n``. The sign-function
friction (``−μ_p F_n v̂``) is a discontinuity a 50 Hz velocity-level
admittance cannot hold: each step's friction moves the tip back by ``Δt m
μ_p F_n`` (m its mobility), more than the reference advances, so the
friction flips every step (chatter). The spring stays within the sampled
loop's stability budget when ``k_t`` is small enough (see
:func:`cutpipe.sim.controller.contact_rho`); the price is a pre-slip travel
of ``μ_p F_n / k_t`` before the tip slides. Lifting off (``F_n = 0``) resets
the spring.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["PlateContact"]

Array = NDArray[np.float64]
_Z3 = np.zeros(3)
_Z3.flags.writeable = False


class PlateContact:
    """The plate's force on the tip; holds the pre-slip stretch.

    Parameters
    ----------
    z_plate : float
        Plate surface height in W, m.
    k, c : float
        Normal stiffness (N/m) and damping (N·s/m).
    mu : float
        Friction coefficient of the tip on the plate.
    k_t : float
        Stiffness of the tangential pre-slip spring, N/m.
    """

    def __init__(self, z_plate: float, k: float, c: float, mu: float, k_t: float) -> None:
        self.z, self.k, self.c, self.mu, self.k_t = z_plate, k, c, mu, k_t
        self.slip = (0.0, 0.0)  # the pre-slip stretch (x, y), m
        self.depth = 0.0
        self.e_friction = 0.0  # J dissipated by the slider
        self.e_damping = 0.0  # J dissipated by the damper

    def stored(self) -> float:
        """Elastic energy in the normal and the pre-slip springs, J."""
        sx, sy = self.slip
        return 0.5 * self.k * self.depth**2 + 0.5 * self.k_t * (sx * sx + sy * sy)

    def step(
        self, tip: Sequence[float], tip_prev: Sequence[float], dt: float
    ) -> tuple[float, Array, list[list[float]]]:
        """The tip moves from ``tip_prev`` to ``tip`` (W, m) in ``dt``.

        Returns
        -------
        fn : float
            The normal force, N.
        force : array, shape (3,)
            The plate's force on the tip in W (N), zero off the plate (read only).
        springs : list of [k, c, point (3), direction (3)]
            Those engaged in their elastic range (normal; tangential while sticking).
        """
        x, y, z = float(tip[0]), float(tip[1]), float(tip[2])
        depth = self.z - z
        fn = 0.0
        rate = (float(tip_prev[2]) - z) / dt
        if depth > 0.0:
            fn = max(0.0, self.k * depth + self.c * rate)
        sx, sy = self.slip
        if fn <= 0.0:  # lifted off: the pre-slip spring lets go (its energy is dissipated)
            self.e_friction += 0.5 * self.k_t * (sx * sx + sy * sy)
            self.slip = (0.0, 0.0)
            self.depth = 0.0
            return 0.0, _Z3, []
        self.depth = depth
        self.e_damping += self.c * rate * rate * dt
        springs: list[list[float]] = [[self.k, self.c, x, y, z, 0.0, 0.0, 1.0]]
        tx, ty = sx + (x - float(tip_prev[0])), sy + (y - float(tip_prev[1]))
        cap = self.mu * fn / self.k_t
        stretch = math.sqrt(tx * tx + ty * ty)
        if stretch > cap:
            self.e_friction += self.mu * fn * (stretch - cap)
            tx, ty = tx * (cap / stretch), ty * (cap / stretch)
        elif self.mu > 0.0:
            springs.append([self.k_t, 0.0, x, y, z, 1.0, 0.0, 0.0])
            springs.append([self.k_t, 0.0, x, y, z, 0.0, 1.0, 0.0])
        self.slip = (tx, ty)
        return fn, np.array([-self.k_t * tx, -self.k_t * ty, fn]), springs
