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
with the step's own ``ẋ``); :meth:`VicController.force` is both at once.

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

from cutpipe.core.vec3 import cross3, norm3
from cutpipe.sim.energy_tank import EnergyTank
from cutpipe.sim.vic_models import GmrField, SedsField, in_plane
from cutpipe.vic.coupled import CoupledDS, CoupledParams

__all__ = ["VIC_CONTROLLERS", "Plan", "VicController"]

Array = NDArray[np.float64]

#: Below this speed for STALL_S the knife has stalled (m/s, s); a stalled cut ends within END_M.
STALL_M_S, STALL_S, END_M, STUCK_S = 0.005, 0.3, 0.01, 2.0
#: Time constant of the held knife's drive (s): it ramps up over HOLD_S while the knife does
#: not advance along the cut, and down as fast once it does.
HOLD_S = 0.3

#: The paper's five experiments (Table I), in order.
VIC_CONTROLLERS = ("fixed-impedance", "position-vi", "ffbvi", "ffbvi+dsmod", "ffbvi+dsmod+va")


def _ds(vic: dict[str, Array], name: str):  # type: ignore[no-untyped-def]
    f = SedsField(vic[f"{name}_priors"], vic[f"{name}_means"], vic[f"{name}_covariances"])
    last: dict[bytes, Array] = {}

    def field(x: Array, att: Array) -> Array:
        key = x.tobytes() + att.tobytes()  # the cut's frame and velocity ask at the same point
        if key not in last:
            last.clear()
            last[key] = f(x - att)
        return last[key].copy()

    return field


def _capped(f: Array, f_n: Array, v_max: float) -> tuple[Array, Array]:
    """``f`` and ``f_n`` scaled together so that ``‖f + f_n‖ ≤ v_max`` (directions kept)."""
    v = float(norm3(f + f_n))
    if v <= v_max:
        return f, f_n
    return f * (v_max / v), f_n * (v_max / v)


