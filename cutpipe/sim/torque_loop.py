"""A torque-level Cartesian impedance loop on the simulated arm (pinocchio dynamics).

Two rates. At ``control_hz`` the controller's slow part,
:meth:`cutpipe.sim.vic_controller.VicController.plan` (the coupled DS, the
GMRs, the GPR, the damping ``D``), sampled at the step's pose and force and
held; at ``rate_hz``, every step: forward kinematics and the W-aligned
Jacobian ``J`` (one ``computeAllTerms``: also ``M`` and the non-linear effects
``h = C q̇ + g``); the contact model (:class:`cutpipe.sim.contact.ContactModel`,
through its public ``step``) gives the wrench ``w`` (W, at the flange) of the
tissue and the board on the knife; the tank
(:meth:`~cutpipe.sim.vic_controller.VicController.apply`) gives the
translational force ``F_c`` at the step's own velocity (so ``−Dẋ`` and the
tank's power are never held); the orientation is held by a rotational
spring ``K_r log(R_t Rᵀ)`` whose target ``R_t`` turns from the start
orientation to the cut's ``R_d`` with the time constant ``rot_tau_s``; then

    τ = Jᵀ [F_c + F_push; K_r log(R_t Rᵀ)] + g(q),   M q̈ = τ + Jᵀ w − h

(the arm gravity-compensated), integrated semi-implicitly (q̇ then q) with
the loop's own damping (``D_r`` on ω, ``d_q`` on q̇: ``B = D_r J_ωᵀJ_ω + d_q I``)
implicit and a share θ of the contact's engaged springs (stiffness ``k_i``,
damping ``c_i``, on the joint-space rows ``a_i = [n_i; r_i × n_i]ᵀ J``)
linearly implicit::

    (M + Δt B + θ Σ (Δt c_i + Δt² k_i) a_iᵀa_i) Δq̇ = Δt (τ + Jᵀw − h − B q̇ − θ Δt Σ k_i a_iᵀa_i q̇)

(one LAPACK ``dposv``). ``F_push`` is a human's push (the disturbance of
the paper's Fig. 12).

Rates. The paper gives no control rate (its KUKA LWR runs through FRI; its
demos, which the models are learnt from, are recorded at 100 Hz): the
controller runs at every torque step, 200 Hz. Held over two steps (100 Hz) it
biased the trial's force: +4.1 % mean and +15 % peak cut force against the
reference on the suite's seed-7 skill, where every step agrees within 0.1 % and
1.5 %. The torque rate is
bounded by stability and chosen by accuracy. Stability, from the linearised
step (:mod:`cutpipe.sim.torque_stability`: its spectral radius at the poses
of a ``ffbvi+dsmod+va`` trial on the sample skill, G = 200 N/m, with the
Cartesian damping at its 160 N·s/m limit), the largest stable Δt:

* free motion: 30 ms (the explicit ``D`` on the flange's mass, ``B``
  implicit; with ``D_r`` explicit, the wrist's 2.6e-4 kg·m² would need 8.5 ms);
* in contact with the springs explicit (θ = 0, the reference loop): 5.1 ms
  (the board's 1e5 N/m at the edge's lowest point, light through the wrist);
  θ = 0.2: 7.1 ms; θ = 0.25: 7.9 ms; θ = 0.3: 9.1 ms; θ ≥ 0.5: 30 ms.

Accuracy: the stiffest event is the knife landing on the board, a ~35 Hz mode
(the flange's ~2 kg on 1e5 N/m, rising in ~7 ms). Its peak force (G = 100 N/m)
is 27.0 N with the reference loop at 2 kHz, 27.9 N at its 500 Hz; here 31.2 N
at 250 Hz explicit, 25.4 N at 250 Hz with θ = 0.3, 24.0 N at 200 Hz with
θ = 0.3, 26.5 N at 200 Hz with θ = 0.25 (θ damps the landing: θ = 1 at
250 Hz gives 21 N). The default, 200 Hz with θ = 0.25, has a stability margin
of 1.6 (7.9 ms over 5 ms); the mean cut force is within 1 % of the
reference's, the peak within 7 %. These tolerances are tested
(``tests/vic/test_torque_loop.py``) and listed in docs/torque-loop.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg import lapack

from cutpipe.sim.contact import ContactModel
from cutpipe.sim.robot import Robot
from cutpipe.sim.vic_controller import STALL_M_S, STUCK_S, Plan, VicController

__all__ = ["MODES", "LoopParams", "Push", "TorqueRun", "run_torque_loop"]

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
MODES = ("approach", "cut", "return", "leave")


@dataclass(frozen=True)
class LoopParams:
    """Gains of the loop and its rates.

    Attributes
    ----------
    rate_hz : float, Hz
        The torque loop (the arm, the contact, the tank).
    control_hz : float, Hz
        The controller's slow part; held over ``round(rate_hz / control_hz)`` steps.
    k_rot, d_rot : float
        Rotational stiffness (N·m/rad) and damping (N·m·s/rad).
    d_joint : float, N·m·s/rad
        Joint damping.
    contact_theta : float
        θ, the share of the contact's springs taken implicitly (0: explicit, as the
        reference loop; 1: linearly implicit Euler).
    """

    rate_hz: float = 200.0
    control_hz: float = 200.0
    k_rot: float = 40.0
    d_rot: float = 3.0
    d_joint: float = 0.5
    t_max_s: float = 30.0
    force_limit_n: float = 80.0
    trace_every: int = 10
    rot_tau_s: float = 1.0
    contact_theta: float = 0.25


@dataclass(frozen=True)
class Push:
    """A push of ``force_world`` (3,) N from ``t_s`` for ``duration_s``, once the knife is in
    ``mode`` (the push starts at the first step in that mode after ``t_s`` and at least
    ``in_mode_s`` after the knife first entered that mode)."""

    mode: str
    t_s: float
    duration_s: float
    force_world: Array
    in_mode_s: float = 0.0


@dataclass
class TorqueRun:
    """The traces (every ``trace_every`` steps) and the run's figures."""

    t: Array
    x: Array
    force_world: Array
    tank_j: Array
    lambda1: Array
    mode: NDArray[np.int8]
    figures: dict[str, Any] = field(default_factory=dict)


