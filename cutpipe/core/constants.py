"""Physical constants, in one place (docs/contract.md, Frames)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["G", "GRAVITY_WORLD"]

#: Standard gravity as the data contract fixes it, m/s².
G = 9.81

#: Gravity in the world frame W (robot base, z up), m/s², shape (3,). Read-only.
GRAVITY_WORLD: NDArray[np.float64] = np.array([0.0, 0.0, -G])
GRAVITY_WORLD.flags.writeable = False
