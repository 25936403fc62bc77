"""Press, push, slice: the three hybrid control laws of Mu, Xue & Jia, on the simulated arm.

The knife keeps the skill's start orientation R₀ throughout (the paper's
constant orientation); it starts with the middle of its edge above the
block's first end (along û), its lowest point 10 mm above the block. At
50 Hz, with f the sensor's vertical force in W (the environment pushing up):

1. Press — position control: the flange descends at ``press_speed_m_s`` until
   ``f ≥ contact_n`` (the edge on the object).
2. Push — force control of the normal force: the vertical step z (up > 0)
   solves ``D_f z / Δt = f(z) − f_d`` (the force loop as a damper D_f against
   the force error), until the board's force reaches ``board_n`` (the edge on
   the board).
3. Slice — the contact point moved along the board at ``slice_speed_m_s``
   along û while the same law holds f at f_d, until the edge has passed the
   block's far end (travel: the block's length, half the edge's and 5 mm).
4. Lift — position control up 30 mm.

The force loop is integrated like the implicit admittance
(:mod:`cutpipe.sim.stability`): ``f(z)`` is the force at the step's end, the
tissue's part continued along its springs' vertical stiffness ``k_t = Σ k_i
n_{i,z}²`` and the board's unilateral spring solved exactly,

    z = (f_t − f_d) / (D_f/Δt + k_t)                     off the board,
    z = (f_t + k p₀ − f_d) / (D_f/Δt + k_t + k + c/Δt)   on it (p₀ the tip's penetration),

so that the loop's amplification along a spring is ``D_f/Δt / (D_f/Δt + k)`` ∈
(0, 1) for any board stiffness: f settles on f_d without ringing. The arm
follows each commanded pose by one resolved-rate step
``Δθ = J⁻¹ [p_cmd − p; log(R₀ Rᵀ)]`` within the joint limits.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactStep
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import RATE_HZ
from cutpipe.sim.registry import RunContext
from cutpipe.sim.trace import RunTrace, make_trace

__all__ = ["PHASES", "force_step", "run_pps"]

Array = NDArray[np.float64]

#: Phase codes of the trace.
PHASES = {"press": 1, "push": 2, "slice": 3, "lift": 4}

_MAX_S = 60.0
_LIFT_M = 0.03


def force_step(
    c: ContactStep, f_d: float, damping: float, k: float, cb: float, p0: float, dt: float
) -> float:
    """The vertical step z (m, up > 0) of the implicit force loop (see the module docstring)."""
    springs = c.springs
    if c.board_row >= 0:
        springs = np.delete(springs, c.board_row, axis=0)
    k_t = float(np.sum(springs[:, 0] * springs[:, 7] ** 2)) if len(springs) else 0.0
    f_t = float(c.force_world[2]) - c.plate_fn
    z0 = (f_t - f_d) / (damping / dt + k_t)
    if p0 - z0 <= 0.0:
        return z0
    z1 = (f_t + k * p0 - f_d) / (damping / dt + k_t + k + cb / dt)
    return z1 if k * (p0 - z1) - cb / dt * z1 >= 0.0 else z0


def _start(ctx: RunContext) -> pin.SE3:
    """The start pose: R₀, the edge's middle above the block's first end, 10 mm above it."""
    box, R0 = ctx.contact.box, ctx.ref.R_world_flange[0]
    e0 = ctx.contact.blade.points @ R0.T
    loc = box.local(e0 + np.array([*box.centre_xy, 0.0]))
    u0 = box.u_range[0]
    du = u0 - 0.5 * (float(loc[:, 0].min()) + float(loc[:, 0].max()))
    dw = -float(loc[:, 1].mean())
    p = box.world_dir(np.array([du, dw, 0.0]))
    p[:2] += box.centre_xy
    p[2] = box.z_top + 0.01 - float(e0[:, 2].min())
    return pin.SE3(R0, p)


def run_pps(ctx: RunContext) -> RunTrace:
    """Press, push, slice and lift on a fresh block (the registry's ``press-push-slice``)."""
    g, robot, cm = ctx.params.pps, ctx.robot, ctx.contact
    dt = 1.0 / RATE_HZ
    X0 = _start(ctx)
    res = robot.ik(X0, ctx.q0)
    if not res.converged:
        p = X0.translation
        raise SimulationError(
            f"{ctx.label}: the start pose above the block (flange at ({p[0]:.3f}, {p[1]:.3f}, "
            f"{p[2]:.3f}) m in W) is {res.err_m * 1e3:.0f} mm out of reach"
        )
    q = res.q
    R0 = X0.rotation
    u_hat = cm.box.world_dir(np.array([1.0, 0.0, 0.0]))
    e_u = (cm.blade.points @ R0.T) @ u_hat
    travel = (cm.box.u_range[1] - cm.box.u_range[0]) + 0.5 * float(np.ptp(e_u)) + 0.005
    lo_v, hi_v = -robot.vmax, robot.vmax
    phase, u_start, z_lift = "press", 0.0, 0.0
    poses, q_rec, X_rec, c_rec, hit_rec, ph = [], [], [], [], [], []
    stop = ""
    for k in range(int(_MAX_S / dt)):
        X, J_w, _ = robot.kinematics(q)
        R, p = X.rotation, X.translation
        c = cm.step(R, p, dt)
        if k == 0:
            poses.append(X0)
        q_rec.append(q.copy())
        X_rec.append(X)
        c_rec.append(c)
        ph.append(PHASES[phase])
        fz = float(c.force_world[2])
        if float(np.sqrt(c.force_world @ c.force_world)) > ctx.params.force_limit_n:
            stop = f"protective stop at step {k} (t={k * dt:.2f} s): contact force {fz:.0f} N"
            hit_rec.append(False)
            break
        if phase == "press" and fz >= g.contact_n:
            phase = "push"
        elif phase == "push" and c.plate_fn >= g.board_n:
            phase, u_start = "slice", float(p @ u_hat)
        elif phase == "slice" and float(p @ u_hat) - u_start >= travel:
            phase, z_lift = "lift", float(p[2]) + _LIFT_M
        elif phase == "lift" and float(p[2]) >= z_lift:
            hit_rec.append(False)
            break
        if phase in ("press", "lift"):
            dz = g.press_speed_m_s * dt * (-1.0 if phase == "press" else 1.0)
        else:
            tip = cm.board_point(R, p)
            p0 = cm.plate.z - float(tip[2])
            dz = force_step(c, g.force_n, g.force_damping_n_s_m, cm.plate.k, cm.plate.c, p0, dt)
        step = np.array([0.0, 0.0, dz])
        if phase == "slice":
            step += g.slice_speed_m_s * dt * u_hat
        X_cmd = pin.SE3(R0, p + step)
        poses.append(X_cmd)
        err = np.concatenate([step, pin.log3(R0 @ R.T)])
        dq = np.linalg.solve(J_w, err) / dt
        v = np.clip(dq, lo_v, hi_v)
        hit_rec.append(bool((v != dq).any()))
        q = np.clip(q + v * dt, robot.lower, robot.upper)
    else:
        stop = f"did not finish in {_MAX_S:.0f} s (phase {phase})"
    n = len(X_rec)
    t = np.arange(n, dtype=np.float64) * dt
    return make_trace(
        t,
        poses[:n],
        q_rec,
        X_rec,
        [0.0] * n,
        c_rec,
        hit_rec[:n],
        [0.0] * n,
        stop,
        np.zeros((n, 6)),
        ph,
        cm.energy,
    )