class _Rotation:
    """The target ``R_t``: ``R_t ← exp(a log(R_d R_tᵀ)) R_t`` per step, as the angle along the
    fixed axis of ``R_d R_0ᵀ`` (the same rotation; one ``exp3`` per step)."""

    def __init__(self, R0: Array, R_d: Array, a: float) -> None:
        self.R0, self.w = R0, pin.log3(R_d @ R0.T)
        self.theta, self.a = 0.0, a
        self._last: tuple[float, Array] | None = None

    def step(self) -> Array:
        """The target for this step (once θ stands still, at 1, the same array as before)."""
        self.theta += self.a * (1.0 - self.theta)
        if self._last is not None and self._last[0] == self.theta:
            return self._last[1]
        out: Array = pin.exp3(self.theta * self.w).dot(self.R0)
        self._last = (self.theta, out)
        return out


def _spring_rows(
    springs: Array, x: Array, J: Array, dt: float, theta: float
) -> tuple[Array, Array, Array]:
    """The springs' joint-space rows ``a_i = [n_i; r_i × n_i]ᵀ J`` (m, n) for the flange at
    ``x`` (:func:`cutpipe.sim.torque_stability.spring_rows`), and the implicit share's
    weights ``θ (Δt c_i + Δt² k_i)`` and ``θ Δt k_i`` (m,)."""
    x0, x1, x2 = x.tolist()
    rows, k_c, k_s = [], [], []
    for k_i, c_i, p0, p1, p2, n0, n1, n2 in springs.tolist():
        r0, r1, r2 = p0 - x0, p1 - x1, p2 - x2
        rows.append([n0, n1, n2, r1 * n2 - r2 * n1, r2 * n0 - r0 * n2, r0 * n1 - r1 * n0])
        k_c.append(theta * (dt * c_i + dt * dt * k_i))
        k_s.append(theta * dt * k_i)
    return np.array(rows).dot(J), np.array(k_c), np.array(k_s)


