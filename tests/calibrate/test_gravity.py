"""Gravity and bias identification."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.gravity import identify_gravity
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.stage import calibrate
from cutpipe.core.constants import GRAVITY_WORLD as G_WORLD
from cutpipe.core.errors import CalibrationError
from tests.calibrate.conftest import config_for
from tests.calibrate.numeric import make_session


def test_gravity_identification_is_exact_without_noise() -> None:
    rng = np.random.default_rng(0)
    R = Rotation.random(12, random_state=1).as_matrix()
    m, c = 0.7, np.array([0.01, 0.02, 0.05])
    fb, tb = rng.normal(0, 1, 3), rng.normal(0, 0.05, 3)
    g_s = np.einsum("nji,j->ni", R, G_WORLD)
    w = np.hstack([fb + m * g_s, tb + np.cross(m * c, g_s)])
    res = identify_gravity(R, w)
    assert res.mass_kg == pytest.approx(m, abs=1e-9)
    np.testing.assert_allclose(res.com_sensor_m, c, atol=1e-9)
    np.testing.assert_allclose(res.force_bias, fb, atol=1e-9)
    np.testing.assert_allclose(res.torque_bias, tb, atol=1e-9)
    assert res.heldout_force_rms_n < 1e-9 and res.condition_number < 20


def test_gravity_meets_the_target_with_15_poses(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=7, n_poses=15, with_cameras=False)
    data = calibrate(recording_of(s), config_for(s), CalibrateParams())
    a = data.arrays["calibration"]
    assert abs(float(a["mass_kg"]) - s.mass_kg) < 0.002
    assert np.linalg.norm(a["com_sensor_m"] - s.com_sensor_m) < 0.001
    assert np.max(np.abs(a["force_bias"] - s.force_bias)) < 0.03
    assert np.max(np.abs(a["torque_bias"] - s.torque_bias)) < 0.003
    res = data.report["residuals"]
    assert res["condition_number"] < 50
    assert 0 < res["heldout_wrench_residual_n"] < 0.05
    assert "hand-eye" in data.report["missing"]
    assert any("no camera topics" in w for w in data.report["warnings"])
    assert "T_world_cam1" not in a and "K1" not in a


def test_gravity_refuses_poorly_spread_orientations(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=8, n_poses=10, tilt_deg=4.0, with_cameras=False)
    with pytest.raises(CalibrationError, match=r"span .* min_gravity_cone_deg .* record poses"):
        calibrate(recording_of(s), config_for(s), CalibrateParams(), only="gravity")


def test_gravity_refuses_an_ill_conditioned_design(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=8, n_poses=10, tilt_deg=4.0, with_cameras=False)
    params = CalibrateParams(min_gravity_cone_deg=0.0)
    with pytest.raises(CalibrationError, match=r"ill-conditioned: condition .* max_condition"):
        calibrate(recording_of(s), config_for(s), params, only="gravity")


def test_gravity_refuses_too_few_poses(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=9, n_poses=4, with_cameras=False)
    with pytest.raises(CalibrationError, match=r"at least 6 static poses with wrench .* found 4"):
        calibrate(recording_of(s), config_for(s), CalibrateParams())


def test_gravity_refuses_a_wrench_in_another_frame(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=9, n_poses=6, with_cameras=False, frame_id="tool0")
    cfg = config_for(s, sensor_frame="ft_sensor")
    with pytest.raises(CalibrationError, match=r"frame_id is 'tool0'.*sensor_frame is 'ft_sensor'"):
        calibrate(recording_of(s), cfg, CalibrateParams())
