"""The 50 Hz loop of docs/method.md §6: inverse velocity, drift compensation, joint admittance.

Per step k (Δt = 1/50 s), with the wrench F_fb measured at the pose the step
starts from:

1. ``θ̇_opt = J#_M V_d[k]``, ``J#_M = M⁻¹ Jᵀ (J M⁻¹ Jᵀ + λ I)⁻¹`` with J the
   W-aligned Jacobian and M the joint inertia (crba) at θ_r, λ = 1e-10 (only
   felt at singularities: for an invertible square J, J#_M = J⁻¹ whatever M).
2. ``θ̇_r = θ̇_opt + J#_M k_d e``, ``e = log6(X_r⁻¹ X_d[k])`` (a twist in the
   axes of X_r, turned into W axes at the flange origin); the paper's gain is
   implicit (1/s), here ``[simulate] drift_gain``.
3. Joint limits: ``θ̇_r`` clipped to the velocity limits, then so that θ_r
   stays within the position limits; ``θ_r ← θ_r + θ̇_r Δt``.
4. IVAC: ``θ̇_m = θ̇_r + (Jᵀ D J)⁻¹ [Jᵀ (F_fb − F_ff) − Jᵀ K J (θ_m − θ_r)]``,
   J the Jacobian in E at θ_m (the wrench's frame), ``K = Γ K_skill``,
   ``D = 2 √(K M_c)`` per axis; clipped to the limits like θ̇_r;
   ``θ_m ← θ_m + θ̇_m Δt``: explicit, the force F_fb at the step's start
   (``update="explicit"``), or implicit (the default): backward Euler, the
   force at the step's end, the board's unilateral spring solved exactly
   (:mod:`cutpipe.sim.stability`, which derives both schemes' bounds) at the
   edge's lowest sample, and solved again at the sample that ends lowest when
   the step tilts another one below it (an edge lying flat on the board).
   Position control: ``θ_m = θ_r``.
5. The arm is rigid and follows θ_m exactly: the knife moves to FK(θ_m) and the
   contact model gives the next F_fb.

A run stops (protective stop, not an error) when the contact force exceeds
``force_limit_n``. It diverges (:class:`SimulationError`) on a non-finite value,
an admittance deviation beyond ``max_deviation_m``, a joint speed held at its
limit for 5 steps in a row, or when the contact's springs (tissue, pre-slip,
plate) are too stiff for the explicit admittance (:func:`contact_rho`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactModel, ContactStep
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.registry import RunContext
from cutpipe.sim.robot import Robot
from cutpipe.sim.setup import Reference
from cutpipe.sim.stability import contact_rho as _rho
from cutpipe.sim.stability import implicit_step, lever_rows
from cutpipe.sim.trace import RunTrace, make_trace

__all__ = [
    "Admittance",
    "RunTrace",
    "contact_rho",
    "run_controller",
    "run_ivac",
    "run_position",
    "weighted_pinv",
]

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LOCAL = pin.ReferenceFrame.LOCAL
_SATURATED_STEPS = 5


@dataclass(frozen=True, eq=False)
class Admittance:
    """Per-axis (x, y, z, rx, ry, rz of E) stiffness K = Γ K_skill and damping D = 2√(K M_c)."""

    K: Array
    D: Array

    @classmethod
    def from_skill(cls, M: Array, K: Array, Gamma: Array) -> Admittance:
        k = np.asarray(Gamma, dtype=np.float64) * np.asarray(K, dtype=np.float64)
        return cls(k, 2.0 * np.sqrt(k * np.asarray(M, dtype=np.float64)))


def weighted_pinv(J: Array, M: Array, damping: float = 0.0) -> Array:
    """``J#_M = M⁻¹ Jᵀ (J M⁻¹ Jᵀ + damping I)⁻¹``, shape (n, m): the joint rates of least
    kinetic energy ``θ̇ᵀ M θ̇`` that give the task velocity (a right inverse of J)."""
    MiJt = np.linalg.solve(M, J.T)
    out: Array = MiJt @ np.linalg.inv(J @ MiJt + damping * np.eye(J.shape[0]))
    return out


class _Limits:
    """Clip joint rates to the velocity limits and to what keeps θ within the position limits."""

    def __init__(self, robot: Robot, dt: float) -> None:
        self.lo_v, self.hi_v = -robot.vmax, robot.vmax
        self.lower, self.upper, self.dt = robot.lower, robot.upper, dt

    def __call__(self, q: Array, dq: Array) -> tuple[Array, bool]:
        lo = np.maximum(self.lo_v, (self.lower - q) / self.dt)
        hi = np.minimum(self.hi_v, (self.upper - q) / self.dt)
        v = np.minimum(np.maximum(dq, lo), hi)
        return v, bool((v != dq).any())


def run_controller(
    robot: Robot,
    ref: Reference,
    q0: Array,
    contact: ContactModel,
    adm: Admittance | None,
    drift_gain: float,
    force_limit: float,
    max_deviation: float,
    label: str,
    update: str = "implicit",
    guard: bool = True,
) -> RunTrace:
    """Run the loop over the reference; ``adm`` None is the position baseline.

    ``update`` is the admittance's integration, ``implicit`` or ``explicit``;
    ``guard`` False skips the explicit update's stability check (to watch it diverge).

    Raises
    ------
    SimulationError
        On divergence, naming ``label``, the step, the time and the reason.
    """
    model, data, fid = robot.model, robot.data, robot.fid
    base = robot.T_world_base
    n, dt = len(ref.t), ref.dt
    poses = [ref.pose(k) for k in range(n)]
    limit = _Limits(robot, dt)
    lower_idx = np.tril_indices(robot.nq, -1)
    qr, qm = q0.copy(), q0.copy()
    X_m = robot.fk(qm)
    c = contact.step(X_m.rotation, X_m.translation, dt)
    fb = c.wrench_flange
    q_rec, X_rec, ik_rec, c_rec, hit_rec = [qm.copy()], [X_m], [0.0], [c], [False]
    rho_rec = [0.0]
    stop, saturated = "", 0
    for k in range(n - 1):
        pin.computeJointJacobians(model, data, qr)
        pin.updateFramePlacement(model, data, fid)
        X_r = base * data.oMf[fid]
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        M = pin.crba(model, data, qr)
        M[lower_idx] = M.T[lower_idx]  # pinocchio fills the upper triangle
        Jsharp = weighted_pinv(J, M, 1e-10)
        e = pin.log6(X_r.actInv(poses[k])).vector
        R = X_r.rotation
        e_w = np.concatenate([R @ e[:3], R @ e[3:]])
        ik_err = float(np.sqrt(e[:3] @ e[:3]))
        dqr, hit = limit(qr, Jsharp @ (ref.twist_world[k] + drift_gain * e_w))
        why = ""
        if adm is None:
            qm = qr + dqr * dt
            qr = qm.copy()
        else:
            pin.computeJointJacobians(model, data, qm)
            Je = pin.getFrameJacobian(model, data, fid, _LOCAL)
            dev = Je @ (qm - qr)
            if update == "explicit":
                rhs = Je.T @ (fb - ref.wrench_ff[k] - adm.K * dev)
                dqm = dqr + np.linalg.solve(Je.T @ (adm.D[:, None] * Je), rhs)
            else:
                dqm = _implicit(adm, Je, X_m, dev, dqr, fb - ref.wrench_ff[k], c, contact, dt)
            dqm, hit_m = limit(qm, dqm)
            saturated = saturated + 1 if hit_m else 0
            hit = hit or hit_m
            qr = qr + dqr * dt
            qm = qm + dqm * dt
            gap = float(np.sqrt(dev[:3] @ dev[:3]))
            if gap > max_deviation:
                why = (
                    f"admittance deviation {gap * 1e3:.0f} mm exceeds {max_deviation * 1e3:.0f} mm"
                )
            elif saturated >= _SATURATED_STEPS:
                why = (
                    f"joint speeds at their limits for {saturated} steps in a row "
                    "(the admittance oscillates: plate too stiff for its damping at 50 Hz?)"
                )
        X_m = robot.fk(qm)
        c = contact.step(X_m.rotation, X_m.translation, dt)
        fb = c.wrench_flange
        if not why and not (np.isfinite(qm).all() and np.isfinite(fb).all()):
            why = "a non-finite joint angle or wrench"
        rho = 0.0
        if not why and adm is not None and update == "explicit" and len(c.springs):
            rho = contact_rho(adm, X_m, c.springs, dt)
            why = _unstable(rho, c.springs) if guard else ""
        if why:
            t = ref.t[k + 1]
            raise SimulationError(f"{label}: diverged at step {k + 1} (t={t:.2f} s): {why}")
        q_rec.append(qm.copy())
        X_rec.append(X_m)
        ik_rec.append(ik_err)
        c_rec.append(c)
        hit_rec.append(hit)
        rho_rec.append(rho)
        fmag = float(np.sqrt(c.force_world @ c.force_world))
        if fmag > force_limit:
            t = ref.t[k + 1]
            stop = f"protective stop at step {k + 1} (t={t:.2f} s): contact force {fmag:.0f} N"
            break
    return make_trace(
        ref.t,
        poses,
        q_rec,
        X_rec,
        ik_rec,
        c_rec,
        hit_rec,
        rho_rec,
        stop,
        ref.wrench_ff,
        None,
        contact.energy,
    )


def contact_rho(adm: Admittance, X: pin.SE3, springs: Array, dt: float) -> float:
    """The explicit update's stability index (< 2: stable): :mod:`cutpipe.sim.stability`."""
    return _rho(adm.K, adm.D, X, springs, dt)


