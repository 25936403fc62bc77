"""The arm model: FK against the published DH table, Jacobians against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cutpipe.sim.controller import weighted_pinv
from cutpipe.sim.robot import Robot

# UR5e, Universal Robots' DH table (standard DH): the URDF must reproduce it.
D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)


def _dh(q: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    for i in range(6):
        c, s, ca, sa = np.cos(q[i]), np.sin(q[i]), np.cos(ALPHA[i]), np.sin(ALPHA[i])
        T = T @ np.array(
            [
                [c, -s * ca, s * sa, A[i] * c],
                [s, c * ca, -c * sa, A[i] * s],
                [0, sa, ca, D[i]],
                [0, 0, 0, 1],
            ]
        )
    return T


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot("ur5e")


QS = np.random.default_rng(7).uniform(-2.5, 2.5, size=(5, 6))


@pytest.mark.parametrize("q", QS)
def test_ur5e_forward_kinematics_matches_the_dh_table(robot: Robot, q: np.ndarray) -> None:
    assert robot.fk(q).homogeneous == pytest.approx(_dh(q), abs=1e-8)


@pytest.mark.parametrize("q", QS)
def test_jacobians_match_finite_differences_of_fk(robot: Robot, q: np.ndarray) -> None:
    X, J_w, J_e = robot.kinematics(q)
    h = 1e-6
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        Xp, Xm = robot.fk(q + dq), robot.fk(q - dq)
        v = (Xp.translation - Xm.translation) / (2 * h)
        w = pin.log3(Xp.rotation @ Xm.rotation.T) / (2 * h)
        assert J_w[:, j] == pytest.approx(np.concatenate([v, w]), abs=1e-6)
    R = X.rotation
    assert J_e == pytest.approx(np.vstack([R.T @ J_w[:3], R.T @ J_w[3:]]), abs=1e-9)


@pytest.mark.parametrize("q", QS)
def test_inertia_is_symmetric_positive_definite(robot: Robot, q: np.ndarray) -> None:
    M = robot.inertia(q)
    assert M == pytest.approx(M.T)
    assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("q", QS)
def test_inertia_weighted_pseudo_inverse_is_a_right_inverse(robot: Robot, q: np.ndarray) -> None:
    J, M = robot.jacobian_world(q), robot.inertia(q)
    assert J @ weighted_pinv(J, M) == pytest.approx(np.eye(6), abs=1e-6)
    # a 3-row task (position only) leaves freedom: J#_M picks the least kinetic energy
    Jp = J[:3]
    v = np.array([0.1, -0.2, 0.05])
    dq = weighted_pinv(Jp, M) @ v
    assert Jp @ dq == pytest.approx(v, abs=1e-9)
    null = np.linalg.svd(Jp)[2][3:]
    for n in null:
        other = dq + 0.01 * n
        assert other @ M @ other > dq @ M @ dq


def test_ik_reaches_a_pose_of_the_workspace(robot: Robot) -> None:
    q_true = np.array([2.6, -1.3, 1.7, -1.9, -1.57, 0.3])
    target = robot.fk(q_true)
    res = robot.ik(target, np.array([2.5, -1.5, 1.5, -1.5, -1.5, 0.0]))
    assert res.converged
    assert robot.fk(res.q).homogeneous == pytest.approx(target.homogeneous, abs=1e-6)


def test_ik_reports_how_far_an_unreachable_pose_is(robot: Robot) -> None:
    target = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.3]))
    res = robot.ik(target, robot.seeds(target.translation)[0])
    assert not res.converged
    assert res.err_m > 0.9  # the UR5e reaches about 0.9 m
