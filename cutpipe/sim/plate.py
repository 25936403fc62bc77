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

import numpy as np
from numpy.typing import NDArray

__all__ = ["PlateContact"]

Array = NDArray[np.float64]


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
        self.slip = np.zeros(2)
        self.depth = 0.0
        self.e_friction = 0.0  # J dissipated by the slider
        self.e_damping = 0.0  # J dissipated by the damper

    def stored(self) -> float:
        """Elastic energy in the normal and the pre-slip springs, J."""
        return 0.5 * self.k * self.depth**2 + 0.5 * self.k_t * float(self.slip @ self.slip)

    def step(
        self, tip: Array, tip_prev: Array, dt: float
    ) -> tuple[float, Array, list[list[float]]]:
        """The tip moves from ``tip_prev`` to ``tip`` (W, m) in ``dt``.

        Returns
        -------
        fn : float
            The normal force, N.
        force : array, shape (3,)
            The plate's force on the tip in W (N), zero off the plate.
        springs : list of [k, c, point (3), direction (3)]
            Those engaged in their elastic range (normal; tangential while sticking).
        """
        depth = self.z - float(tip[2])
        fn = 0.0
        rate = float(tip_prev[2] - tip[2]) / dt
        if depth > 0.0:
            fn = max(0.0, self.k * depth + self.c * rate)
        if fn <= 0.0:  # lifted off: the pre-slip spring lets go (its energy is dissipated)
            self.e_friction += 0.5 * self.k_t * float(self.slip @ self.slip)
            self.slip = np.zeros(2)
            self.depth = 0.0
            return 0.0, np.zeros(3), []
        self.depth = depth
        self.e_damping += self.c * rate * rate * dt
        springs: list[list[float]] = [[self.k, self.c, *tip, 0.0, 0.0, 1.0]]
        trial = self.slip + (tip[:2] - tip_prev[:2])
        cap = self.mu * fn / self.k_t
        stretch = float(np.sqrt(trial @ trial))
        if stretch > cap:
            self.e_friction += self.mu * fn * (stretch - cap)
            trial = trial * (cap / stretch)
        elif self.mu > 0.0:
            springs.append([self.k_t, 0.0, *tip, 1.0, 0.0, 0.0])
            springs.append([self.k_t, 0.0, *tip, 0.0, 1.0, 0.0])
        self.slip = trial
        ft = -self.k_t * trial
        return fn, np.array([ft[0], ft[1], fn]), springs
