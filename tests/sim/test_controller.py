"""The 50 Hz loop on hand-made references: tracking, yielding against a plate, divergence."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.contact import ContactModel, TissueBox
from cutpipe.sim.controller import Admittance, run_controller
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.metrics import ringing_fraction
from cutpipe.sim.robot import Robot
from cutpipe.sim.setup import Reference
from cutpipe.sim.stability import board_bound

DT = 0.02
R_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # tool z down
EDGE = np.array([[0.02, 0.0, 0.10], [0.14, 0.0, 0.10]])
ADM = Admittance.from_skill(
    np.array([2.0] * 3 + [0.05] * 3), np.array([500.0] * 3 + [20.0] * 3), np.ones(6)
)


def _reference(p: np.ndarray) -> Reference:
    n = len(p)
    tw = np.zeros((n, 6))
    tw[:-1, :3] = np.diff(p, axis=0) / DT
    t = np.arange(n) * DT
    return Reference(
        t, np.linspace(0.99, 0.01, n), p, np.repeat(R_DOWN[None], n, 0), tw, np.zeros((n, 6))
    )


def _start(robot: Robot, ref: Reference) -> np.ndarray:
    res = robot.ik(ref.pose(0), np.array([2.6, -1.3, 1.7, -1.9, -1.57, 0.3]))
    assert res.converged
    return res.q


def _contact(z_plate: float, k: float = 3000.0) -> ContactModel:
    far = TissueBox(np.array([5.0, 5.0]), np.array([1.0, 0.0]), (0.1, 0.05, 0.04), z_plate)
    return ContactModel(EDGE, far, 100.0, 0.5, k, 20.0, 0.0)


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot("ur5e")


def test_a_straight_line_is_tracked_by_both_controllers(robot: Robot) -> None:
    s = np.linspace(0.0, 1.0, 101)[:, None]
    ref = _reference(np.array([0.55, -0.10, 0.30]) + s * [0.0, 0.20, -0.05])
    q0 = _start(robot, ref)
    for adm in (None, ADM):
        tr = run_controller(robot, ref, q0, _contact(-1.0), adm, 10.0, 300.0, 0.1, "line")
        assert len(tr.q_m) == 101
        assert tr.pos_err_m.max() < 2e-4
        assert tr.rot_err_rad.max() < 1e-3
        assert not tr.limit_hit.any()
        assert np.allclose(tr.force_world, 0.0)


def _press(
    robot: Robot,
    adm: Admittance | None,
    k: float = 3000.0,
    update: str = "implicit",
    guard: bool = True,
    c: float = 20.0,
) -> tuple[float, float, np.ndarray]:
    """Descend 30 mm in 1 s, hold 1 s; the plate is 20 mm above the lowest edge point."""
    z = np.concatenate([0.30 - 0.03 * np.linspace(0, 1, 51), np.full(50, 0.27)])
    ref = _reference(np.column_stack([np.full(101, 0.55), np.full(101, -0.05), z]))
    z_tip = 0.27 - 0.10  # edge 0.10 m below the flange, tool pointing down
    far = TissueBox(np.array([5.0, 5.0]), np.array([1.0, 0.0]), (0.1, 0.05, 0.04), z_tip + 0.02)
    cm = ContactModel(EDGE, far, 100.0, 0.5, k, c, 0.0)
    tr = run_controller(
        robot, ref, _start(robot, ref), cm, adm, 10.0, 1e4, 0.1, "press", update, guard
    )
    return float(tr.pos_err_m[-1]), float(tr.plate_fn.max()), tr.plate_fn


@pytest.mark.parametrize("update", ["implicit", "explicit"])
def test_the_admittance_yields_against_a_soft_plate(robot: Robot, update: str) -> None:
    err_pos, f_pos, _ = _press(robot, None)
    err_ivac, f_ivac, _ = _press(robot, ADM, update=update)
    assert err_pos < 1e-3
    assert f_pos == pytest.approx(3000.0 * 0.02, rel=0.05)
    # IVAC gives way: at rest K x = k (0.02 - x), x = 0.02 k / (k + K)
    x = 0.02 * 3000.0 / 3500.0
    assert err_ivac == pytest.approx(x, rel=0.1)
    assert f_ivac < 1.5 * 500.0 * x
    assert f_ivac < 0.25 * f_pos


@pytest.mark.parametrize("k", [1e5, 1e6])
def test_the_implicit_admittance_holds_a_stiff_board(robot: Robot, k: float) -> None:
    err, f_max, fn = _press(robot, ADM, k=k)
    x = 0.02 * k / (k + 500.0)  # at rest: K x = k (0.02 - x)
    assert err == pytest.approx(x, rel=0.02)
    assert fn[-1] == pytest.approx(500.0 * x, rel=0.02)  # the admittance's spring, not k's
    assert f_max < 500.0 * 0.02 * 1.3  # no impact spike: the board is met at the end pose
    hold = fn[-30:]
    assert np.ptp(hold) < 0.01  # settled, no ringing


def test_the_ringing_fraction_of_closed_forms() -> None:
    t = np.arange(200) * DT
    on = np.ones(200, bool)
    trend = 10.0 + 3.0 * t + 0.3 * np.sin(2 * np.pi * 0.5 * t)  # power 0.045 N^2 about the line
    assert ringing_fraction(trend, on, DT) < 0.01  # follows the motion
    nyq = trend + 0.5 * (-1.0) ** np.arange(200)  # rings at 25 Hz: 0.25 N^2
    assert ringing_fraction(nyq, on, DT) > 0.8
    rough = trend + np.random.default_rng(0).normal(0.0, 1.0, 200)  # white roughness, 1 N^2
    assert 0.35 < ringing_fraction(rough, on, DT) < 0.6
    assert ringing_fraction(np.full(200, 5.0), on, DT) == 0.0


def test_the_explicit_bound_predicts_where_the_old_update_diverges(robot: Robot) -> None:
    """Eq. (1) of cutpipe.sim.stability at the pressing pose; the run unguarded on both sides."""
    ref_pose = robot.fk(_start(robot, _reference(np.array([[0.55, -0.05, 0.27]] * 2))))
    tip = ref_pose.rotation @ EDGE[0] + ref_pose.translation
    k_max = board_bound(ADM.K, ADM.D, ref_pose, tip, 0.0, DT, implicit=False)
    assert 2000.0 < k_max < 10000.0
    _, _, below = _press(robot, ADM, k=0.9 * k_max, update="explicit", guard=False, c=0.0)
    swing = np.abs(np.diff(below[-40:]))
    assert swing[-10:].max() < 0.01 * below[-1]  # the step-to-step swing has decayed
    _, _, above = _press(robot, ADM, k=1.1 * k_max, update="explicit", guard=False, c=0.0)
    hold = above[-20:]
    assert hold.min() == 0.0 and hold.max() > 1.5 * below[-1]  # rings at 25 Hz off the board
    # and the spectrum says so: most of the contact force's power above 12.5 Hz
    assert ringing_fraction(above, np.ones(len(above), bool), DT) > 0.5
    assert ringing_fraction(below, np.ones(len(below), bool), DT) < 0.05
    with pytest.raises(SimulationError, match=r"press: diverged at step \d+ .*stability index"):
        _press(robot, ADM, k=1e5, update="explicit")  # the guard names the index


def test_an_edge_rocking_flat_on_the_board_does_not_dig_in(robot: Robot) -> None:
    # the reference holds the edge 10 mm below a 1e5 N/m board and rocks it 1 deg about
    # the axis across the edge: the board's lowest sample switches ends; each step is
    # solved against the sample that ends lowest, so the force stays near K x + the
    # rotational spring's share, far from k times a tilt (1e5 x 2 mm = 200 N)
    from scipy.spatial.transform import Rotation

    n = 120
    p = np.column_stack([np.full(n, 0.55), np.full(n, -0.05), np.full(n, 0.28)])
    ang = np.deg2rad(1.0) * np.sin(2 * np.pi * np.arange(n) * DT / 0.8)
    R = Rotation.from_rotvec(np.outer(ang, [1.0, 0.0, 0.0])).as_matrix() @ R_DOWN
    tw = np.zeros((n, 6))
    tw[:-1, 3] = np.diff(ang) / DT
    ref = Reference(np.arange(n) * DT, np.linspace(0.99, 0.01, n), p, R, tw, np.zeros((n, 6)))
    q0 = _start(robot, ref)
    z_edge = 0.28 - 0.10
    cm = ContactModel(
        EDGE,
        TissueBox(np.array([5.0, 5.0]), np.array([1.0, 0.0]), (0.1, 0.05, 0.04), z_edge + 0.01),
        100.0,
        0.5,
        1e5,
        0.0,
        0.0,
    )
    tr = run_controller(robot, ref, q0, cm, ADM, 10.0, 1e4, 0.1, "rock")
    assert len(tr.q_m) == n
    assert tr.plate_fn[20:].max() < 20.0
    assert tr.plate_fn[20:].min() > 2.0
