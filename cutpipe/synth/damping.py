"""The generator's law of the demonstrator's arm damping (topic ``/human/arm_damping``).

``d_i = d0_i + g_i ‖F‖² / (‖F‖ + f0)`` N·s/m along x, y, z of W, with ``F`` the
tissue's force on the blade (N, W): the arm stiffens as the cut resists, smoothly
(zero slope at no contact), nearly linearly in large forces. Known in closed form,
so the force → damping GPR can be tested against it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["D0_N_S_M", "F0_N", "GAIN_S_M", "arm_damping"]

D0_N_S_M = np.array([30.0, 30.0, 40.0])
GAIN_S_M = np.array([4.0, 4.0, 8.0])
F0_N = 2.0


def arm_damping(force_world: NDArray[np.float64]) -> NDArray[np.float64]:
    """Damping semi-axes (n, 3) N·s/m for the force on the blade ``(n, 3)`` N in W."""
    f = np.linalg.norm(force_world, axis=-1, keepdims=True)
    out: NDArray[np.float64] = D0_N_S_M + GAIN_S_M * f**2 / (f + F0_N)
    return out
