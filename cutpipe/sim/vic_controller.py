"""The force-feedback variable-impedance controller of Wu & Billard, one control step at a time.

Per step, at the flange position ``x``, velocity ``ẋ`` and the measured force
``F_r`` (the environment's force on the knife, W):

1. motion: the coupled DS (:class:`cutpipe.vic.coupled.CoupledDS`) gives ``f``;
   with VA (``…+va``) in the approach, eqs. (10)–(11): the speed is the learned
   ``v_d = f_gmrV(F_r)`` along DS2's direction while ``γ < 0``, along the
   surface normal ``n`` once past the expected contact (``γ > 0``); the first
   contact (``|F_r| > contact_force_n``) shifts the attractors by
   ``e_target = ((x_contact − x_r*)·n) n``, ``x_r*`` the phase-1 target (DS2's, the cut
   start), so that DS1 and ``F_d`` start from the contact;
2. modulation (``…+dsmod``, cut only, in contact: ``|F_r| > contact_force_n``), eq. (13):
   ``ẋ_n = −(F_d·e2) / ‖D_d(F_d) e2‖ e2`` with ``F_d = f_gmrF(x − e_target)`` (read no
   lower than the straight cut: the GMR does not extrapolate below the demos; in the cut's
   vertical plane, wherever across the block the demos cut), plus the same
   implied velocity along the cut, ``max(−F_d·e1, 0) / ‖D_d(F_d) e1‖ e1`` (this
   implementation's extension of Fig. 6); at a held knife (not advancing) the along-cut
   command ramped towards the rest of the 0.2 m/s limit (:meth:`VicController._held_drive`,
   :mod:`cutpipe.sim.vic_terms`, within the paper's 160 × 0.2 ≈ 30 N); ``f + ẋ_n``
   capped at the paper's 0.2 m/s;
3. damping, eqs. (3), (14): ``Λ = diag(λ1, λ2, λ3)`` on ``Q = [e1 e2 e3]``
   (``e1`` along ``f``): ``fixed-impedance``: all ``λ1C``; ``position-vi``:
   ``λ1 = a‖D_d(F_d(x)) e1‖``, ``λ2 = λ3 = a‖D_d(F_d(x)) e2‖``; ``ffbvi…``:
   ``λ1 = a‖D_d(F_r) e1‖`` (force feedback), ``λ2 = λ3`` as position-vi;
   clipped to [d_min, d_max] (160 N·s/m);
4. force: the energy tank's eq. (21) (:class:`cutpipe.sim.energy_tank.EnergyTank`),
   ``λ1 = λ1C + λ1V``.

Steps 1–3 are :meth:`VicController.plan` (the torque loop runs it at the
controller's rate), step 4 :meth:`VicController.apply` (at every torque step,
with the step's own ``ẋ``); :meth:`VicController.force` is both at once. The
per-step arithmetic is on tuples of floats (:mod:`cutpipe.core.vec3`) and the
models' one-point paths (:mod:`cutpipe.sim.vic_models`): numpy's per-call cost
on 3-vectors was most of the plan's time.

Where the knife stalls (speed below 5 mm/s for 0.3 s) the phase ends: in the
approach once it has touched the tissue (the tissue holds it before DS2's
attractor: the cut starts there), in the cut within 10 mm of DS1's attractor
(a depth below it not counted: the modulation presses the knife there),
in the return within 3 φ of the point of disturbance (the tissue holds it
there; the distance is the return error). A stall elsewhere for
``STUCK_S`` is a stuck knife: the run stops and fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, Vec3Like, add, cross, dot, norm, scale, sub, vec3
from cutpipe.sim.energy_tank import EnergyTank
from cutpipe.sim.vic_models import GmrField, GprField, SedsField, in_plane
from cutpipe.sim.vic_plan import Plan, capped, frame_times, norm_times
from cutpipe.sim.vic_terms import END_M, HOLD_S, STALL_M_S, STALL_S, STUCK_S, ControllerTerms
from cutpipe.vic.coupled import CoupledDS, CoupledParams
from cutpipe.vic.gpr import GPRModel

__all__ = [
    "END_M",
    "HOLD_S",
    "STALL_M_S",
    "STALL_S",
    "STUCK_S",
    "VIC_CONTROLLERS",
    "Plan",
    "VicController",
]

Array = NDArray[np.float64]

#: The paper's five experiments (Table I), in order.
VIC_CONTROLLERS = ("fixed-impedance", "position-vi", "ffbvi", "ffbvi+dsmod", "ffbvi+dsmod+va")


class _Field:
    """A SEDS field as the coupled DS asks it: ``f(x (n, 3), attractor)`` or at one point."""

    def __init__(self, f: SedsField) -> None:
        self.f = f

    def __call__(self, x: Array, att: Array) -> Array:
        return self.f(x - att)

    def at(self, x: Vec3, att: Vec3) -> list[float]:
        return self.f.at(sub(x, att))


def _ds(vic: dict[str, Array], name: str) -> _Field:
    priors, means, covs = (vic[f"{name}_{k}"] for k in ("priors", "means", "covariances"))
    return _Field(SedsField(priors, means, covs))


@dataclass
class VicController(ControllerTerms):
    """State of the controller over one run (the coupled DS, the tank, the VA shift)."""

    vic: dict[str, Array]
    variant: str
    tank_enabled: bool = True
    contact_force_n: float = 1.0
    ds: CoupledDS = field(init=False)
    tank: EnergyTank = field(init=False)
    contacted: bool = False
    stall_s: float = 0.0
    hold: float = 0.0
    last: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        v = self.vic
        p = CoupledParams(
            float(v["phi_m"]), float(v["reach_m"]), float(v["return_tol_m"]),
            float(v["follow_tau_s"]), float(v["v_max_m_s"]),
        )  # fmt: skip
        self.ds = CoupledDS(
            _ds(v, "ds1"), _ds(v, "ds2"), _ds(v, "ds3"),
            v["ds2_attractor"], v["ds1_attractor"], v["ds3_attractor"], v["cut_dir"], p,
        )  # fmt: skip
        self.tank = EnergyTank(
            float(v["tank_max_j"]), float(v["tank_threshold_j"]), float(v["tank_s0_j"]),
            self.tank_enabled,
        )  # fmt: skip
        self.n = np.asarray(v["surface_normal"], dtype=np.float64)
        self.a = float(v["gain_a"])
        self.lo, self.hi = float(v["damping_min_n_s_m"]), float(v["damping_max_n_s_m"])
        self.lam1c = float(v["lambda_1c_n_s_m"])
        self._normal = np.cross(v["cut_dir"], np.array([0.0, 0.0, 1.0]))
        self._gmrs: dict[str, GmrField] = {}
        z, lat = np.array([0.0, 0.0, 1.0]), self._normal / np.linalg.norm(self._normal)
        self._plane = np.array([np.cross(z, lat), z])  # the cut's vertical plane (along, up)
        (a0, a1, a2), (b0, b1, b2) = self._plane.tolist()
        self._plane_v = ((a0, a1, a2), (b0, b1, b2))
        g = "force_gmr"
        self._force = in_plane(
            v[f"{g}_priors"], v[f"{g}_means"], v[f"{g}_covariances"], self._plane
        )
        # per-skill constants read once (the plan runs at every torque step)
        parts = self.variant.split("+")
        self._va, self._dsmod = "va" in parts, "dsmod" in parts
        self._ffb, self._fixed = self.variant.startswith("ffbvi"), self.variant == "fixed-impedance"
        self._v_max = float(v["v_max_m_s"])
        self._va_eps = float(v["va_epsilon_m"]) if self._va else 0.0
        self._cut_dir = vec3(v["cut_dir"])
        self._normal_v = vec3(self._normal)
        self._n = vec3(self.n)
        self._start, self._end = vec3(self.ds.cut_start), vec3(self.ds.cut_end)
        self._gpr = GprField(GPRModel.from_arrays(v, "gpr"))
        self._at_f_r: tuple[Vec3, Vec3] | None = None  # the GPR mean at the last F_r
        self._speed_at: tuple[Vec3, float] | None = None  # VA's speed at the last F_r

    def force(self, x: Vec3Like, xdot: Vec3Like, f_r: Vec3Like, dt: float) -> Array:
        """The control force ``F_c`` (3,) N in W for this step: :meth:`plan`, then :meth:`apply`."""
        return self.apply(self.plan(x, xdot, f_r, dt), xdot, dt)

    def plan(self, x: Vec3Like, xdot: Vec3Like, f_r: Vec3Like, dt: float) -> Plan:
        """Steps 1–3 (motion, modulation, damping) at ``x``; advances the DS and stall by ``dt``.

        The torque loop calls this at the controller's rate and :meth:`apply` at its own.
        """
        ds = self.ds
        xv, vv, fv = vec3(x), vec3(xdot), vec3(f_r)
        self._stall(xv, vv, dt)
        touching = norm(fv) > self.contact_force_n
        va, n = self._va, self._n
        # with VA the cut starts at a contact: no contact at the target, go on along n
        ds.await_contact = va and not (self.contacted or touching)
        f = ds.step_vec(xv, dt)
        if va and ds.mode == "approach" and touching and not self.contacted:
            # a contact before DS2's target: eq. (11)'s e_target = x_contact − x_r*, x_r* the
            # phase-1 target (DS2's, the cut start), along n, so DS1 and F_d are read as if
            # the contact were the start; the approach stops where the force finds the
            # tissue and the cut starts there
            ds.e_target = dot(sub(xv, self._start), n) * self.n
            ds.mode, ds.xi_m = "cut", np.array(xv)
            f = ds.step_vec(xv, dt)
        if va and ds.mode in ("approach", "return"):
            v_d = self._speed(fv)
        if va and ds.mode == "return":
            # the same DS2, so the same VA: its direction at the learned speed for the force
            # (near the point of disturbance DS2 alone is too slow to re-enter the tissue)
            nf = norm(f)
            f = scale(f, v_d / nf) if nf > 1e-9 else f
        et = vec3(ds.e_target)
        if va and ds.mode == "approach":
            goal = add(self._start, et)
            gamma = dot(n, add(sub(xv, goal), scale(n, self._va_eps)))
            nf = norm(f)
            if gamma > 0 and not self.contacted and not touching:
                f = scale(n, v_d)
            elif nf > 1e-9:
                f = scale(f, v_d / nf)  # eq. (10): DS2's direction at the learned speed
        self.contacted = self.contacted or touching
        nf = norm(f)
        e1 = scale(f, 1.0 / nf) if nf > 1e-6 else self._cut_dir
        e2 = cross(self._normal_v, e1)
        e2 = scale(e2, 1.0 / (norm(e2) or 1.0))
        e3 = cross(e1, e2)
        f_n: Vec3 = (0.0, 0.0, 0.0)
        F_d3 = self._desired_force_v(sub(xv, et))
        if self._ffb:  # both GPR means in one evaluation
            d_pos, d_1 = self._damping_pair(F_d3, fv)
        else:
            d = self._gpr.rows([F_d3]).tolist()[0]
            d_pos = d_1 = (d[0], d[1], d[2])
        if self._dsmod and ds.mode == "cut" and touching:
            # it keeps the contact (eq. (12)): once the tissue is cut through there is none,
            # and near DS1's attractor, below it, e1 turns up and e2 horizontal: the
            # "normal" push then drove the knife to and fro past the cut's end
            d2 = max(norm_times(d_pos, e2), self.lo)
            f_n = scale(e2, -dot(F_d3, e2) / d2)
            # the same implied velocity along the cut (Fig. 6): DS1 is learnt from the demos'
            # real velocity, the part of the arm's push the cut's resistance held back (F_d
            # against e1) is in no DS; without it the drive at a held knife is λ1‖f‖ ≤ 160 ×
            # ‖f_DS1‖, 5 N at DS1's start on a synthetic skill, short of the tissue's 4.6 N
            # plus what the knife must add to break free (eq. (13) along e1, forward only)
            d1 = max(norm_times(d_pos, e1), self.lo)
            f_n = add(f_n, scale(e1, max(-dot(F_d3, e1), 0.0) / d1))
            f_n = add(f_n, self._held_drive(f, f_n, e1, vv, dt))
            # the paper's speed limit is on the controller's velocity ẋ_d = f + ẋ_n (eq. (12)),
            # which bounds the force λ(ẋ_d − ẋ) to 160 × 0.2 ≈ 30 N
            f, f_n = capped(f, f_n, self._v_max)
        if self._fixed:
            l1 = l2 = self.lam1c
        else:  # clipped to [lo, hi] as np.clip (min(max(·, lo), hi))
            lo, hi = self.lo, self.hi
            l1 = min(max(self.a * norm_times(d_1, e1), lo), hi)
            l2 = min(max(self.a * norm_times(d_pos, e2), lo), hi)
        return Plan(f, f_n, (e1, e2, e3), l1, l2, min(self.lam1c, l1))

    def apply(self, plan: Plan, xdot: Vec3Like, dt: float) -> Array:
        """Step 4: the tank's ``F_c`` (3,) N in W at velocity ``xdot`` for ``plan``; advances it."""
        p, v = plan, vec3(xdot)
        fr, l1, l2, l1c, f, f_n = p.frame, p.lambda1, p.lambda2, p.lambda1c, p.f_v, p.f_n_v
        F, s, power, _ = self.tank.advance(
            v, frame_times(fr, l1, l2, v), frame_times(fr, l1c, l2, f),
            frame_times(fr, l1c, l2, f_n), f, f_n, l1 - l1c, fr[0], dt,
        )  # fmt: skip
        self.last = {
            "lambda1": l1, "lambda2": l2, "tank_j": s, "power_w": power, "fn_mps": norm(f_n),
        }  # fmt: skip
        return np.array(F)