def _implicit(
    adm: Admittance,
    Je: Array,
    X: pin.SE3,
    dev: Array,
    dqr: Array,
    f: Array,
    c: ContactStep,
    contact: ContactModel,
    dt: float,
) -> Array:
    """Joint rates of the implicit admittance step (:func:`cutpipe.sim.stability.implicit_step`).

    ``f`` is the measured wrench less the feed-forward; ``c`` the contact at the step's start.
    """
    plate = contact.plate
    tip = contact.board_point(X.rotation, X.translation)
    a_b = lever_rows(X, tip, np.array([0.0, 0.0, 1.0]))[0]
    springs = c.springs
    if c.board_row >= 0:
        springs = np.delete(springs, c.board_row, axis=0)
    S = np.zeros((6, 6))
    if len(springs):
        a = lever_rows(X, springs[:, 2:5], springs[:, 5:8])
        S = a.T @ ((springs[:, 0] + springs[:, 1] / dt)[:, None] * a)
    free = (adm.D / dt + adm.K) * (dt * (Je @ dqr)) + f - c.plate_fn * a_b - adm.K * dev
    p0 = plate.z - float(tip[2])
    x, _ = implicit_step(adm.K, adm.D, free, S, (a_b, plate.k, plate.c, p0), dt)
    # the board acts on the edge's lowest sample: when the step tilts another sample lower
    # (an edge lying flat on the board), solve again against that one
    X_end = X * pin.exp6(pin.Motion(x))
    tip_end = contact.board_point(X_end.rotation, X_end.translation)
    moved = tip_end - (X_end.rotation @ X.rotation.T @ (tip - X.translation) + X_end.translation)
    if float(moved @ moved) > 1e-18:
        tip2 = X.rotation @ X_end.rotation.T @ (tip_end - X_end.translation) + X.translation
        a2 = lever_rows(X, tip2, np.array([0.0, 0.0, 1.0]))[0]
        free2 = free + c.plate_fn * (a_b - a2)
        x, _ = implicit_step(adm.K, adm.D, free2, S, (a2, plate.k, plate.c, plate.z - tip2[2]), dt)
    out: Array = np.asarray(np.linalg.solve(Je, x), dtype=np.float64) / dt
    return out


