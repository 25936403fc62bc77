"""Recordings unlike the sample: short holds, camera clock offsets, unusable sessions.

Numerically synthesised sessions (no images): corners projected with noise,
PnP as in ingest; the truth is exact.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.stage import calibrate
from cutpipe.calibrate.static import find_static_windows
from cutpipe.core.errors import CalibrationError
from cutpipe.core.frames import transform_from_rt
from tests.calibrate.conftest import config_for, pose_error
from tests.calibrate.numeric import T0_NS, make_session


def _cal(s, recording_of, **kw):  # type: ignore[no-untyped-def]
    return calibrate(recording_of(s), config_for(s), CalibrateParams(**kw))


def test_holds_of_0_3_s_calibrate_at_default_settings(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=4, n_poses=14, dwell_s=0.3, camera_rate_hz=30.0, pose_rate_hz=100.0)
    data = _cal(s, recording_of)
    a = data.arrays["calibration"]
    for cam in ("cam1", "cam2"):
        mm, deg = pose_error(a[f"T_world_{cam}"], s.T_world_cam[cam])
        assert mm < 0.5 and deg < 0.03
    assert abs(float(a["mass_kg"]) - s.mass_kg) < 0.002
    assert data.report["windows"]["used"] == 14
    # The fixed settings of before drop every one of these holds as too short.
    with pytest.raises(CalibrationError, match=r"14 too short \(0\.\d\d-0\.\d\d s < 0\.50 s"):
        _cal(s, recording_of, min_static_s=0.5, trim_s=0.1)


@pytest.mark.parametrize("offsets", [(0.03, -0.02), (-0.05, 0.05)])
def test_camera_clock_offsets_are_recovered_within_2_ms(recording_of, offsets) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=6, n_poses=12, dwell_s=0.5, camera_rate_hz=30.0, camera_offset_s=offsets)
    data = _cal(s, recording_of)
    a = data.arrays["calibration"]
    for k, want in enumerate(offsets, start=1):
        assert abs(float(a[f"time_offset_s_cam{k}"]) - want) < 0.002
    for cam in ("cam1", "cam2"):
        mm, deg = pose_error(a[f"T_world_{cam}"], s.T_world_cam[cam])
        assert mm < 0.5 and deg < 0.03
    rep = data.report["time_offsets"]["cam1"]
    assert rep["observable"] and rep["rms_px"] < rep["rms_px_at_zero"]
    # Turned off, the offsets are 0 and the report says nothing was estimated.
    off = _cal(s, recording_of, max_time_offset_s=0.0).arrays["calibration"]
    assert "time_offset_s_cam1" not in off


def test_a_robot_that_never_holds_still_is_refused_with_the_numbers(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=2, n_poses=8, dwell_s=0.0, move_s=1.0)
    with pytest.raises(CalibrationError) as err:
        _cal(s, recording_of)
    msg = str(err.value)
    assert "\n" not in msg and "no static pose in 7.0 s of flange poses" in msg
    assert "[calibrate] min_static_s" in msg and "mm/s" in msg


def test_a_marker_never_seen_in_a_hold_is_refused_per_camera(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=8, n_poses=8)
    obs = s.tables["marker_observations"]
    t = (obs.column("t_ns").to_numpy() - T0_NS) * 1e-9
    in_hold = (t % 2.0) < 1.2  # dwell 1.2 s, move 0.8 s
    det = obs.column("detected").to_numpy(zero_copy_only=False) & ~in_hold
    s.tables["marker_observations"] = obs.set_column(
        obs.column_names.index("detected"), "detected", pa.array(det)
    )
    with pytest.raises(CalibrationError) as err:
        _cal(s, recording_of)
    msg = str(err.value)
    assert "found 0 (of 8 static windows: 8 without a marker detection" in msg
    assert "per camera: cam1 8, cam2 8" in msg and "\n" not in msg


def test_one_orientation_only_is_refused_as_rotation_poor(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=9, n_poses=10, translate_only=True)
    with pytest.raises(CalibrationError, match=r"rotation-poor session: .* spread 0\.00 deg"):
        _cal(s, recording_of)


def test_a_slow_drift_is_rejected_as_moving_with_its_speed() -> None:
    t = np.arange(400, dtype=np.int64) * 10_000_000  # 4 s at 100 Hz
    x = np.zeros((400, 3))
    x[100:200, 0] = 0.2e-3 * (t[100:200] - t[100]) * 1e-9  # 0.2 mm/s drift for 1 s
    x[200:, 0] = x[199, 0]
    x[200:300, 0] += 0.2 * np.sin(np.linspace(0, np.pi / 2, 100))  # a real move
    x[300:, 0] = x[299, 0]
    T = np.stack([transform_from_rt(np.eye(3), xi) for xi in x])
    search = find_static_windows(t, T, CalibrateParams())
    reasons = [w.reject for w in search.windows]
    assert "" in reasons  # the holds before and after
    moving = [r for r in reasons if r.startswith("moving")]
    assert moving and "median speed 0.20 mm/s" in moving[0]
    assert f"max_speed_m_s {search.max_speed_m_s * 1e3:.2f} mm/s" in moving[0]
