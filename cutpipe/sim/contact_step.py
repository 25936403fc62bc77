"""What a contact step returns and the energies a run accumulates (:mod:`cutpipe.sim.contact`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["ContactStep", "Energy"]

Array = NDArray[np.float64]

_Z3 = np.zeros(3)
_Z3.flags.writeable = False


@dataclass(frozen=True, eq=False)
class ContactStep:
    """One step's contact.

    Attributes
    ----------
    wrench_flange : array, shape (6,)
        At the flange origin, in E (N, N·m): the simulated sensor.
    force_world : array, shape (3,), N in W
    plate_fn, tissue_fn : float
        The board's normal force and the tissue's normal load on the edge, N.
    length_m : float
        The edge's length in the tissue, m.
    new_area_m2 : float
        Crack area advanced in the step, m².
    springs : array, shape (m, 8)
        The springs engaged in their elastic range: k (N/m), c (N·s/m),
        point (3, W), unit direction (3, W).
    board_row : int
        The row of ``springs`` that is the board's normal spring, −1 off the board.
    f_fracture, f_friction, f_board : arrays, shape (3,), N in W
        The decomposition of ``force_world`` (the paper's Fig. 7).
    slice_ratio : float
        The Δs-weighted mean |ξ| over the advancing elements (0 if none).
    moment_world : array, shape (3,), N·m in W
        The wrench's moment at the flange origin in W (``R`` times its E part).
    """

    wrench_flange: Array
    force_world: Array
    plate_fn: float
    tissue_fn: float
    length_m: float
    new_area_m2: float
    springs: Array
    board_row: int = -1
    f_fracture: Array = field(default_factory=lambda: _Z3)
    f_friction: Array = field(default_factory=lambda: _Z3)
    f_board: Array = field(default_factory=lambda: _Z3)
    slice_ratio: float = 0.0
    moment_world: Array = field(default_factory=lambda: _Z3)


@dataclass
class Energy:
    """Energies (J) over a run: dissipated, and stored in the elastic parts at the last step."""

    fracture: float = 0.0
    friction: float = 0.0
    board_friction: float = 0.0
    board_damping: float = 0.0
    stored: float = 0.0