def _unstable(rho: float, springs: Array) -> str:
    """Why the sampled admittance cannot hold the contact (index ``rho``), or ""."""
    if rho < 2.0:
        return ""
    ks = ", ".join(f"{k:.0f}" for k in springs[:, 0])
    return (
        f"the contact's springs (k = {ks} N/m, plate damping {springs[:, 1].max():.0f} N*s/m) "
        f"are too stiff for the 50 Hz admittance: stability index {rho:.2f} >= 2 "
        "(dt (k + K) m + 2 c m, m the contact point's mobility under the damping D)"
    )


def run_ivac(ctx: RunContext) -> RunTrace:
    """IVAC on the skill's reference (the registry's ``ivac``)."""
    p = ctx.params
    return run_controller(
        ctx.robot,
        ctx.ref,
        ctx.q0,
        ctx.contact,
        ctx.adm,
        p.drift_gain,
        p.force_limit_n,
        p.max_deviation_m,
        ctx.label,
        p.admittance_update,
    )


def run_position(ctx: RunContext) -> RunTrace:
    """The position baseline on the skill's reference (the registry's ``position``)."""
    p = ctx.params
    return run_controller(
        ctx.robot,
        ctx.ref,
        ctx.q0,
        ctx.contact,
        None,
        p.drift_gain,
        p.force_limit_n,
        p.max_deviation_m,
        ctx.label,
    )
