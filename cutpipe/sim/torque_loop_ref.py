"""The torque loop as first written: every part of it at every step (the fast loop's reference).

:func:`run_torque_loop_reference` is :func:`cutpipe.sim.torque_loop.run_torque_loop`
before its speed-up (one rate for the controller and the arm, ``aba`` and
``crba`` per step, the contact explicit). It is kept, unchanged, so that the
tests (``tests/vic/test_torque_loop.py``) and ``bench/bench_vic.py`` compare
the fast loop against it in the same run.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.sim.contact import ContactModel
from cutpipe.sim.robot import Robot
from cutpipe.sim.torque_loop import MODES, LoopParams, Push, TorqueRun
from cutpipe.sim.vic_controller import STALL_M_S, STUCK_S, VicController

__all__ = ["run_torque_loop_reference"]

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LOCAL = pin.ReferenceFrame.LOCAL


def run_torque_loop_reference(
    robot: Robot,
    q0: Array,
    R_d: Array,
    contact: ContactModel,
    ctrl: VicController,
    params: LoopParams,
    push: Push | None = None,
) -> TorqueRun:
    """Run one trial until the coupled DS is done, the time is up or the force limit is hit."""
    model, data, fid = robot.model, robot.data, robot.fid
    base = robot.T_world_base
    dt = 1.0 / params.rate_hz
    q, dq = q0.copy(), np.zeros(robot.nq)
    n_max = int(params.t_max_s * params.rate_hz)
    tr: dict[str, list[Any]] = {k: [] for k in ("t", "x", "f", "s", "l1", "m")}
    injected, inj_max, s_min, s_max = 0.0, 0.0, np.inf, -np.inf
    peak_approach, cut_fz, stop = 0.0, [], ""
    penetrating, sunk = True, False  # phase 1: the approach, then the knife sinking in
    push_from: float | None = None
    entered: dict[str, float] = {}  # when the knife first entered each mode, s
    R_t = robot.fk(q0).rotation.copy()  # the target turns to R_d with rot_tau_s
    t0 = time.perf_counter()
    k = 0
    for k in range(n_max):
        t = k * dt
        pin.forwardKinematics(model, data, q, dq)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        X = base * data.oMf[fid]
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        J_e = pin.getFrameJacobian(model, data, fid, _LOCAL)
        twist = J @ dq
        x, v = X.translation, twist[:3]
        c = contact.step(X.rotation, x, dt)
        f_r = c.force_world
        F_c = ctrl.force(x, v, f_r, dt)
        injected += dt * float(v @ F_c)
        inj_max = max(inj_max, injected)
        s = ctrl.tank.s
        s_min, s_max = min(s_min, s), max(s_max, s)
        F = F_c.copy()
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
                F = F + push.force_world
        R_t = pin.exp3(min(1.0, dt / params.rot_tau_s) * pin.log3(R_d @ R_t.T)) @ R_t
        tau_rot = params.k_rot * pin.log3(R_t @ X.rotation.T)
        tau = J.T @ np.concatenate([F, tau_rot])
        tau += pin.computeGeneralizedGravity(model, data, q)
        ddq = pin.aba(model, data, q, dq, tau + J_e.T @ c.wrench_flange)
        # the loop's own damping (rotational, joints) implicitly: (M + dt B) Δq̇ = dt (M q̈ − B q̇)
        J_w = J[3:]
        B = params.d_rot * J_w.T @ J_w + params.d_joint * np.eye(robot.nq)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        dq = dq + np.linalg.solve(M + dt * B, dt * (M @ ddq - B @ dq))
        q = pin.integrate(model, q, dt * dq)
        mode = ctrl.ds.mode
        if penetrating and mode == "leave":
            penetrating = False
        elif penetrating and mode != "approach" and ctrl.contacted:
            if float(v @ ctrl.n) >= STALL_M_S:  # n: the surface normal, into the tissue
                sunk = True
            elif sunk:
                penetrating = False
        if penetrating:
            peak_approach = max(peak_approach, float(f_r[2]))
        if mode == "cut":
            cut_fz.append(float(f_r[2]))
        if k % params.trace_every == 0:
            tr["t"].append(t)
            tr["x"].append(x.copy())
            tr["f"].append(f_r.copy())
            tr["s"].append(s)
            tr["l1"].append(ctrl.last.get("lambda1", 0.0))
            tr["m"].append(MODES.index(mode))
        if float(np.linalg.norm(f_r)) > params.force_limit_n:
            stop = f"protective stop: |F| = {np.linalg.norm(f_r):.1f} N at t = {t:.2f} s"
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
    cf = np.array(cut_fz) if cut_fz else np.zeros(1)
    figures = {
        "steps": steps,
        "sim_time_s": steps * dt,
        "wall_s": wall,
        "real_time_factor": steps * dt / wall if wall > 0 else float("inf"),
        "stop_reason": stop,
        "peak_approach_force_n": peak_approach,
        "cut_force_mean_n": float(cf.mean()),
        "cut_force_std_n": float(cf.std()),
        "cut_force_peak_n": float(cf.max()),
        "tank_min_j": float(s_min),
        "tank_max_j": float(s_max),
        "tank_s0_j": float(ctrl.tank.s0),
        "tank_limit_j": float(ctrl.tank.s_max),
        "energy_injected_max_j": inj_max,
        "passive": bool(inj_max <= ctrl.tank.s0 * 1.001 + 1e-9),
        "disturbances": len(ctrl.ds.disturbances),
        "return_error_mm": [1e3 * e for e in ctrl.ds.return_errors],
    }
    return TorqueRun(
        np.array(tr["t"]), np.array(tr["x"]), np.array(tr["f"]), np.array(tr["s"]),
        np.array(tr["l1"]), np.array(tr["m"], dtype=np.int8), figures,
    )  # fmt: skip