def run_torque_loop(
    robot: Robot,
    q0: Array,
    R_d: Array,
    contact: ContactModel,
    ctrl: VicController,
    params: LoopParams,
    push: Push | None = None,
) -> TorqueRun:
    """Run one trial until the coupled DS is done, the time is up or the force limit is hit.

    ``peak_approach_force_n`` is the paper's "maximum force during penetration", the largest
    vertical force of phase 1, the approach and the penetration: from the start until, out
    of the approach and in contact, the knife has sunk into the tissue (``ẋ·n`` at least the
    stall speed) and first stops sinking, or it leaves. With VA the approach ends at the
    first contact (1 N) and the knife sinks in as the cut starts: the approach alone
    misses the penetration's force (issue 13l).
    """
    model, data, fid = robot.model, robot.data, robot.fid
    p_base = robot.T_world_base.translation  # the base's axes are W's (Robot)
    dt = 1.0 / params.rate_hz
    hold = max(1, int(round(params.rate_hz / params.control_hz)))
    q, dq = q0.copy(), np.zeros(robot.nq)
    n_max = int(params.t_max_s * params.rate_hz)
    tr: dict[str, list[Any]] = {k: [] for k in ("t", "x", "f", "s", "l1", "m")}
    injected, inj_max, s_min, s_max = 0.0, 0.0, np.inf, -np.inf
    peak_approach, cut_fz, stop = 0.0, [], ""
    penetrating, sunk = True, False  # phase 1: the approach, then the knife sinking in
    n0, n1, n2 = ctrl.n.tolist()  # the surface normal, into the tissue
    push_from: float | None = None
    entered: dict[str, float] = {}  # when the knife first entered each mode, s
    rot = _Rotation(robot.fk(q0).rotation.copy(), R_d, min(1.0, dt / params.rot_tau_s))
    il = np.tril_indices(robot.nq, -1)
    A_joint = dt * params.d_joint * np.eye(robot.nq)  # Δt B's joint part
    d_rot, d_joint, k_rot = params.d_rot, params.d_joint, params.k_rot
    plan: Plan | None = None
    th = params.contact_theta
    push_f = push.force_world.tolist() if push is not None else [0.0, 0.0, 0.0]
    t0 = time.perf_counter()
    k = 0
    for k in range(n_max):
        t = k * dt
        pin.computeAllTerms(model, data, q, dq)
        pin.updateFramePlacement(model, data, fid)
        oMf = data.oMf[fid]
        R = oMf.rotation
        x = oMf.translation + p_base
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        v0, v1, v2, o0, o1, o2 = J.dot(dq).tolist()  # the flange's twist [v; ω], W
        v = (v0, v1, v2)
        c = contact.step(R, x, dt)
        f_r = c.force_world
        fr0, fr1, fr2 = f_r.tolist()
        fr = (fr0, fr1, fr2)
        if k % hold == 0 or plan is None:
            plan = ctrl.plan(x, v, fr, hold * dt)
        F0, F1, F2 = ctrl.apply(plan, v, dt).tolist()
        injected += dt * (v0 * F0 + v1 * F1 + v2 * F2)
        inj_max = max(inj_max, injected)
        s = ctrl.tank.s
        s_min, s_max = min(s_min, s), max(s_max, s)
        if push is not None:
            entered.setdefault(ctrl.ds.mode, t)
            if (
                push_from is None
                and t >= push.t_s
                and ctrl.ds.mode == push.mode
                and t - entered[push.mode] >= push.in_mode_s
            ):
                push_from = t
            if push_from is not None and t - push_from < push.duration_s:
                F0, F1, F2 = F0 + push_f[0], F1 + push_f[1], F2 + push_f[2]
        r0, r1, r2 = (k_rot * pin.log3(rot.step().dot(R.T))).tolist()
        m0, m1, m2 = c.moment_world.tolist()
        # [F_c + F_push + f; K_r log(R_t Rᵀ) + m − D_r ω]: the wrench on the flange in W with
        # the rotational damping's B q̇ part (D_r J_ωᵀ J_ω q̇ = J_ωᵀ D_r ω)
        w = np.array([
            fr0 + F0, fr1 + F1, fr2 + F2,
            m0 + r0 - d_rot * o0, m1 + r1 - d_rot * o1, m2 + r2 - d_rot * o2,
        ])  # fmt: skip
        rhs = J.T.dot(w) - (data.nle - data.g) - d_joint * dq  # τ + Jᵀw − h − B q̇ (τ's g and g)
        J_w = J[3:]
        A = data.M + A_joint + (dt * d_rot) * J_w.T.dot(J_w)  # M's upper triangle, all dposv reads
        if th > 0.0 and len(c.springs):
            a, k_c, k_s = _spring_rows(c.springs, x, J, dt, th)
            A += (a.T * k_c).dot(a)
            rhs -= a.T.dot(k_s * a.dot(dq))
        _, ddq, info = lapack.dposv(A, rhs)
        if info != 0:  # not positive definite: cannot happen with M ≻ 0 and k, c ≥ 0
            A[il] = A.T[il]
            ddq = np.linalg.solve(A, rhs)
        dq = dq + dt * ddq
        q = pin.integrate(model, q, dt * dq)
        mode = ctrl.ds.mode
        if penetrating and mode == "leave":
            penetrating = False
        elif penetrating and mode != "approach" and ctrl.contacted:
            # out of the approach, in contact, the knife sinks into the tissue; the
            # penetration ends when it first stops sinking
            if v0 * n0 + v1 * n1 + v2 * n2 >= STALL_M_S:
                sunk = True
            elif sunk:
                penetrating = False
        if penetrating:
            peak_approach = max(peak_approach, fr2)
        if mode == "cut":
            cut_fz.append(fr2)
        if k % params.trace_every == 0:
            tr["t"].append(t)
            tr["x"].append(x.copy())
            tr["f"].append(f_r.copy())
            tr["s"].append(s)
            tr["l1"].append(ctrl.last.get("lambda1", 0.0))
            tr["m"].append(MODES.index(mode))
        fn = math.sqrt(fr0 * fr0 + fr1 * fr1 + fr2 * fr2)
        if fn > params.force_limit_n:
            stop = f"protective stop: |F| = {fn:.1f} N at t = {t:.2f} s"
            break
        if ctrl.ds.done:
            break
        if ctrl.stall_s > STUCK_S:
            stop = f"stuck in {mode} at t = {t:.2f} s"
            break
    wall = time.perf_counter() - t0
    steps = k + 1
    if not stop and not ctrl.ds.done:
        stop = f"not done after {params.t_max_s:g} s (mode {ctrl.ds.mode})"
    return TorqueRun(
        np.array(tr["t"]), np.array(tr["x"]), np.array(tr["f"]), np.array(tr["s"]),
        np.array(tr["l1"]), np.array(tr["m"], dtype=np.int8),
        run_figures(ctrl, steps, dt, wall, stop, peak_approach, cut_fz, (s_min, s_max), inj_max),
    )  # fmt: skip


