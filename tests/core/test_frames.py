"""Properties of the transform and quaternion helpers."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cutpipe.core import frames

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
vec3 = arrays(np.float64, 3, elements=finite)
quat = arrays(np.float64, 4, elements=st.floats(-1, 1)).filter(lambda q: np.linalg.norm(q) > 0.1)


def unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q)


@given(quat)
def test_quaternion_order_round_trips(q):
    assert np.array_equal(frames.quat_wxyz_from_xyzw(frames.quat_xyzw_from_wxyz(q)), q)


def test_ros_order_puts_w_last():
    q_wxyz = np.array([0.9, 0.1, 0.2, 0.3])
    assert np.array_equal(frames.quat_xyzw_from_wxyz(q_wxyz), [0.1, 0.2, 0.3, 0.9])


@given(vec3, quat)
def test_transform_pq_round_trip(p, q):
    q = unit(q)
    p2, q2 = frames.pq_from_transform(frames.transform_from_pq(p, q))
    assert np.allclose(p2, p)
    assert np.isclose(abs(np.dot(q2, q)), 1.0)  # same rotation, up to sign
    assert q2[0] >= 0


@given(vec3, quat, vec3, quat, vec3)
def test_composition_cancels_inner_names(p_ab, q_ab, p_bc, q_bc, p_c):
    T_a_b = frames.transform_from_pq(p_ab, unit(q_ab))
    T_b_c = frames.transform_from_pq(p_bc, unit(q_bc))
    T_a_c = T_a_b @ T_b_c
    point_c = np.append(p_c, 1.0)
    assert np.allclose(T_a_c @ point_c, T_a_b @ (T_b_c @ point_c))
    assert np.allclose(
        frames.invert_transform(T_a_c),
        frames.invert_transform(T_b_c) @ frames.invert_transform(T_a_b),
    )
    assert np.allclose(frames.invert_transform(T_a_b) @ T_a_b, np.eye(4), atol=1e-12)


def test_transform_maps_points_of_b_into_a():
    # frame b sits 1 m along x of a, rotated 90 deg about z
    T_a_b = frames.transform_from_pq([1, 0, 0], [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert np.allclose(T_a_b @ [1, 0, 0, 1], [1, 1, 0, 1])


@given(arrays(np.float64, (20, 4), elements=st.floats(-1, 1)), arrays(np.bool_, 20))
def test_sign_continuity_keeps_rotations_and_removes_flips(raw, flip):
    norms = np.linalg.norm(raw, axis=1, keepdims=True)
    if np.any(norms < 0.1):
        return
    q = raw / norms
    # a smooth series: small steps from q[0]
    steps = frames.quat_from_rotvec(np.cumsum(q[:, 1:] * 0.1, axis=0))
    series = np.where(flip[:, None], -steps, steps)
    out = frames.continuous_quat_signs(series)
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) > 0)
    assert np.allclose(np.abs(np.einsum("ij,ij->i", out, series)), 1.0)
    assert np.array_equal(out[0], series[0])


@given(arrays(np.float64, 3, elements=st.floats(-3, 3)))
def test_rotvec_exp_log_round_trip(r):
    if np.linalg.norm(r) >= np.pi - 1e-6:
        return
    assert np.allclose(frames.rotvec_from_quat(frames.quat_from_rotvec(r)), r, atol=1e-9)
