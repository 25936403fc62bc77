"""Material presets and the press-push-slice gains of ``[simulate]`` (light: no pinocchio)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MATERIALS", "PressPushSlice"]

#: Knife-tissue friction presets (Mu, Xue & Jia measured onion and potato).
MATERIALS = {"foam": 0.5, "onion": 0.477, "potato": 0.7}


@dataclass(frozen=True)
class PressPushSlice:
    """Gains of the press / push / slice controller (:mod:`cutpipe.sim.pps`), ``[simulate.pps]``.

    Attributes
    ----------
    force_n : float
        f_d: the normal force held in the push and slice phases, N.
    press_speed_m_s, slice_speed_m_s : float
        The press's descent and the slice's constant speed along the board, m/s.
    force_damping_n_s_m : float
        The force loop's damping D_f: speed = (f_d − f) / D_f, N·s/m.
    contact_n : float
        Force that ends the press (the edge on the object), N.
    board_n : float
        Board force that ends the push (the edge on the board), N.
    """

    force_n: float = 15.0
    press_speed_m_s: float = 0.02
    slice_speed_m_s: float = 0.02
    force_damping_n_s_m: float = 1000.0
    contact_n: float = 0.5
    board_n: float = 2.0
