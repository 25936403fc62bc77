"""The wrench and motion truth of the generator is exact and consistent with the streams."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cutpipe.core.frames import matrix_from_quat

from .helpers import load_truth, read_messages, wrench_array

G = np.array([0.0, 0.0, -9.81])


def _R_world_sensor(info: dict, arrays: dict) -> np.ndarray:
    R_wf = matrix_from_quat(arrays["traj_quat_wxyz"])
    return R_wf @ np.array(info["T_flange_sensor"])[:3, :3]


def test_truth_gravity_load_is_mass_times_gravity_rotated_into_the_sensor(
    calibration_mcap: Path,
) -> None:
    info, arrays = load_truth(calibration_mcap)
    R_ws = _R_world_sensor(info, arrays)
    f = info["mass_kg"] * np.einsum("nji,j->ni", R_ws, G)
    tau = np.cross(np.array(info["com_sensor_m"]), f)
    np.testing.assert_allclose(arrays["gravity_wrench_sensor"], np.hstack([f, tau]), atol=1e-12)
    assert 0.6 <= info["mass_kg"] <= 1.0


def _residual_vs_bias_plus_gravity(recording: Path) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    info, arrays = load_truth(recording)
    t_ns, w = wrench_array(read_messages(recording))
    idx = np.searchsorted(arrays["traj_t_ns"], t_ns)
    assert np.array_equal(arrays["traj_t_ns"][idx], t_ns)  # 1 kHz wrench on the truth grid
    bias = np.array(info["force_bias"] + info["torque_bias"])
    return w - bias - arrays["gravity_wrench_sensor"][idx], idx, info, arrays


def test_demo_wrench_without_contact_is_bias_plus_gravity_within_noise(
    demo_mcaps: list[Path],
) -> None:
    for rec in demo_mcaps:
        res, idx, info, arrays = _residual_vs_bias_plus_gravity(rec)
        free = np.all(arrays["wrench_flange_true"][idx] == 0.0, axis=1)
        assert 0.2 < free.mean() < 0.95  # some contact, some free motion
        sigma = np.repeat([info["force_noise_n"], info["torque_noise_nm"]], 3)
        z = res[free] / sigma
        assert np.all(np.abs(z) < 6.0)
        np.testing.assert_allclose(z.std(axis=0), 1.0, atol=0.1)
        assert np.all(np.abs(z.mean(axis=0)) < 0.1)


def test_calibration_wrench_in_static_windows_is_bias_plus_gravity_within_noise(
    calibration_mcap: Path,
) -> None:
    res, idx, info, arrays = _residual_vs_bias_plus_gravity(calibration_mcap)
    t = arrays["traj_t_ns"][idx]
    static = np.zeros(len(t), dtype=bool)
    for pose in info["static_poses"]:
        static |= (t >= pose["t_start_ns"]) & (t <= pose["t_end_ns"])
    sigma = np.repeat([info["force_noise_n"], info["torque_noise_nm"]], 3)
    assert np.all(np.abs(res[static] / sigma) < 6.0)
    # Between the dwells the inertial term shows up.
    inertial = np.abs(arrays["inertial_wrench_sensor"]).max(axis=1)
    assert inertial[idx][~static].max() > 0.1


def test_calibration_static_windows_are_truly_static(calibration_mcap: Path) -> None:
    info, arrays = load_truth(calibration_mcap)
    msgs = [
        (t, m) for topic, t, m in read_messages(calibration_mcap) if topic == "/robot/flange_pose"
    ]
    assert len(info["static_poses"]) == 5
    for pose in info["static_poses"]:
        T = np.array(pose["T_world_flange"])
        inside = [m for t, m in msgs if pose["t_start_ns"] <= t <= pose["t_end_ns"]]
        assert len(inside) >= 50
        p = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in inside])
        assert np.all(p == p[0])
        np.testing.assert_allclose(p[0], T[:3, 3], atol=1e-12)
        sel = (arrays["traj_t_ns"] >= pose["t_start_ns"]) & (
            arrays["traj_t_ns"] <= pose["t_end_ns"]
        )
        assert np.all(arrays["traj_x"][sel] == arrays["traj_x"][sel][0])
        assert np.all(arrays["traj_quat_wxyz"][sel] == arrays["traj_quat_wxyz"][sel][0])
        assert np.all(np.abs(arrays["inertial_wrench_sensor"][sel]) < 1e-9)
    assert np.all(arrays["wrench_flange_true"] == 0.0)


def test_true_flange_wrench_is_the_compensated_sensor_wrench_moved_to_the_flange(
    demo_mcaps: list[Path],
) -> None:
    res, idx, info, arrays = _residual_vs_bias_plus_gravity(demo_mcaps[0])
    T_fs = np.array(info["T_flange_sensor"])
    f_e = res[:, :3] @ T_fs[:3, :3].T
    tau_e = res[:, 3:] @ T_fs[:3, :3].T + np.cross(T_fs[:3, 3], f_e)
    truth = arrays["wrench_flange_true"][idx]
    assert np.abs(truth[:, 2]).max() > 3.0  # the blade really presses
    err = np.hstack([f_e, tau_e]) - truth
    assert np.all(np.abs(err[:, :3]) < 6 * info["force_noise_n"])
    assert np.all(np.abs(err[:, 3:]) < 6 * (info["torque_noise_nm"] + 0.2 * info["force_noise_n"]))


def test_demo_phase_is_monotone_from_zero_to_one(demo_mcaps: list[Path]) -> None:
    durations = []
    for rec in demo_mcaps:
        info, arrays = load_truth(rec)
        phase = arrays["traj_phase"]
        assert phase.shape == arrays["traj_t_ns"].shape
        assert phase[0] == 0.0 and phase[-1] == 1.0
        assert np.all(np.diff(phase) >= 0.0)
        durations.append(info["time_warp"]["motion_duration_s"])
    assert durations[0] != durations[1]
