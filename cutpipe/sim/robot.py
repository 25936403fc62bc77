"""The simulated arm: a shipped URDF through pinocchio (FK, Jacobians, inertia, limits, IK).

Frames: W is the world (the demos' robot base, z up); the model's base sits
at ``T_world_base`` in W; its last frame ``flange`` is E. Jacobians are 6 x n
with the linear rows first: ``world`` gives the flange origin's velocity and
the angular velocity in W axes (pinocchio's LOCAL_WORLD_ALIGNED), ``flange``
the twist in E axes (LOCAL), the frame the skill's wrench lives in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from cutpipe.robots import ROBOTS, urdf_path
from cutpipe.sim.errors import SimulationError

__all__ = ["IKResult", "Robot", "load_robot"]

Array = NDArray[np.float64]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True)
class IKResult:
    """Joint angles (rad) and the remaining error: position (m) and orientation (rad)."""

    q: Array
    err_m: float
    err_rad: float
    converged: bool


class Robot:
    """A pinocchio model of a 6-joint arm with its base placed in W.

    Parameters
    ----------
    name : str
        A key of :data:`cutpipe.robots.ROBOTS`.
    base_xyz : array, shape (3,), m
        Position of the robot base in W (axes parallel to W).
    """

    def __init__(self, name: str, base_xyz: Array | None = None) -> None:
        if name not in ROBOTS:
            raise SimulationError(f"unknown robot {name!r}; shipped: {', '.join(ROBOTS)}")
        self.name = name
        self.model = pin.buildModelFromUrdf(str(urdf_path(name)))
        self.data = self.model.createData()
        self.fid = self.model.getFrameId("flange")
        self.nq = int(self.model.nq)
        self.lower: Array = np.array(self.model.lowerPositionLimit, dtype=np.float64)
        self.upper: Array = np.array(self.model.upperPositionLimit, dtype=np.float64)
        self.vmax: Array = np.array(self.model.velocityLimit, dtype=np.float64)
        xyz = np.zeros(3) if base_xyz is None else np.asarray(base_xyz, dtype=np.float64)
        self.T_world_base = pin.SE3(np.eye(3), xyz)

    def fk(self, q: Array) -> pin.SE3:
        """``T_world_flange`` at joint angles ``q`` (rad)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.T_world_base * self.data.oMf[self.fid]

    def kinematics(self, q: Array) -> tuple[pin.SE3, Array, Array]:
        """``T_world_flange``, the W-aligned and the E Jacobians (6, n) at ``q``."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, self.fid)
        J_w = pin.getFrameJacobian(self.model, self.data, self.fid, _LWA)
        J_e = pin.getFrameJacobian(self.model, self.data, self.fid, _LOCAL)
        return self.T_world_base * self.data.oMf[self.fid], J_w, J_e

    def jacobian_world(self, q: Array) -> Array:
        """W-aligned geometric Jacobian (6, n): [v_flange_origin; ω] in W per joint rate."""
        return self.kinematics(q)[1]

    def inertia(self, q: Array) -> Array:
        """Joint-space inertia M(q) (n, n), kg·m², symmetric (pinocchio crba)."""
        M = pin.crba(self.model, self.data, q)
        out: Array = np.triu(M) + np.triu(M, 1).T
        return out

    def ik(self, T_world_flange: pin.SE3, q0: Array, iters: int = 200) -> IKResult:
        """Damped least squares IK from ``q0`` (body-frame error ``log6``), within limits."""
        q = np.clip(np.asarray(q0, dtype=np.float64), self.lower, self.upper)
        lam2 = 1e-6
        for _ in range(iters):
            X = self.fk(q)
            err = pin.log6(X.actInv(T_world_flange)).vector
            if np.linalg.norm(err[:3]) < 1e-7 and np.linalg.norm(err[3:]) < 1e-7:
                break
            pin.computeJointJacobians(self.model, self.data, q)
            J = pin.getFrameJacobian(self.model, self.data, self.fid, _LOCAL)
            J = pin.Jlog6(X.actInv(T_world_flange)) @ J
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), err)
            step = np.linalg.norm(dq)
            if step > 0.5:
                dq *= 0.5 / step
            q = np.clip(q + dq, self.lower, self.upper)
        X = self.fk(q)
        err = pin.log6(X.actInv(T_world_flange)).vector
        e_m = float(np.linalg.norm(T_world_flange.translation - X.translation))
        e_rad = float(np.linalg.norm(err[3:]))
        return IKResult(q, e_m, e_rad, e_m < 1e-5 and e_rad < 1e-4)

    def seeds(self, target_xyz: Array) -> list[Array]:
        """Initial guesses for IK: elbow up and down, both shoulder sides, wrist down."""
        p = np.asarray(target_xyz) - self.T_world_base.translation
        yaw = float(np.arctan2(p[1], p[0]))
        out = []
        for q1 in (yaw, yaw + np.pi / 2, yaw - np.pi / 2, yaw + np.pi):
            for q2, q3 in ((-np.pi / 2, np.pi / 2), (-np.pi / 4, -np.pi / 2), (-2.0, 1.5)):
                out.append(np.array([q1, q2, q3, -np.pi / 2, -np.pi / 2, 0.0])[: self.nq])
        return out

    def limit_margin(self, q: Array) -> float:
        """Smallest distance of ``q`` to a position limit, rad."""
        return float(np.min(np.minimum(q - self.lower, self.upper - q)))


def load_robot(name: str, base_xyz: Array | None = None) -> Robot:
    """The shipped robot ``name`` with its base at ``base_xyz`` (m in W)."""
    return Robot(name, base_xyz)
