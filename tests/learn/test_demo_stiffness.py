"""The admittance stiffness from the demos' spreads (cutpipe.learn.demo_stiffness, eq. S)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cutpipe.core.frames import matrix_from_quat, quat_from_matrix
from cutpipe.learn.demo_stiffness import (
    NO_CONTACT,
    admittance_stiffness,
    demo_stiffness,
    height_stiffness,
    normal_axis,
    spreads,
)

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


def _force_led(sd_f: float, gap_m: float) -> tuple[np.ndarray, ...]:
    """4 demos pressing 30 N ± sd_f on boards gap_m apart, tool down (E z = -W z)."""
    depth = np.array([[0.0], [gap_m], [2 * gap_m], [gap_m]]) + np.zeros((4, 30))
    f = -30.0 + sd_f * np.array([[1.0], [-1.0], [1.0], [-1.0]]) + np.zeros((4, 30))
    return _demos(depth, f)


def test_height_rule_is_the_force_spread_over_the_stated_uncertainty() -> None:
    x, q, w = _force_led(0.6, 0.002)
    h = height_stiffness(x, q, w, 0.03)
    sd_f = np.std(0.6 * np.array([1.0, -1.0, 1.0, -1.0]), ddof=1)
    assert h.axis == 2  # E z is the tool axis, vertical here
    assert np.isclose(h.sigma_f_n, sd_f) and np.isclose(h.K, sd_f / 0.03)


@settings(max_examples=25, deadline=None)
@given(sd_f=st.floats(0.1, 5.0), gap=st.floats(0.001, 0.01), dh=st.floats(0.005, 0.1))
def test_height_rule_is_eq_s_scaled_by_the_demos_height_spread_over_dh(
    sd_f: float, gap: float, dh: float
) -> None:
    x, q, w = _force_led(sd_f, gap)
    sx, _ = spreads(x, q, w)
    k_s = demo_stiffness(x, q, w, k_min=0.0, k_max=1e9)[2]
    h = height_stiffness(x, q, w, dh, k_min=0.0, k_max=1e9)
    assert np.isclose(h.K, k_s * sx[:, 2].mean() / dh, rtol=1e-9)


def test_normal_axis_follows_the_tool_frame() -> None:
    x, q, w = _force_led(0.5, 0.002)
    # turn E by 90 deg about its y: E's x axis is now the vertical one
    R = matrix_from_quat(Q_DOWN) @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    q_x = np.broadcast_to(quat_from_matrix(R), q.shape).copy()
    assert normal_axis(q, w) == 2 and normal_axis(q_x, w) == 0


def test_admittance_stiffness_resolves_words_and_keeps_numbers() -> None:
    x, q, w = _force_led(0.6, 0.002)
    default = [500.0, 500.0, 500.0, 20.0, 20.0, 20.0]
    k_s = demo_stiffness(x, q, w)
    h = height_stiffness(x, q, w, 0.03)
    K, info = admittance_stiffness(["height"] * 6, x, q, w, default, 0.03)
    assert np.allclose(K, [500, 500, h.K, 20, 20, 20]) and info["normal_axis"] == 2
    assert info["spec"] == "height"
    K, _ = admittance_stiffness(["demos"] * 6, x, q, w, default, 0.03)
    assert np.allclose(K, [*k_s, 20, 20, 20])
    K, _ = admittance_stiffness([300.0, "demos", "height", 5, 6, 7], x, q, w, default, 0.06)
    assert np.allclose(K, [300, k_s[1], h.K / 2, 5, 6, 7])
    K, _ = admittance_stiffness([1.0, 2, 3, 4, 5, 6], x, q, w, default, 0.03)
    assert np.allclose(K, [1, 2, 3, 4, 5, 6])
    with pytest.raises(ValueError, match="on x, y, z only"):
        admittance_stiffness([500, 500, 500, "height", 20, 20], x, q, w, default, 0.03)
    with pytest.raises(ValueError, match="must be > 0"):
        height_stiffness(x, q, w, 0.0)


def test_words_keep_the_defaults_without_contact_samples() -> None:
    x, q, w = _force_led(0.6, 0.002)
    default = [500.0, 500.0, 500.0, 20.0, 20.0, 20.0]
    for x1, q1, w1 in ((x[:1], q[:1], w[:1]), (x, q, 0.0 * w)):  # one demo; no contact
        K, info = admittance_stiffness(["height"] * 6, x1, q1, w1, default, 0.03)
        assert np.allclose(K, default) and info["warning"] == NO_CONTACT
