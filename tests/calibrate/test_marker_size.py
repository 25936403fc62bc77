"""The marker's side from the robot's motion: estimated, reported, checked against the config.

Numeric sessions whose marker is truly 60 mm, solved by "ingest" (PnP) and calibrated
with the configured side 5 % and 10 % too small, and a session whose poses rotate about
the marker's centre (a remote centre of motion: the side is unobservable).
"""

from __future__ import annotations

import pytest

from cutpipe.calibrate.params import CalibrateParams, calibrate_params
from cutpipe.calibrate.stage import calibrate
from cutpipe.core.camera import MarkerSpec
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ConfigError
from tests.calibrate.conftest import config_for, pose_error
from tests.calibrate.numeric import make_session

TRUE_M = 0.060


def _calibrate(recording_of, size_m: float, mode: str = "configured", **kw):  # type: ignore[no-untyped-def]
    s = make_session(seed=31, n_poses=8, with_wrench=False, pnp_size_m=size_m, **kw)
    cfg = config_for(s, marker=MarkerSpec(size_m=size_m))
    return s, calibrate(recording_of(s), cfg, CalibrateParams(marker_size=mode))


@pytest.mark.parametrize("size_m", [0.057, 0.054])
def test_a_wrong_marker_size_is_estimated_within_0_3_mm_and_warned_naming_the_value(
    recording_of, size_m: float
) -> None:  # type: ignore[no-untyped-def]
    s, data = _calibrate(recording_of, size_m)
    a = data.arrays["calibration"]
    assert abs(float(a["marker_size_est_m"]) - TRUE_M) < 3e-4
    assert 0 < float(a["marker_size_se_m"]) < 1e-4
    assert float(a["marker_size_observability"]) > 0.1
    assert float(a["marker_size_m"]) == size_m  # the transforms stay the configured side's
    warned = [w for w in data.report["warnings"] if w.startswith("marker side")]
    assert len(warned) == 1 and len(warned[0]) <= 200
    assert "set [marker] size_m = 0.0600" in warned[0] and f"{size_m * 1e3:.2f} mm" in warned[0]
    assert data.report["marker_size"]["observable"] is True


def test_the_estimate_is_used_when_asked_and_its_transforms_are_right(recording_of) -> None:  # type: ignore[no-untyped-def]
    s, configured = _calibrate(recording_of, 0.054)
    _, estimated = _calibrate(recording_of, 0.054, "estimate")
    a, b = configured.arrays["calibration"], estimated.arrays["calibration"]
    assert abs(float(b["marker_size_m"]) - TRUE_M) < 3e-4
    mm_cfg, _ = pose_error(a["T_world_cam1"], s.T_world_cam["cam1"])
    mm_est, _ = pose_error(b["T_world_cam1"], s.T_world_cam["cam1"])
    assert mm_cfg > 20 and mm_est < 0.5
    assert estimated.report["residuals"]["reproj_rms_px_cam1"] < 0.5
    assert "transforms are the estimate's" in estimated.report["marker_size"]["text"]


def test_the_right_size_gives_no_warning(recording_of) -> None:  # type: ignore[no-untyped-def]
    _, data = _calibrate(recording_of, TRUE_M)
    assert abs(float(data.arrays["calibration"]["marker_size_est_m"]) - TRUE_M) < 1e-4
    assert not [w for w in data.report["warnings"] if w.startswith("marker side")]


def test_poses_about_one_point_leave_the_size_unobservable_without_warning(recording_of) -> None:  # type: ignore[no-untyped-def]
    _, data = _calibrate(recording_of, 0.057, "estimate", pivot=True)
    m = data.report["marker_size"]
    assert m["observable"] is False and m["observability"] < 1e-3
    assert m["text"].startswith("not observable from these poses")
    assert float(data.arrays["calibration"]["marker_size_m"]) == 0.057
    assert not [w for w in data.report["warnings"] if w.startswith("marker side")]


def test_marker_size_takes_configured_or_estimate_only() -> None:
    cfg = config_from_dict({"calibrate": {"marker_size": "estimate"}})
    assert calibrate_params(cfg).marker_size == "estimate"
    with pytest.raises(ConfigError, match=r"\[calibrate\] marker_size: expected one of"):
        calibrate_params(config_from_dict({"calibrate": {"marker_size": 0.055}}))


def test_the_command_prints_the_side_and_the_one_line_warning(recording_of, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from typer.testing import CliRunner

    from cutpipe.cli.main import app

    s = make_session(seed=31, n_poses=8, with_wrench=False, pnp_size_m=0.057)
    cfg = tmp_path / "cell.toml"
    cfg.write_text("[marker]\nsize_m = 0.057\n")
    rec = recording_of(s)
    args = ["calibrate", str(rec.path), "--out", str(tmp_path / "s"), "--config", str(cfg)]
    res = CliRunner().invoke(app, [*args, "-q", "--only", "hand-eye"])
    assert res.exit_code == 0, res.output
    side = [ln for ln in res.output.splitlines() if ln.startswith("  marker side: ")]
    assert len(side) == 1 and "from the robot's motion" in side[0]
    warned = [ln for ln in res.output.splitlines() if ln.startswith("  warning: marker side")]
    assert len(warned) == 1 and warned[0].endswith("set [marker] size_m = 0.06000")