def run_figures(
    ctrl: VicController,
    steps: int,
    dt: float,
    wall: float,
    stop: str,
    peak_approach: float,
    cut_fz: list[float],
    tank_range: tuple[float, float],
    inj_max: float,
) -> dict[str, Any]:
    """The run's figures (see :class:`TorqueRun`)."""
    cf = np.array(cut_fz) if cut_fz else np.zeros(1)
    return {
        "steps": steps,
        "sim_time_s": steps * dt,
        "wall_s": wall,
        "real_time_factor": steps * dt / wall if wall > 0 else float("inf"),
        "stop_reason": stop,
        "peak_approach_force_n": peak_approach,
        "cut_force_mean_n": float(cf.mean()),
        "cut_force_std_n": float(cf.std()),
        "cut_force_peak_n": float(cf.max()),
        "tank_min_j": float(tank_range[0]),
        "tank_max_j": float(tank_range[1]),
        "tank_s0_j": float(ctrl.tank.s0),
        "tank_limit_j": float(ctrl.tank.s_max),
        "energy_injected_max_j": inj_max,
        "passive": bool(inj_max <= ctrl.tank.s0 * 1.001 + 1e-9),
        "disturbances": len(ctrl.ds.disturbances),
        "return_error_mm": [1e3 * e for e in ctrl.ds.return_errors],
    }
