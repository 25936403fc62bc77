"""Small synthetic sessions shared by the synth tests (short, low camera rate, scale 0.5)."""

from __future__ import annotations

from pathlib import Path

import pytest

from cutpipe.synth import CalibrationParams, DemoParams, generate_calibration, generate_demos

SEED = 11

#: A short calibration session: 5 static poses, 5 Hz cameras, half resolution.
SMALL_CALIBRATION = CalibrationParams(
    n_poses=5, dwell_s=0.6, move_s=0.5, camera_rate_hz=5.0, scale=0.5, jpeg_quality=90
)
#: Short demos with many hand occlusions, so that dropouts of both kinds occur.
SMALL_DEMOS = DemoParams(
    duration_s=2.5, pad_s=0.3, camera_rate_hz=6.0, scale=0.5, occlusion_fraction=0.15
)
#: The tiniest session, for the per-format tests.
TINY_CALIBRATION = CalibrationParams(
    n_poses=3, dwell_s=0.3, move_s=0.3, camera_rate_hz=4.0, wrench_rate_hz=250.0, scale=0.25
)


@pytest.fixture(scope="session")
def calibration_mcap(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("calib")
    return generate_calibration(out, seed=SEED, fmt="mcap", params=SMALL_CALIBRATION)


@pytest.fixture(scope="session")
def demo_mcaps(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    out = tmp_path_factory.mktemp("demos")
    return generate_demos(out, seed=SEED, fmt="mcap", n_demos=2, params=SMALL_DEMOS)
