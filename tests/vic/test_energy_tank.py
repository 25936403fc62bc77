"""The energy tank keeps the controller passive; without it the same run injects energy."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.energy_tank import EnergyTank, alpha


def _run(enabled: bool) -> tuple[float, list[float], float]:
    """A 2 kg point mass driven by a DS towards x* = 0.5 m against a 20 N resistance."""
    tank = EnergyTank(s_max=2.0, theta=1.5, s0=1.5, enabled=enabled)
    x, v, m, dt = np.zeros(3), np.zeros(3), 2.0, 1e-3
    e1 = np.array([1.0, 0.0, 0.0])
    injected, peak, levels = 0.0, 0.0, []
    for k in range(6000):
        f_r = -2.0 * (x - np.array([0.5, 0.0, 0.0]))
        f_n = np.array([0.0, 0.0, -0.01])
        lam1 = 100.0 + 60.0 * np.sin(0.003 * k) ** 2  # a force-fed damping, time varying
        D = np.diag([lam1, 80.0, 80.0])
        D_c = np.diag([100.0, 80.0, 80.0])
        st = tank.step(v, D, D_c, f_r, f_n, lam1 - 100.0, e1, dt)
        f_e = -20.0 * np.tanh(v / 0.01)  # the tissue resists motion
        injected += dt * st.power_in
        peak = max(peak, injected)
        levels.append(st.s)
        v = v + dt * (st.force + f_e) / m
        x = x + dt * v
    return peak, levels, float(x[0])


def test_with_the_tank_the_controller_never_injects_more_than_the_tank_held() -> None:
    peak, levels, x_end = _run(True)
    assert peak <= 1.5 * (1 + 1e-9)
    assert min(levels) >= 0.0 and max(levels) <= 2.0 + 1e-9
    assert x_end > 0.0  # it moved, drawing on the tank


def test_switching_the_tank_off_makes_the_run_inject_energy() -> None:
    peak, _levels, _x = _run(False)
    assert peak > 1.5  # the check above fails without the tank


@pytest.mark.parametrize(("s", "a"), [(0.0, 1.0), (0.5, 1.0), (1.25, 0.5), (2.0, 0.0), (3.0, 0.0)])
def test_alpha_is_eq_27(s: float, a: float) -> None:
    assert alpha(s, 2.0, 1.5) == pytest.approx(a, abs=1e-12)
