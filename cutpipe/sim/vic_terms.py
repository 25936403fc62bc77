"""The variable-impedance controller's per-step readings of its models, and its stall and hold.

A base class of :class:`cutpipe.sim.vic_controller.VicController` (which
sets the attributes it reads): the GPR's damping at ``F_d`` and ``F_r``, the
desired force ``F_d = f_gmrF`` in the cut's vertical plane at its point, VA's
speed ``v_d = f_gmrV(F_r)``, the phase's end at a stalled knife and the
along-cut drive at a held one. Each is called as often as
:meth:`~cutpipe.sim.vic_controller.VicController.plan` calls it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, Vec3Like, add, dot, norm, scale, sub, vec3
from cutpipe.sim.vic_models import GmrField, GprField
from cutpipe.vic.coupled import CoupledDS

__all__ = ["END_M", "HOLD_S", "STALL_M_S", "STALL_S", "STUCK_S", "ControllerTerms"]

Array = NDArray[np.float64]

#: Below this speed for STALL_S the knife has stalled (m/s, s); a stalled cut ends within END_M.
STALL_M_S, STALL_S, END_M, STUCK_S = 0.005, 0.3, 0.01, 2.0
#: Time constant of the held knife's drive (s): it ramps up over HOLD_S while the knife does
#: not advance along the cut, and down as fast once it does.
HOLD_S = 0.3


class ControllerTerms:
    """The controller's per-step terms, for :class:`cutpipe.sim.vic_controller.VicController`."""

    vic: dict[str, Array]
    ds: CoupledDS
    contacted: bool
    stall_s: float
    hold: float
    _gpr: GprField
    _force: GmrField
    _gmrs: dict[str, GmrField]
    _plane_v: tuple[Vec3, Vec3]
    _start: Vec3
    _end: Vec3
    _v_max: float
    _at_f_r: tuple[Vec3, Vec3] | None
    _speed_at: tuple[Vec3, float] | None

    def _dampings(self, forces: Array) -> Array:
        """The GPR mean (m, 3) at forces (m, 3) (as :func:`cutpipe.vic.gpr.gpr_mean`, its
        training solve done once)."""
        return self._gpr(forces)

    def _damping_pair(self, F_d: Vec3, f_r: Vec3) -> tuple[Vec3, Vec3]:
        """The GPR mean at ``F_d`` and at ``F_r`` (one evaluation; ``F_r``'s kept while it
        stands still, as off contact at 0)."""
        last = self._at_f_r
        if last is not None and last[0] == f_r:
            d = self._gpr.rows([F_d]).tolist()[0]
            return (d[0], d[1], d[2]), last[1]
        d_pos, d_1 = self._gpr.rows([F_d, f_r]).tolist()
        self._at_f_r = (f_r, (d_1[0], d_1[1], d_1[2]))
        return (d_pos[0], d_pos[1], d_pos[2]), self._at_f_r[1]

    def _to_cut_end(self, x: Vec3) -> float:
        """Distance of ``x`` to DS1's (shifted) attractor, m, not counting a depth below it.

        The modulation presses the knife along −e2 by design (eq. (12)): once the tissue is
        cut through it rests on the board, below DS1's attractor, and DS1 has arrived where
        it stalls within END_M of the attractor along the cut.
        """
        d = sub(sub(x, self._end), vec3(self.ds.e_target))
        if d[2] < 0.0:
            d = (d[0], d[1], 0.0)
        return norm(d)

    def _force_point(self, x: Vec3Like) -> Vec3:
        """Where ``F_d = f_gmrF`` is read: ``x`` (3,) m, raised to no lower than the straight
        cut from DS2's to DS1's attractor.

        The GMR's conditional mean is linear in its input off the demos: below their path it
        grew with the depth (9 N at 16 mm on a synthetic skill), the modulation pressed the
        knife into the board after the tissue was through and the board's friction held it.
        Below the path the demos' force is that on the path.
        """
        x0, x1, x2 = vec3(x)
        a, d = self._start, sub(self._end, self._start)
        h = d[0] * d[0] + d[1] * d[1]  # along the cut in the horizontal
        s = min(max(((x0 - a[0]) * d[0] + (x1 - a[1]) * d[1]) / h, 0.0), 1.0)
        return (x0, x1, max(x2, a[2] + s * d[2]))

    def _desired_force(self, x: Vec3Like) -> Array:
        """``F_d = f_gmrF`` (3,) N, eq. (7), at :meth:`_force_point` of ``x`` (3,) m, as a
        function of its place in the cut's vertical plane (the GMR's input across the cut
        marginalised).

        The paper's demos all start "from the same location"; the generator's cut the block
        at places up to 20 mm apart across it, each a line some 0.3 mm wide in the GMR, and
        the skill's DS runs at their mean, between them, where the GMR in W gave the free
        air's 0 N (seed 11, 3 demos: 0.0 N all along the cut, the demos 9–11.5 N) and the
        modulation nothing to press with. The force of a straight cut does not depend on where
        across the block its plane lies.
        """
        return np.array(self._desired_force_v(x))

    def _desired_force_v(self, x: Vec3Like) -> Vec3:
        """:meth:`_desired_force` as a tuple (the plan's path: the plane's rows in floats)."""
        q0, q1, q2 = self._force_point(x)
        (a0, a1, a2), (b0, b1, b2) = self._plane_v
        F = self._force.at((a0 * q0 + a1 * q1 + a2 * q2, b0 * q0 + b1 * q1 + b2 * q2))
        return (F[0], F[1], F[2])

    def _gmr_field(self, name: str, n_in: int) -> GmrField:
        g = self._gmrs.get(name)
        if g is None:
            v = self.vic
            g = GmrField(v[f"{name}_priors"], v[f"{name}_means"], v[f"{name}_covariances"], n_in)
            self._gmrs[name] = g
        return g

    def _speed(self, f_r: Vec3) -> float:
        """VA's ``v_d = f_gmrV(F_r)`` clipped to [0, v_max] (kept while ``F_r`` stands still)."""
        last = self._speed_at
        if last is None or last[0] != f_r:
            v_d = self._gmr_field("speed_gmr", 3).at(f_r)[0]
            last = self._speed_at = (f_r, min(max(v_d, 0.0), self._v_max))
        return last[1]

    def _stall(self, x: Vec3, xdot: Vec3, dt: float) -> None:
        """Where the knife stalls in contact, the phase ends (see the module)."""
        ds = self.ds
        self.stall_s = self.stall_s + dt if norm(xdot) < STALL_M_S else 0.0
        if self.stall_s < STALL_S:
            return
        if ds.mode == "approach" and self.contacted:
            ds.mode, ds.xi_m = "cut", np.array(x)
            self.stall_s = 0.0
        elif ds.mode == "cut" and self._to_cut_end(x) < END_M:
            ds.mode = "leave"
            self.stall_s = 0.0
        elif ds.mode == "return" and norm(sub(x, vec3(ds.xi_m))) < 3 * ds.params.phi_m:
            ds.return_errors.append(norm(sub(x, vec3(ds.xi_m))))
            ds.mode = "cut"
            self.stall_s = 0.0

    def _held_drive(self, f: Vec3, f_n: Vec3, e1: Vec3, xdot: Vec3, dt: float) -> Vec3:
        """The along-cut command added at a held knife (3,) m/s: the rest of the paper's budget.

        The paper bounds the controller's velocity (0.2 m/s) and damping (160 N·s/m) so that
        its force ``λ(ẋ_d − ẋ)`` stays within 160 × 0.2 ≈ 30 N. At a knife that does not
        advance (``ẋ·e1 < STALL_M_S``) the drive along the cut is ``λ1 ẋ_d·e1``: with λ1 at
        its cap and ``‖ẋ_d‖`` some 40 mm/s, about 7 N, short of fracture and friction under
        the modulation's push, and more damping cannot add to it. The along-cut command is
        then raised towards what the speed limit leaves beside the rest of ``ẋ_d``
        (``√(v_max² − ‖ẋ_d⊥‖²)``), by a share ``hold`` that ramps over HOLD_S while held and
        back once the knife moves: the drive stays within ``λ1 v_max`` ≤ the paper's 30 N and
        goes through the tank as ``ẋ_n`` does.
        """
        held = dot(xdot, e1) < STALL_M_S
        step = dt / HOLD_S
        self.hold = min(self.hold + step, 1.0) if held else max(self.hold - step, 0.0)
        if self.hold <= 0.0:
            return (0.0, 0.0, 0.0)
        v = add(f, f_n)
        along = dot(v, e1)
        perp = sub(v, scale(e1, along))
        v_max = self._v_max
        room = math.sqrt(max(v_max * v_max - dot(perp, perp), 0.0))
        return scale(e1, self.hold * max(room - along, 0.0))
