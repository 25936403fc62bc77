"""The admittance stiffness from the demos' spreads (cutpipe.sim.demo_stiffness, eq. S)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cutpipe.sim.demo_stiffness import demo_stiffness

R_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
Q_DOWN = np.array([0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0])  # wxyz of R_DOWN


def _demos(depth: np.ndarray, force_z_e: np.ndarray) -> tuple[np.ndarray, ...]:
    """L demos of M samples, tool down, at flange heights ``-depth`` with force ``force_z_e``."""
    L, M = depth.shape
    x = np.zeros((L, M, 3))
    x[..., 2] = -depth
    q = np.broadcast_to(Q_DOWN, (L, M, 4)).copy()
    w = np.zeros((L, M, 6))
    w[..., 2] = force_z_e
    return x, q, w


def test_quaternion_is_the_tool_down_rotation() -> None:
    from cutpipe.core.frames import matrix_from_quat

    assert np.allclose(matrix_from_quat(Q_DOWN), R_DOWN)


@settings(max_examples=25, deadline=None)
@given(k=st.floats(50.0, 5000.0), d0=st.floats(0.005, 0.03), seed=st.integers(0, 10**6))
def test_position_led_demos_on_a_spring_give_the_springs_stiffness(
    k: float, d0: float, seed: int
) -> None:
    # a demonstrator who holds depths d0 + offsets in a tissue F = k d: sigma_F = k sigma_d
    rng = np.random.default_rng(seed)
    # offsets within ±4 mm, so every demo stays in the tissue (depth ≥ 1 mm, |F| ≥ 0.05 N)
    off = np.clip(rng.normal(0.0, 0.002, size=(5, 1)), -0.004, 0.004)
    depth = d0 + off + np.zeros((5, 40))
    x, q, w = _demos(depth, -k * depth)  # the tissue pushes the tool up: -z_E
    K = demo_stiffness(x, q, w, contact_n=0.01, k_max=1e5)
    assert np.isclose(K[2], k, rtol=1e-9)
    assert np.allclose(K[:2], 1e5)  # no spread along x, y: the cap


def test_force_led_demos_are_compliant() -> None:
    # a demonstrator who presses 30 N +- 0.5 N on boards 10 mm apart: K = 0.5 / 10e-3 in spirit
    depth = np.array([[0.0], [0.01], [0.02], [0.01]]) + np.zeros((4, 30))
    f = -30.0 + np.array([[0.5], [-0.5], [0.5], [-0.5]]) + np.zeros((4, 30))
    x, q, w = _demos(depth, f)
    K = demo_stiffness(x, q, w)
    sd_x = np.std(depth[:, 0], ddof=1)
    sd_f = np.std(f[:, 0], ddof=1)
    assert np.isclose(K[2], sd_f / sd_x)
    assert K[2] < 100.0


def test_samples_out_of_contact_do_not_count() -> None:
    depth = np.array([[0.0], [0.01]]) + np.zeros((2, 20))
    f = -10.0 * np.ones((2, 20))
    f[:, :10] = 0.0
    f[1, 10:] = -12.0
    depth[:, :10] = np.array([[0.0], [0.05]])  # a big spread while free: ignored
    x, q, w = _demos(depth, f)
    assert np.isclose(demo_stiffness(x, q, w)[2], 2.0 / 0.01)
