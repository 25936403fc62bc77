"""Eye-to-hand calibration on numerically projected corners with known truth."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.stage import calibrate
from cutpipe.core.errors import CalibrationError
from tests.calibrate.conftest import config_for, pose_error
from tests.calibrate.numeric import make_session


@pytest.fixture(scope="module")
def result(session16, recording_of):  # type: ignore[no-untyped-def]
    return calibrate(recording_of(session16), config_for(session16), CalibrateParams())


@pytest.mark.parametrize("cam", ["cam1", "cam2"])
def test_hand_eye_meets_the_camera_target(result, session16, cam) -> None:  # type: ignore[no-untyped-def]
    mm, deg = pose_error(result.arrays["calibration"][f"T_world_{cam}"], session16.T_world_cam[cam])
    assert mm < 0.5 and deg < 0.03


def test_hand_eye_meets_the_marker_target(result, session16) -> None:  # type: ignore[no-untyped-def]
    mm, deg = pose_error(result.arrays["calibration"]["T_marker_flange"], session16.T_marker_flange)
    assert mm < 0.3 and deg < 0.05


def test_hand_eye_reports_residuals(result) -> None:  # type: ignore[no-untyped-def]
    res = result.report["residuals"]
    for cam in ("cam1", "cam2"):
        assert 0.15 < res[f"reproj_rms_px_{cam}"] < 0.5  # 0.2 px noise per coordinate
    assert res["pose_residual_mm"] < 3 and res["pose_residual_deg"] < 0.5
    assert result.report["windows"]["used_hand_eye"] == 16


def test_hand_eye_meets_the_target_with_other_seeds(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=11, n_poses=15, noise_px=0.3, with_wrench=False)
    a = calibrate(recording_of(s), config_for(s), CalibrateParams()).arrays["calibration"]
    for cam in ("cam1", "cam2"):
        mm, deg = pose_error(a[f"T_world_{cam}"], s.T_world_cam[cam])
        assert mm < 0.5 and deg < 0.03
    mm, deg = pose_error(a["T_marker_flange"], s.T_marker_flange)
    assert mm < 0.3 and deg < 0.05


def test_hand_eye_refuses_too_few_poses(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=2, n_poses=4, with_wrench=False)
    with pytest.raises(CalibrationError, match=r"at least 6 static poses .* found 4"):
        calibrate(recording_of(s), config_for(s), CalibrateParams())


def test_hand_eye_refuses_pure_translations(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=4, n_poses=8, translate_only=True, with_wrench=False)
    with pytest.raises(CalibrationError, match=r"rotation-poor .*min_rotation_spread_deg"):
        calibrate(recording_of(s), config_for(s), CalibrateParams())


def test_a_camera_that_never_sees_the_marker_is_left_out_with_a_warning(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=5, n_poses=12, hide_cam2=True, with_wrench=False)
    data = calibrate(recording_of(s), config_for(s), CalibrateParams())
    a = data.arrays["calibration"]
    assert "T_world_cam2" not in a and "reproj_rms_px_cam2" not in a
    assert any("cam2 never sees the marker" in w for w in data.report["warnings"])
    mm, deg = pose_error(a["T_world_cam1"], s.T_world_cam["cam1"])
    assert mm < 1.0 and deg < 0.05
    assert np.isfinite(a["reproj_rms_px_cam1"])


def test_closed_forms_are_kept_and_close(session16, recording_of) -> None:  # type: ignore[no-untyped-def]
    from cutpipe.calibrate.handeye import CLOSED_FORMS, calibrate_hand_eye
    from cutpipe.calibrate.inputs import read_session
    from cutpipe.calibrate.static import find_static_windows

    d = read_session(recording_of(session16))
    assert d.flange_t_ns is not None and d.T_world_flange is not None
    w = find_static_windows(
        d.flange_t_ns, d.T_world_flange, CalibrateParams(), d.observations
    ).windows
    he = calibrate_hand_eye(w, {c: (d.cameras[c], d.observations[c]) for c in d.cameras}, 0.06)
    assert set(he.closed_forms) == set(CLOSED_FORMS)
    for method, per_cam in he.closed_forms.items():
        mm, deg = pose_error(per_cam["cam1"][0], session16.T_world_cam["cam1"])
        assert mm < 30 and deg < 2, method


def test_hand_eye_is_robust_to_outlier_detections(recording_of) -> None:  # type: ignore[no-untyped-def]
    import pyarrow as pa

    s = make_session(seed=12, n_poses=15, with_wrench=False)
    rows = s.tables["marker_observations"].to_pylist()
    for r in rows[::25]:
        if r["detected"]:
            r["u0"] += 15.0
            r["v2"] -= 10.0
            r["qx"], r["qy"] = r["qy"], r["qx"]  # a wrong PnP pose too
    s.tables["marker_observations"] = pa.Table.from_pylist(rows)
    a = calibrate(recording_of(s), config_for(s), CalibrateParams()).arrays["calibration"]
    for cam in ("cam1", "cam2"):
        mm, deg = pose_error(a[f"T_world_{cam}"], s.T_world_cam[cam])
        assert mm < 0.5 and deg < 0.03
    mm, deg = pose_error(a["T_marker_flange"], s.T_marker_flange)
    assert mm < 0.3 and deg < 0.05
