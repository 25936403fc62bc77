"""The calibrate stage as a whole: parts, refusals, artifact, summary, runner, command."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from cutpipe.calibrate.params import CalibrateParams, calibrate_params
from cutpipe.calibrate.run import run_calibrate
from cutpipe.calibrate.stage import calibrate
from cutpipe.calibrate.summary import SUMMARY_KEYS, summarize
from cutpipe.core.artifacts import ArtifactData, Store
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import CalibrationError, ConfigError
from tests.calibrate.conftest import config_for
from tests.calibrate.numeric import make_session


@pytest.fixture(scope="module")
def small():  # type: ignore[no-untyped-def]
    return make_session(seed=21, n_poses=8)


def test_hand_eye_runs_without_a_wrench_topic(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=22, n_poses=8, with_wrench=False)
    data = calibrate(recording_of(s), config_for(s), CalibrateParams())
    a = data.arrays["calibration"]
    assert {"T_world_cam1", "T_world_cam2", "T_marker_flange", "K1", "D2"} <= set(a)
    assert "mass_kg" not in a and "gravity" in data.report["missing"]
    assert any("no F/T topic" in w for w in data.report["warnings"])


def test_only_runs_one_part(small, recording_of) -> None:  # type: ignore[no-untyped-def]
    rec = recording_of(small)
    he = calibrate(rec, config_for(small), CalibrateParams(), only="hand-eye")
    assert "mass_kg" not in he.arrays["calibration"]
    g = calibrate(rec, config_for(small), CalibrateParams(), only="gravity")
    assert "T_world_cam1" not in g.arrays["calibration"] and "mass_kg" in g.arrays["calibration"]


def test_only_refuses_a_part_whose_topics_are_absent(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=23, n_poses=6, with_cameras=False)
    with pytest.raises(CalibrationError, match=r"hand-eye needs the camera topics"):
        calibrate(recording_of(s), config_for(s), CalibrateParams(), only="hand-eye")


def test_a_session_without_flange_pose_is_refused(small, recording_of) -> None:  # type: ignore[no-untyped-def]
    tables = {k: v for k, v in small.tables.items() if k != "flange_pose"}
    rec = Store(recording_of(small).path.parent).write(
        ArtifactData("recording", tables=tables), key="f" * 64, params={}, inputs={}
    )
    with pytest.raises(CalibrationError, match=r"no flange pose \(/robot/flange_pose\).*record"):
        calibrate(rec, config_for(small), CalibrateParams())


def test_gravity_without_t_flange_sensor_is_skipped_or_refused(small, recording_of) -> None:  # type: ignore[no-untyped-def]
    rec = recording_of(small)
    cfg = config_from_dict({})
    data = calibrate(rec, cfg, CalibrateParams())
    assert "gravity" in data.report["missing"]
    with pytest.raises(ConfigError, match=r"\[tool\] T_flange_sensor"):
        calibrate(rec, cfg, CalibrateParams(), only="gravity")


def test_static_windows_table_and_report_count_windows(small, recording_of) -> None:  # type: ignore[no-untyped-def]
    data = calibrate(recording_of(small), config_for(small), CalibrateParams())
    t = data.tables["static_windows"]
    assert t.num_rows == 8 and all(t.column("used").to_pylist())
    assert set(t.column("reason").to_pylist()) == {"ok"}
    w = data.report["windows"]
    assert (w["found"], w["used"], w["rejected"]) == (8, 8, 0)


def test_short_windows_are_rejected_and_said_why(recording_of) -> None:  # type: ignore[no-untyped-def]
    s = make_session(seed=24, n_poses=8)
    data = calibrate(recording_of(s), config_for(s), CalibrateParams(min_static_s=0.6))
    assert data.report["windows"]["rejected"] == 0
    msg = r"8 static windows: 8 too short \(0\.9\d-0\.9\d s < 2\.00 s; \[calibrate\] min_st"
    with pytest.raises(CalibrationError, match=msg):
        calibrate(recording_of(s), config_for(s), CalibrateParams(min_static_s=2.0))


def test_calibrate_params_are_validated_field_by_field() -> None:
    cfg = config_from_dict({"calibrate": {"max_speed_m_s": 0.003, "min_poses_gravity": 8}})
    p = calibrate_params(cfg)
    assert p.max_speed_m_s == 0.003 and p.min_poses_gravity == 8
    with pytest.raises(ConfigError, match=r"\[calibrate\] max_sped_m_s: unknown key"):
        calibrate_params(config_from_dict({"calibrate": {"max_sped_m_s": 1}}))
    with pytest.raises(ConfigError, match=r"\[calibrate\] min_static_s: expected a positive"):
        calibrate_params(config_from_dict({"calibrate": {"min_static_s": -1}}))
    with pytest.raises(ConfigError, match=r"\[calibrate\] min_poses_hand_eye: expected an int"):
        calibrate_params(config_from_dict({"calibrate": {"min_poses_hand_eye": 2.5}}))


def test_runner_writes_reuses_and_summarizes(small, recording_of, tmp_path) -> None:  # type: ignore[no-untyped-def]
    rec = recording_of(small)
    doc = {"tool": {"T_flange_sensor": small.T_flange_sensor.tolist()}}
    cfg = config_from_dict(doc)
    store = Store(tmp_path / "store")
    art, skipped = run_calibrate(store, rec.path, cfg)
    assert not skipped and art.kind == "calibration"
    again, skipped = run_calibrate(store, rec.path, cfg)
    assert skipped and again.path == art.path
    summary = summarize(art)
    assert tuple(summary) == SUMMARY_KEYS
    assert np.array(summary["T_world_cam1"]).shape == (4, 4)
    assert isinstance(summary["mass_kg"], float) and len(summary["com_sensor_m"]) == 3
    assert "reproj_rms_px_cam1" in summary["residuals"]
    json.dumps(summary, allow_nan=False)
    assert art.table("static_windows").num_rows == 8


def test_calibrate_command_prints_the_summary_as_json(small, recording_of, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from cutpipe.cli.calibrate_cmd import calibrate as calibrate_cmd

    app = typer.Typer()
    app.command()(calibrate_cmd)
    app.command("other")(lambda: None)
    cfg = tmp_path / "cell.toml"
    rows = ", ".join("[" + ", ".join(map(str, r)) + "]" for r in small.T_flange_sensor.tolist())
    cfg.write_text(f"[tool]\nT_flange_sensor = [{rows}]\n")
    rec = recording_of(small)
    res = CliRunner().invoke(
        app,
        [
            "calibrate",
            str(rec.path),
            "--out",
            str(tmp_path / "s"),
            "--config",
            str(cfg),
            "--json",
            "-q",
        ],
    )
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert set(SUMMARY_KEYS) <= set(out) and out["report"]["windows"]["found"] == 8


def test_calibrate_is_deterministic(small, recording_of) -> None:  # type: ignore[no-untyped-def]
    rec = recording_of(small)
    a = calibrate(rec, config_for(small), CalibrateParams())
    b = calibrate(rec, config_for(small), CalibrateParams())
    assert a.report == b.report
    for k, v in a.arrays["calibration"].items():
        assert np.array_equal(v, b.arrays["calibration"][k]), k
