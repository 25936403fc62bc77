"""The 50 Hz loop on hand-made references: tracking, yielding against a plate, divergence."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.contact import ContactModel, TissueBox
from cutpipe.sim.controller import Admittance, run_controller
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.robot import Robot
from cutpipe.sim.setup import Reference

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


def _press(robot: Robot, adm: Admittance | None, k: float = 3000.0) -> tuple[float, float]:
    """Descend 30 mm in 1 s, hold 1 s; the plate is 20 mm above the lowest edge point."""
    z = np.concatenate([0.30 - 0.03 * np.linspace(0, 1, 51), np.full(50, 0.27)])
    ref = _reference(np.column_stack([np.full(101, 0.55), np.full(101, -0.05), z]))
    z_tip = 0.27 - 0.10  # edge 0.10 m below the flange, tool pointing down
    tr = run_controller(
        robot, ref, _start(robot, ref), _contact(z_tip + 0.02, k), adm, 10.0, 1e4, 0.1, "press"
    )
    return float(tr.pos_err_m[-1]), float(tr.plate_fn.max())


def test_the_admittance_yields_against_a_stiff_plate(robot: Robot) -> None:
    err_pos, f_pos = _press(robot, None)
    err_ivac, f_ivac = _press(robot, ADM)
    assert err_pos < 1e-3
    assert f_pos == pytest.approx(3000.0 * 0.02, rel=0.05)
    # IVAC gives way: at rest K x = k (0.02 - x), x = 0.02 k / (k + K)
    x = 0.02 * 3000.0 / 3500.0
    assert err_ivac == pytest.approx(x, rel=0.1)
    assert f_ivac < 1.5 * 500.0 * x
    assert f_ivac < 0.25 * f_pos


def test_a_plate_too_stiff_for_the_admittance_stops_the_run(robot: Robot) -> None:
    with pytest.raises(SimulationError, match=r"press: diverged at step \d+ \(t=.* s\)"):
        _press(robot, ADM, k=1e5)
