"""The coupled DS returns the knife to the point of a disturbance and completes the cut."""

from __future__ import annotations

import numpy as np

from cutpipe.vic.coupled import CoupledDS


def _linear(gain: float):
    return lambda x, att: -gain * (x - att)


def _run(push_at: float | None, push: np.ndarray) -> tuple[CoupledDS, list[str], np.ndarray]:
    ds = CoupledDS(
        _linear(2.0),
        _linear(3.0),
        _linear(2.0),
        cut_start=np.array([0.0, -0.05, 0.0]),
        cut_end=np.array([0.0, 0.05, 0.0]),
        leave_end=np.array([0.0, 0.06, 0.08]),
        cut_dir=np.array([0.0, 1.0, 0.0]),
    )
    x, dt, modes, path = np.array([0.0, -0.06, 0.1]), 0.001, [], []
    pushed_since = None
    for k in range(20000):
        v = ds.step(x, dt)
        if push_at is not None and ds.mode == "cut" and x[1] > push_at and pushed_since is None:
            pushed_since = k
        if pushed_since is not None and k - pushed_since < 100:  # a 0.1 s push overrides the DS
            v = push / 0.1
        x = x + dt * v
        if not modes or modes[-1] != ds.mode:
            modes.append(ds.mode)
        path.append(x.copy())
        if ds.done:
            break
    return ds, modes, np.array(path)


def test_without_disturbance_the_modes_run_approach_cut_leave() -> None:
    ds, modes, _ = _run(None, np.zeros(3))
    assert modes == ["approach", "cut", "leave"] and ds.done
    assert not ds.disturbances


def test_a_push_mid_cut_returns_to_the_point_of_disturbance_and_the_cut_completes() -> None:
    ds, modes, path = _run(0.0, np.array([0.0, -0.01, 0.015]))  # up and back by 18 mm
    assert modes == ["approach", "cut", "return", "cut", "leave"] and ds.done
    (xi_d,) = ds.disturbances
    assert abs(xi_d[1]) < 0.002  # the point of disturbance is where the push began
    assert ds.return_errors and max(ds.return_errors) <= 0.002
    # after the return the knife passes the point of disturbance at cut depth
    assert np.min(np.linalg.norm(path - xi_d, axis=1)) < 0.0011


def test_a_push_forward_and_up_returns_to_where_the_knife_left_the_cut() -> None:
    # a push along the cut and up: the moving attractor runs forward with the knife until
    # the rise reaches phi; the point of disturbance is where the knife left the cut
    ds, modes, path = _run(0.0, np.array([0.0, 0.02, 0.01]))  # forward 20 mm, up 10 mm
    assert modes == ["approach", "cut", "return", "cut", "leave"] and ds.done
    (xi_d,) = ds.disturbances
    pushed_at = path[np.argmax(path[:, 1] > 0.0)]
    assert np.linalg.norm(xi_d - pushed_at) < 0.002  # where the push began (was 8 mm ahead)
    assert ds.return_errors and max(ds.return_errors) <= 0.002


def test_while_awaiting_contact_the_approach_does_not_end_at_the_target() -> None:
    ds = CoupledDS(
        _linear(2.0), _linear(3.0), _linear(2.0), np.zeros(3), np.array([0.0, 0.1, 0.0]),
        np.array([0.0, 0.1, 0.1]), np.array([0.0, 1.0, 0.0]), await_contact=True,
    )  # fmt: skip
    ds.step(np.array([0.0, 0.0, 0.001]), 0.001)
    assert ds.mode == "approach"
    ds.await_contact = False
    ds.step(np.array([0.0, 0.0, 0.001]), 0.001)
    assert ds.mode == "cut"


def test_a_rise_ds1_commands_is_no_disturbance_but_the_same_rise_pushed_is() -> None:
    """DS1 whose attractor is 20 mm above the cut: the knife rising as DS1 commands stays in
    the cut (the moving attractor moves with the command); the same rise without DS1's
    command (a push, DS1 level) is a disturbance once it exceeds φ."""
    end = np.array([0.0, 0.05, 0.02])
    for level, expect in ((False, "cut"), (True, "return")):
        ds = CoupledDS(
            _linear(2.0), _linear(3.0), _linear(2.0), np.zeros(3), end, end, np.array([0, 1.0, 0])
        )
        ds.mode, ds.xi_m, x, dt = "cut", np.zeros(3), np.zeros(3), 0.001
        for _ in range(600):
            v = ds.step(x, dt)
            if level:
                ds.command = ds.command * np.array([1.0, 1.0, 0.0])  # DS1 commands no rise
            x = x + dt * np.array([0.0, v[1], 0.02])  # the knife rises at 20 mm/s
        assert x[2] > 2 * ds.params.phi_m and ds.mode == expect