@dataclass(frozen=True, eq=False)
class Plan:
    """What :meth:`VicController.plan` gives the tank: the motion ``f`` and modulation ``f_n``
    (3,) m/s, ``D`` and ``D_c`` (3, 3) N·s/m, ``λ1V``, ``e1`` (3,), and ``λ1``, ``λ2``."""

    f: Array
    f_n: Array
    D: Array
    D_c: Array
    lambda_1v: float
    e1: Array
    lambda1: float
    lambda2: float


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
        z, lat = np.array([0.0, 0.0, 1.0]), self._normal / norm3(self._normal)
        self._plane = np.array([np.cross(z, lat), z])  # the cut's vertical plane (along, up)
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
        self._cut_dir = np.asarray(v["cut_dir"], dtype=np.float64)
        self._gpr_x = np.asarray(v["gpr_x_train"])[None]
        self._gpr_ls, self._gpr_c = v["gpr_length_scale"], float(v["gpr_constant"])
        self._gpr_ys, self._gpr_ym = v["gpr_y_std"], v["gpr_y_mean"]

    def _dampings(self, forces: Array) -> Array:
        """The GPR mean (m, 3) at forces (m, 3) (its training solve done once, at the first
        call); row by row the same operations as at one force."""
        v = self.vic
        if not hasattr(self, "_alpha"):
            # as cutpipe.vic.gpr.gpr_mean: mean(x) = C k(x, X) @ alpha * std + mean
            X, y = v["gpr_x_train"], v["gpr_y_train"]
            eye = np.eye(len(X))
            d = (X[:, None] - X[None]) / v["gpr_length_scale"]
            K = float(v["gpr_constant"]) * np.exp(-0.5 * np.sum(d * d, axis=2))
            K += (float(v["gpr_noise"]) + 1e-10) * eye
            L = np.linalg.cholesky(K)
            yn = (y - v["gpr_y_mean"]) / v["gpr_y_std"]
            self._alpha = np.linalg.solve(L.T, np.linalg.solve(L, yn))
        d = (forces[:, None] - self._gpr_x) / self._gpr_ls
        ks = self._gpr_c * np.exp(-0.5 * np.add.reduce(d * d, axis=2))
        # row by row (ks @ alpha in one product differs in the last bits)
        alpha = self._alpha
        out: Array = np.array([k @ alpha for k in ks]) * self._gpr_ys + self._gpr_ym
        return out

    def _to_cut_end(self, x: Array) -> float:
        """Distance of ``x`` to DS1's (shifted) attractor, m, not counting a depth below it.

        The modulation presses the knife along −e2 by design (eq. (12)): once the tissue is
        cut through it rests on the board, below DS1's attractor, and DS1 has arrived where
        it stalls within END_M of the attractor along the cut.
        """
        d = x - self.ds.cut_end - self.ds.e_target
        if d[2] < 0.0:
            d = np.array([d[0], d[1], 0.0])
        return float(norm3(d))

    def _force_point(self, x: Array) -> Array:
        """Where ``F_d = f_gmrF`` is read: ``x`` (3,) m, raised to no lower than the straight
        cut from DS2's to DS1's attractor.

        The GMR's conditional mean is linear in its input off the demos: below their path it
        grew with the depth (9 N at 16 mm on a synthetic skill), the modulation pressed the
        knife into the board after the tissue was through and the board's friction held it.
        Below the path the demos' force is that on the path.
        """
        a, b = self.ds.cut_start, self.ds.cut_end
        d = b - a
        h = float(d[0] * d[0] + d[1] * d[1])  # along the cut in the horizontal
        s = min(max(float(((x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1]) / h), 0.0), 1.0)
        out = x.copy()
        out[2] = max(x[2], a[2] + s * d[2])
        return out

    def _desired_force(self, x: Array) -> Array:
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
        out: Array = self._force(self._plane @ self._force_point(x))[0]
        return out

    def _gmr(self, name: str, u: Array) -> Array:
        g = self._gmrs.get(name)
        if g is None:
            v = self.vic
            g = GmrField(v[f"{name}_priors"], v[f"{name}_means"], v[f"{name}_covariances"], len(u))
            self._gmrs[name] = g
        out: Array = g(u[None])[0]
        return out

    def _stall(self, x: Array, xdot: Array, dt: float) -> None:
        """Where the knife stalls in contact, the phase ends (see the module)."""
        ds = self.ds
        self.stall_s = self.stall_s + dt if float(norm3(xdot)) < STALL_M_S else 0.0
        if self.stall_s < STALL_S:
            return
        if ds.mode == "approach" and self.contacted:
            ds.mode, ds.xi_m = "cut", x.copy()
            self.stall_s = 0.0
        elif ds.mode == "cut" and self._to_cut_end(x) < END_M:
            ds.mode = "leave"
            self.stall_s = 0.0
        elif ds.mode == "return" and norm3(x - ds.xi_m) < 3 * ds.params.phi_m:
            ds.return_errors.append(float(norm3(x - ds.xi_m)))
            ds.mode = "cut"
            self.stall_s = 0.0

    def _held_drive(self, f: Array, f_n: Array, e1: Array, xdot: Array, dt: float) -> Array:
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
        held = float(xdot @ e1) < STALL_M_S
        step = dt / HOLD_S
        self.hold = min(self.hold + step, 1.0) if held else max(self.hold - step, 0.0)
        if self.hold <= 0.0:
            return np.zeros(3)
        v = f + f_n
        along = float(v @ e1)
        perp = v - along * e1
        v_max = self._v_max
        room = math.sqrt(max(v_max * v_max - float(perp @ perp), 0.0))
        out: Array = self.hold * max(room - along, 0.0) * e1
        return out

    def force(self, x: Array, xdot: Array, f_r: Array, dt: float) -> Array:
        """The control force ``F_c`` (3,) N in W for this step: :meth:`plan`, then :meth:`apply`."""
        return self.apply(self.plan(x, xdot, f_r, dt), xdot, dt)

    def plan(self, x: Array, xdot: Array, f_r: Array, dt: float) -> Plan:
        """Steps 1–3 (motion, modulation, damping) at ``x``; advances the DS and stall by ``dt``.

        The torque loop calls this at the controller's rate and :meth:`apply` at its own.
        """
        ds = self.ds
        self._stall(x, xdot, dt)
        touching = float(norm3(f_r)) > self.contact_force_n
        va = self._va
        # with VA the cut starts at a contact: no contact at the target, go on along n
        ds.await_contact = va and not (self.contacted or touching)
        f = ds.step(x, dt)
        if va and ds.mode == "approach" and touching and not self.contacted:
            # a contact before DS2's target: eq. (11)'s e_target = x_contact − x_r*, x_r* the
            # phase-1 target (DS2's, the cut start), along n, so DS1 and F_d are read as if
            # the contact were the start; the approach stops where the force finds the
            # tissue and the cut starts there
            ds.e_target = float((x - ds.cut_start) @ self.n) * self.n
            ds.mode, ds.xi_m = "cut", x.copy()
            f = ds.step(x, dt)
        if va and ds.mode in ("approach", "return"):
            v_d = float(self._gmr("speed_gmr", f_r)[0])
            v_d = min(max(v_d, 0.0), self._v_max)
        if va and ds.mode == "return":
            # the same DS2, so the same VA: its direction at the learned speed for the force
            # (near the point of disturbance DS2 alone is too slow to re-enter the tissue)
            nf = float(norm3(f))
            f = f / nf * v_d if nf > 1e-9 else f
        if va and ds.mode == "approach":
            goal = ds.cut_start + ds.e_target
            gamma = float(self.n @ (x - goal + self._va_eps * self.n))
            nf = float(norm3(f))
            if gamma > 0 and not self.contacted and not touching:
                f = self.n * v_d
            elif nf > 1e-9:
                f = f / nf * v_d  # eq. (10): DS2's direction at the learned speed
        self.contacted = self.contacted or touching
        nf = float(norm3(f))
        e1 = f / nf if nf > 1e-6 else self._cut_dir
        e2 = cross3(self._normal, e1)
        e2 = e2 / (math.sqrt(float(e2 @ e2)) or 1.0)
        e3 = cross3(e1, e2)
        f_n = np.zeros(3)
        F_d = self._desired_force(x - ds.e_target)
        if self._ffb:  # both GPR means in one evaluation
            d_pos, d_1 = self._dampings(np.array([F_d, f_r]))
        else:
            d_pos = d_1 = self._dampings(F_d[None])[0]
        if self._dsmod and ds.mode == "cut" and touching:
            # it keeps the contact (eq. (12)): once the tissue is cut through there is none,
            # and near DS1's attractor, below it, e1 turns up and e2 horizontal: the
            # "normal" push then drove the knife to and fro past the cut's end
            d2 = max(float(norm3(d_pos * e2)), self.lo)
            f_n = -float(F_d @ e2) / d2 * e2
            # the same implied velocity along the cut (Fig. 6): DS1 is learnt from the demos'
            # real velocity, the part of the arm's push the cut's resistance held back (F_d
            # against e1) is in no DS; without it the drive at a held knife is λ1‖f‖ ≤ 160 ×
            # ‖f_DS1‖, 5 N at DS1's start on a synthetic skill, short of the tissue's 4.6 N
            # plus what the knife must add to break free (eq. (13) along e1, forward only)
            d1 = max(float(norm3(d_pos * e1)), self.lo)
            f_n = f_n + max(-float(F_d @ e1), 0.0) / d1 * e1
            f_n = f_n + self._held_drive(f, f_n, e1, xdot, dt)
            # the paper's speed limit is on the controller's velocity ẋ_d = f + ẋ_n (eq. (12)),
            # which bounds the force λ(ẋ_d − ẋ) to 160 × 0.2 ≈ 30 N
            f, f_n = _capped(f, f_n, self._v_max)
        if self._fixed:
            l1 = l2 = self.lam1c
        else:  # clipped to [lo, hi] as np.clip (min(max(·, lo), hi))
            lo, hi = self.lo, self.hi
            l1 = min(max(self.a * float(norm3(d_1 * e1)), lo), hi)
            l2 = min(max(self.a * float(norm3(d_pos * e2)), lo), hi)
        Q = np.array([e1, e2, e3]).T
        D = (Q * np.array([l1, l2, l2])) @ Q.T  # Q diag(λ) Qᵀ
        l1c = min(self.lam1c, l1)
        D_c = (Q * np.array([l1c, l2, l2])) @ Q.T
        return Plan(f, f_n, D, D_c, l1 - l1c, e1, l1, l2)

    def apply(self, plan: Plan, xdot: Array, dt: float) -> Array:
        """Step 4: the tank's ``F_c`` (3,) N in W at velocity ``xdot`` for ``plan``; advances it."""
        p = plan
        st = self.tank.step(xdot, p.D, p.D_c, p.f, p.f_n, p.lambda_1v, p.e1, dt)
        self.last = {
            "lambda1": p.lambda1, "lambda2": p.lambda2, "tank_j": st.s,
            "power_w": st.power_in, "fn_mps": float(norm3(p.f_n)),
        }  # fmt: skip
        return st.force
