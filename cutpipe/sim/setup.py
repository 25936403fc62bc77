"""The scene of a simulation: the skill's reference at 50 Hz, the tissue's place, the robot's.

- Reference: the skill's DMP rolled out on the 50 Hz grid over its τ, with
  the desired twist ``V_d[k] = [(x_{k+1} − x_k) / Δt; log_q(q_{k+1} ⊗
  conj(q_k)) / Δt]`` (flange origin, W axes: the DMP's own velocity ``v / τ``)
  and the feed-forward wrench ``F_ff`` (E) at each step's phase.
- Plate: at offset 0 its surface is at the lowest point the knife's edge
  reaches along the reference (the skill cuts down to the plate, as in the
  paper's foam test); the block sits on it and moves with it.
- Block: its footprint is centred on the part of the reference's edge path
  below the block's top, ``û`` along the edge's horizontal direction at the
  deepest point.
- Robot: its base at the origin of W (W is the demos' robot base), or at
  ``[simulate] base_xyz_m``, or, when W's origin cannot reach the skill,
  shifted towards the workspace; the start configuration by IK (several
  seeds, the elbow-up solution) and every reference pose checked by IK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.core.frames import matrix_from_quat, quat_conj, quat_mul, rotvec_from_quat
from cutpipe.learn.skill import load_skill
from cutpipe.sim.edge import Blade
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import RATE_HZ, SimParams
from cutpipe.sim.robot import Robot
from cutpipe.sim.tissue import TissueBox

__all__ = ["Reference", "blade_of", "nominal_box", "place_robot", "reference_from_skill"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Reference:
    """The skill at the control rate: N steps of Δt.

    Attributes
    ----------
    t : (N,) s; s : (N,) phase
    p_world : (N, 3) m; R_world_flange : (N, 3, 3)
    twist_world : (N, 6) m/s and rad/s (flange origin, W axes); last row 0
    wrench_ff : (N, 6) N, N·m in E
    """

    t: Array
    s: Array
    p_world: Array
    R_world_flange: Array
    twist_world: Array
    wrench_ff: Array

    @property
    def dt(self) -> float:
        return 1.0 / RATE_HZ

    def pose(self, k: int) -> pin.SE3:
        return pin.SE3(self.R_world_flange[k], self.p_world[k])


def reference_from_skill(art: Artifact) -> Reference:
    """Roll the skill of ``art`` out at :data:`RATE_HZ` over its learned τ."""
    skill = load_skill(art)
    n = max(2, int(round(skill.dmp.tau_ * RATE_HZ)) + 1)
    tau = (n - 1) / RATE_HZ
    r = skill.rollout(tau=tau, n_steps=n)
    dt = 1.0 / RATE_HZ
    tw = np.zeros((n, 6))
    tw[:-1, :3] = np.diff(r.x_world, axis=0) / dt
    tw[:-1, 3:] = rotvec_from_quat(quat_mul(r.quat_wxyz[1:], quat_conj(r.quat_wxyz[:-1]))) / dt
    R = matrix_from_quat(r.quat_wxyz)
    return Reference(r.t, r.s, r.x_world, R, tw, r.wrench)


def _edge_path(ref: Reference, edge_flange: Array) -> Array:
    """Edge end points along the reference, shape (N, 2, 3), m in W."""
    out: Array = np.einsum("nij,kj->nki", ref.R_world_flange, edge_flange) + ref.p_world[:, None]
    return out


def blade_of(params: SimParams) -> Blade:
    """The fitted blade of the parameters (:mod:`cutpipe.sim.edge`)."""
    e, g = params.edge_profile_m, params.spine_profile_m
    return Blade.fit(
        np.array(params.knife_edge_m),
        None if e is None else np.array(e),
        params.edge_degree,
        None if g is None else np.array(g),
        params.spine_degree,
    )


def nominal_box(ref: Reference, params: SimParams) -> TissueBox:
    """The block at plate offset 0 (see the module docstring)."""
    edge = blade_of(params).points
    path = _edge_path(ref, edge)
    k_low, i_low = np.unravel_index(int(np.argmin(path[..., 2])), path.shape[:2])
    z_plate = float(path[k_low, i_low, 2])
    axis = path[k_low, -1, :2] - path[k_low, 0, :2]
    if np.linalg.norm(axis) < 1e-6:  # edge vertical: along the motion instead
        axis = ref.twist_world[k_low, :2]
    if np.linalg.norm(axis) < 1e-9:
        axis = np.array([1.0, 0.0])
    axis = axis / np.linalg.norm(axis)
    mid = path[k_low].mean(axis=0)[:2]
    contour = None if params.tissue_contour_m is None else np.array(params.tissue_contour_m)
    box = TissueBox(mid, axis, params.tissue_size_m, z_plate, contour)
    loc = box.local(path.reshape(-1, 3))
    below = loc[:, 2] < box.z_top
    if np.any(below):
        u = loc[below, 0]
        shift = 0.5 * (float(u.min()) + float(u.max()))
        mid = mid + shift * axis
    return TissueBox(mid, axis, params.tissue_size_m, z_plate, contour)


def _best_start(robot: Robot, X0: pin.SE3) -> tuple[Array | None, float]:
    """Elbow-up IK solution for the start pose (or None) and the smallest error, m."""
    best: Array | None = None
    best_key = -np.inf
    err = np.inf
    for seed in robot.seeds(X0.translation):
        res = robot.ik(X0, seed)
        err = min(err, res.err_m)
        if not res.converged or robot.limit_margin(res.q) < 0.05:
            continue
        pin.forwardKinematics(robot.model, robot.data, res.q)
        elbow_z = float(robot.data.oMi[min(3, robot.nq)].translation[2])
        key = elbow_z + 0.01 * robot.limit_margin(res.q)
        if key > best_key:
            best, best_key = res.q, key
    return best, err


def _sweep(robot: Robot, ref: Reference, q0: Array) -> tuple[int, float] | None:
    """First reference step the arm cannot reach from ``q0`` onwards, and by how much (m)."""
    q = q0
    for k in range(len(ref.t)):
        res = robot.ik(ref.pose(k), q, iters=50)
        if not res.converged:
            return k, res.err_m
        q = res.q
    return None


def place_robot(ref: Reference, params: SimParams, where: str) -> tuple[Robot, Array]:
    """The robot, placed so it reaches every reference pose, and its start angles (rad).

    Raises
    ------
    SimulationError
        When no placement reaches: names the pose (step, time, position) and how far.
    """
    if params.base_xyz_m is not None:
        candidates = [np.array(params.base_xyz_m)]
    else:
        centre = ref.p_world.mean(axis=0)
        horiz = np.array([centre[0], centre[1], 0.0])
        dist = float(np.linalg.norm(horiz))
        shifted = horiz - 0.45 * horiz / dist if dist > 1e-9 else horiz
        candidates = [np.zeros(3), shifted]
    failure = ""
    for base in candidates:
        robot = Robot(params.robot, base)
        q0, err = _best_start(robot, ref.pose(0))
        at = f"base at ({base[0]:.3f}, {base[1]:.3f}, {base[2]:.3f}) m"
        if q0 is None:
            p = ref.p_world[0]
            failure = (
                f"the start pose (t=0.00 s, flange at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m "
                f"in W) is {err * 1e3:.0f} mm out of reach ({at})"
            )
            continue
        miss = _sweep(robot, ref, q0)
        if miss is None:
            return robot, q0
        k, e = miss
        p = ref.p_world[k]
        failure = (
            f"the pose at step {k} (t={ref.t[k]:.2f} s, flange at ({p[0]:.3f}, {p[1]:.3f}, "
            f"{p[2]:.3f}) m in W) is {e * 1e3:.0f} mm out of reach ({at})"
        )
    raise SimulationError(f"{where}: the {params.robot} cannot follow the skill: {failure}")
