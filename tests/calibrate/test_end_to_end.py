"""End to end: a rendered session of the generator, ingested, calibrated, against its truth."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import cutpipe.synth.calibration as synth
from cutpipe.calibrate.run import run_calibrate
from cutpipe.calibrate.summary import summarize
from cutpipe.core.artifacts import Store
from cutpipe.core.config import config_from_dict
from tests.calibrate.conftest import pose_error


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], dict[str, Any]]:
    out = tmp_path_factory.mktemp("e2e")
    params = synth.CalibrationParams(
        n_poses=15, scale=1.0, camera_rate_hz=5.0, wrench_rate_hz=250.0, pose_rate_hz=100.0
    )
    rec = synth.generate_calibration(out, seed=5, params=params, stem="cal")
    truth = json.loads((out / "cal.truth.json").read_text())
    cfg = config_from_dict(
        {"tool": {"T_flange_sensor": truth["T_flange_sensor"]}, "ingest": {"workers": 2}}
    )
    art, skipped = run_calibrate(Store(out / "store"), Path(rec), cfg)
    assert not skipped
    return summarize(art), truth


@pytest.mark.parametrize("cam", ["cam1", "cam2"])
def test_rendered_session_meets_the_camera_target(calibrated, cam) -> None:  # type: ignore[no-untyped-def]
    summary, truth = calibrated
    mm, deg = pose_error(np.array(summary[f"T_world_{cam}"]), np.array(truth[f"T_world_{cam}"]))
    assert mm < 0.5 and deg < 0.03


def test_rendered_session_meets_the_marker_target(calibrated) -> None:  # type: ignore[no-untyped-def]
    summary, truth = calibrated
    mm, deg = pose_error(np.array(summary["T_marker_flange"]), np.array(truth["T_marker_flange"]))
    assert mm < 0.3 and deg < 0.05


def test_rendered_session_meets_the_gravity_target(calibrated) -> None:  # type: ignore[no-untyped-def]
    summary, truth = calibrated
    assert abs(summary["mass_kg"] - truth["mass_kg"]) < 0.002
    com = np.array(summary["com_sensor_m"]) - np.array(truth["com_sensor_m"])
    assert np.linalg.norm(com) < 0.001
    fb = np.array(summary["force_bias"]) - np.array(truth["force_bias"])
    assert np.max(np.abs(fb)) < 0.03
    np.testing.assert_allclose(summary["T_flange_sensor"], truth["T_flange_sensor"])
