"""The coupled DS of Wu & Billard (their eqs. (4)–(6)): DS2 → DS1 ⇄ DS2 → DS3.

Three SEDS velocity fields (any callables ``x (n, 3) -> v (n, 3)`` with an
optional attractor) and a switch:

* ``approach`` (phase 1): DS2 towards the cut start ``ξ*``; within
  ``reach_m`` of it, the cut begins and the moving attractor ``ξ_m* = x``;
* ``cut`` (phase 2): DS1 towards the cut end. Every step the moving
  attractor follows the knife: forward along ``e1`` (the DS1 direction; it
  never runs back) and along ``e3`` at once, along ``e2`` (``e1`` turned 90°
  about the normal of the cutting plane, i.e. the depth direction) with the
  time constant ``follow_tau_s`` and with the rise DS1 itself commands (no
  disturbance);
  eq. (6): when ``(x − ξ_m*)ᵀ e2 ≥ φ`` a disturbance has pulled the knife
  off (up, out of the tissue: one-sided, since the DS modulation itself moves
  the knife along −e2, into the tissue), ``ξ_m*`` freezes and the DS switches to
* ``return``: DS2 with the attractor ``ξ_m*`` (eq. (5), ``b_2`` from the
  target); within ``return_tol_m`` of it the cut resumes (the distance then
  is the *return error*);
* ``leave`` (phase 3): DS3, once DS1 is within ``reach_m`` of its target.

``e_target`` (the VA strategy's correction ``x_contact − x_r*``, eq. (11)'s
context) shifts DS1's and DS3's attractors. The command is capped at
``v_max`` (0.2 m/s, the paper's limit) and, away from the attractor, floored
at ``v_min`` (this implementation's addition, see :class:`CoupledParams`).
The slow follow along ``e2`` is this
implementation's reading of eq. (6): with ``ξ_m*`` reset to the last
position every loop, a push at 1 kHz would never exceed ``φ`` in one step.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, add, cross3, dot, norm, norm3, scale, sub, vec3

__all__ = ["CoupledDS", "CoupledParams", "VelocityField"]

Array = NDArray[np.float64]
#: Cut steps kept to find the point of disturbance (4 s at 1 kHz).
TRAIL_STEPS = 4000
VelocityField = Callable[[Array, Array], Array]
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


@dataclass(frozen=True)
class CoupledParams:
    """Switch parameters of the coupled DS.

    Attributes
    ----------
    phi_m : float, m
        φ of eq. (6): the disturbance threshold along ``e2``.
    reach_m : float, m
        A DS "has arrived" within this distance of its attractor.
    return_tol_m : float, m
        The return to the point of disturbance ends within this distance.
    follow_tau_s : float, s
        Time constant of the moving attractor along ``e2``.
    v_max : float, m/s
        Cap of the commanded speed.
    v_min : float, m/s
        Floor of the commanded speed farther than ``2 reach_m`` from the active
        attractor: a SEDS fitted to demos that start a phase from rest is slow
        near that start, and the knife would stall there against the tissue.
    """

    phi_m: float = 0.005
    reach_m: float = 0.002
    return_tol_m: float = 0.001
    follow_tau_s: float = 0.5
    v_max: float = 0.2
    v_min: float = 0.02


@dataclass
class CoupledDS:
    """The switching DS; :meth:`step` gives the desired velocity at one control step.

    Attributes
    ----------
    ds1, ds2, ds3 : VelocityField
        ``f(x (n, 3), attractor (3,)) -> v (n, 3)``.
    cut_start, cut_end, leave_end : array, shape (3,), m, W
        Attractors of DS2 (approach), DS1 and DS3.
    cut_dir : array, shape (3,)
        Unit horizontal cut direction (for the cutting plane's normal).
    """

    ds1: VelocityField
    ds2: VelocityField
    ds3: VelocityField
    cut_start: Array
    cut_end: Array
    leave_end: Array
    cut_dir: Array
    params: CoupledParams = field(default_factory=CoupledParams)
    mode: str = "approach"
    e_target: Array = field(default_factory=lambda: np.zeros(3))
    xi_m: Array = field(default_factory=lambda: np.zeros(3))
    disturbances: list[Array] = field(default_factory=list)
    return_errors: list[float] = field(default_factory=list)
    done: bool = False
    #: The approach does not end at DS2's target before this is cleared (the VA strategy
    #: moves on along the surface normal until it touches the tissue, eq. (10)).
    await_contact: bool = False
    trail: deque[tuple[Vec3, float]] = field(
        default_factory=lambda: deque(maxlen=TRAIL_STEPS), repr=False
    )
    #: DS1's last command in the cut (m/s, else 0): a rise it commands is not a disturbance.
    command: Array = field(default_factory=lambda: np.zeros(3))

    @cached_property
    def cut_frame(self) -> tuple[Array, Array, Array]:
        """``e1, e2, e3`` of the switch (6): along the cut, up (out of the tissue), sideways.

        The frame of the cut itself, not of DS1 at the knife: at a knife pushed off the
        cut DS1 points back to it, and its ``e1`` would carry the moving attractor up and
        its ``e2`` would no longer be the depth direction.
        """
        u = np.array([self.cut_dir[0], self.cut_dir[1], 0.0])
        e1 = u / (float(norm3(u)) or 1.0)
        e2 = np.array([0.0, 0.0, 1.0])
        return e1, e2, cross3(e1, e2)

    def _separation(self) -> Array:
        """The point of disturbance: the knife's last position in the cut before it rose.

        The moving attractor runs forward with the knife while a push lifts it towards
        ``φ``; the knife left the cut where it last was no higher than the attractor.
        """
        out = self.xi_m.copy()
        for x, rise in reversed(self.trail):
            if rise <= 0.0:
                out = np.array(x, dtype=np.float64)
                break
        self.trail.clear()
        return out

    def step(self, x: Array, dt: float) -> Array:
        """Desired velocity (3,) m/s at ``x (3,)`` m; advances the switch state by ``dt`` s."""
        return np.array(self.step_vec(vec3(x), dt))

    def step_vec(self, x: Vec3, dt: float) -> Vec3:
        """:meth:`step` on a tuple (the controller's per-step path)."""
        p = self.params
        et = vec3(self.e_target)
        if self.mode == "approach":
            goal = add(self._cut_start, et)
            if norm(sub(x, goal)) < p.reach_m and not self.await_contact:
                self.mode, self.xi_m = "cut", np.array(x)
        if self.mode == "return" and norm(sub(x, vec3(self.xi_m))) < p.return_tol_m:
            self.return_errors.append(norm(sub(x, vec3(self.xi_m))))
            self.mode = "cut"
        if self.mode == "cut":
            e1, e2, e3 = self._frame
            xi = vec3(self.xi_m)
            d = sub(x, xi)
            rise = dot(d, e2)
            if rise >= p.phi_m:  # pulled out of the tissue (see the module)
                self.mode = "return"
                self.xi_m = self._separation()
                self.disturbances.append(self.xi_m.copy())
            else:
                self.trail.append((x, rise))
                a = min(1.0, dt / p.follow_tau_s)
                progress = max(dot(d, e1), 0.0)  # the cut's progress never runs back
                # along e2 the attractor moves with DS1's own commanded rise (the virtual DS
                # the paper's ξ_m* follows) and catches up with the knife with follow_tau_s
                lift = max(dot(vec3(self.command), e2), 0.0) * dt
                s3, s2 = dot(d, e3), a * rise + lift
                self.xi_m = np.array(
                    [xi[i] + progress * e1[i] + s3 * e3[i] + s2 * e2[i] for i in range(3)]
                )
                if norm(sub(x, add(self._cut_end, et))) < p.reach_m:
                    self.mode = "leave"
        if self.mode == "leave" and norm(sub(x, add(self._leave_end, et))) < p.reach_m:
            self.done = True
        if self.mode == "approach":
            target, f = add(self._cut_start, et), self.ds2
        elif self.mode == "return":
            target, f = vec3(self.xi_m), self.ds2
        elif self.mode == "cut":
            target, f = add(self._cut_end, et), self.ds1
        else:
            target, f = add(self._leave_end, et), self.ds3
        v = _velocity(f, x, target)
        speed = norm(v)
        if 1e-12 < speed < p.v_min and norm(sub(x, target)) > 2 * p.reach_m:
            v, speed = scale(v, p.v_min / speed), p.v_min
        out = scale(v, p.v_max / speed) if speed > p.v_max else v
        self.command = np.array(out) if self.mode == "cut" else _ZERO3
        return out

    @cached_property
    def _frame(self) -> tuple[Vec3, Vec3, Vec3]:
        e1, e2, e3 = self.cut_frame
        return vec3(e1), vec3(e2), vec3(e3)

    @cached_property
    def _cut_start(self) -> Vec3:
        return vec3(self.cut_start)

    @cached_property
    def _cut_end(self) -> Vec3:
        return vec3(self.cut_end)

    @cached_property
    def _leave_end(self) -> Vec3:
        return vec3(self.leave_end)


def _velocity(f: VelocityField, x: Vec3, target: Vec3) -> Vec3:
    """The field at one point: its ``at(x, target)`` if it has one (the controller's
    :class:`cutpipe.sim.vic_controller` fields), else ``f(x[None], target)[0]``."""
    at = getattr(f, "at", None)
    if at is not None:
        return vec3(at(x, target))
    return vec3(f(np.array([x]), np.array(target))[0])
