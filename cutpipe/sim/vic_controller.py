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
   within the paper's 160 × 0.2 ≈ 30 N); ``f + ẋ_n`` capped at the paper's 0.2 m/s;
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

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, Vec3Like, add, cross, dot, norm, scale, sub, vec3
from cutpipe.sim.energy_tank import EnergyTank
from cutpipe.sim.vic_models import GmrField, GprField, SedsField, in_plane
from cutpipe.vic.coupled import CoupledDS, CoupledParams

__all__ = ["VIC_CONTROLLERS", "Plan", "VicController"]

Array = NDArray[np.float64]
Frame = tuple[Vec3, Vec3, Vec3]

#: Below this speed for STALL_S the knife has stalled (m/s, s); a stalled cut ends within END_M.
STALL_M_S, STALL_S, END_M, STUCK_S = 0.005, 0.3, 0.01, 2.0
#: Time constant of the held knife's drive (s): it ramps up over HOLD_S while the knife does
#: not advance along the cut, and down as fast once it does.
HOLD_S = 0.3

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


def _capped(f: Vec3, f_n: Vec3, v_max: float) -> tuple[Vec3, Vec3]:
    """``f`` and ``f_n`` scaled together so that ``‖f + f_n‖ ≤ v_max`` (directions kept)."""
    v = norm(add(f, f_n))
    if v <= v_max:
        return f, f_n
    return scale(f, v_max / v), scale(f_n, v_max / v)


def _norm_times(d: Vec3, e: Vec3) -> float:
    """``‖d ∘ e‖``: the GPR's diagonal damping ``diag(d)`` applied to the direction ``e``."""
    return math.sqrt((d[0] * e[0]) ** 2 + (d[1] * e[1]) ** 2 + (d[2] * e[2]) ** 2)


def _times(frame: Frame, l1: float, l2: float, v: Vec3) -> Vec3:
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
    """What :meth:`VicController.plan` gives the tank: the motion ``f_v`` and modulation
    ``f_n_v`` (m/s) and the damping's frame ``e1, e2, e3`` as tuples, ``λ1``, ``λ2`` and
    ``λ1C``: ``D = Q diag(λ1, λ2, λ2) Qᵀ``, ``D_c`` with ``min(λ1C, λ1)`` for ``λ1``
    (``Q = [e1 e2 e3]``). As arrays: ``f``, ``f_n``, ``e1``, ``D``, ``D_c``."""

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


@dataclass
class VicController:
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
        self._gpr = GprField(
            v["gpr_x_train"], v["gpr_y_train"], float(v["gpr_constant"]),
            v["gpr_length_scale"], float(v["gpr_noise"]), v["gpr_y_mean"], v["gpr_y_std"],
        )  # fmt: skip
        self._at_f_r: tuple[Vec3, Vec3] | None = None  # the GPR mean at the last F_r
        self._speed_at: tuple[Vec3, float] | None = None  # VA's speed at the last F_r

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

    def _gmr(self, name: str, u: Vec3Like) -> Array:
        return np.array(self._gmr_field(name, 3).at(vec3(u)))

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
            d2 = max(_norm_times(d_pos, e2), self.lo)
            f_n = scale(e2, -dot(F_d3, e2) / d2)
            # the same implied velocity along the cut (Fig. 6): DS1 is learnt from the demos'
            # real velocity, the part of the arm's push the cut's resistance held back (F_d
            # against e1) is in no DS; without it the drive at a held knife is λ1‖f‖ ≤ 160 ×
            # ‖f_DS1‖, 5 N at DS1's start on a synthetic skill, short of the tissue's 4.6 N
            # plus what the knife must add to break free (eq. (13) along e1, forward only)
            d1 = max(_norm_times(d_pos, e1), self.lo)
            f_n = add(f_n, scale(e1, max(-dot(F_d3, e1), 0.0) / d1))
            f_n = add(f_n, self._held_drive(f, f_n, e1, vv, dt))
            # the paper's speed limit is on the controller's velocity ẋ_d = f + ẋ_n (eq. (12)),
            # which bounds the force λ(ẋ_d − ẋ) to 160 × 0.2 ≈ 30 N
            f, f_n = _capped(f, f_n, self._v_max)
        if self._fixed:
            l1 = l2 = self.lam1c
        else:  # clipped to [lo, hi] as np.clip (min(max(·, lo), hi))
            lo, hi = self.lo, self.hi
            l1 = min(max(self.a * _norm_times(d_1, e1), lo), hi)
            l2 = min(max(self.a * _norm_times(d_pos, e2), lo), hi)
        return Plan(f, f_n, (e1, e2, e3), l1, l2, min(self.lam1c, l1))

    def apply(self, plan: Plan, xdot: Vec3Like, dt: float) -> Array:
        """Step 4: the tank's ``F_c`` (3,) N in W at velocity ``xdot`` for ``plan``; advances it."""
        p, v = plan, vec3(xdot)
        fr, l1, l2, l1c, f, f_n = p.frame, p.lambda1, p.lambda2, p.lambda1c, p.f_v, p.f_n_v
        F, s, power, _ = self.tank.advance(
            v, _times(fr, l1, l2, v), _times(fr, l1c, l2, f), _times(fr, l1c, l2, f_n),
            f, f_n, l1 - l1c, fr[0], dt,
        )  # fmt: skip
        self.last = {
            "lambda1": l1, "lambda2": l2, "tank_j": s, "power_w": power, "fn_mps": norm(f_n),
        }  # fmt: skip
        return np.array(F)
