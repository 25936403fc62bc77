"""A motion-capture pose source: calibrated from the static poses, fused by align.

Generated sessions whose knife is tracked by a motion-capture system (120 Hz,
0.2 mm / 0.1 deg per axis, its clock 15 ms late) and no cameras: calibrate finds the
system in the world, the rigid body on the flange, the clock offset and the noise;
align fuses the system alone within 0.3 mm of the truth.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cutpipe.align.run import run_align
from cutpipe.calibrate.run import run_calibrate
from cutpipe.core.artifacts import Store
from cutpipe.core.config import config_from_dict
from cutpipe.synth import CalibrationParams, DemoParams, generate_calibration, generate_demos, mocap
from tests.align.truth import table_pose_rmse
from tests.calibrate.conftest import pose_error


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("mocap")
    p = CalibrationParams(n_poses=8, wrench_rate_hz=200.0, mocap=True, cameras=False)
    rec = generate_calibration(tmp, seed=4, params=p)
    truth = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_from_dict({"tool": {"T_flange_sensor": truth["T_flange_sensor"]}})
    store = Store(tmp / "store")
    cal, _ = run_calibrate(store, rec, cfg)
    dp = DemoParams(duration_s=4.0, wrench_rate_hz=200.0, mocap=True, cameras=False)
    demos = generate_demos(tmp, seed=4, n_demos=1, params=dp)
    return {"cal": cal, "truth": truth, "cfg": cfg, "store": store, "demos": demos}


def test_calibrate_finds_the_system_the_rigid_body_its_clock_and_noise(rig: dict[str, Any]) -> None:
    cal, m = rig["cal"], rig["truth"]["mocap"]
    a = cal.arrays("calibration")
    mm, deg = pose_error(a["T_body_flange"], m["T_body_flange"])
    assert mm < 0.1 and deg < 0.05
    mm, deg = pose_error(a["T_world_mocap"], m["T_world_mocap"])
    assert mm < 0.5 and deg < 0.02
    assert abs(float(a["time_offset_s_mocap"]) - m["mocap_offset_s"]) < 1e-3
    assert float(a["mocap_noise_m"]) == pytest.approx(mocap.NOISE_M, rel=0.2)
    assert np.rad2deg(float(a["mocap_noise_rad"])) == pytest.approx(mocap.NOISE_DEG, rel=0.2)
    assert cal.report["missing"] == {} and "T_world_cam1" not in a  # not a partial calibration


def test_align_fuses_the_motion_capture_alone_within_0_3_mm(rig: dict[str, Any]) -> None:
    arts, _ = run_align(rig["store"], rig["demos"], rig["cal"].path, rig["cfg"])
    mm, deg = table_pose_rmse(arts[0].table("demo"), rig["demos"][0])
    assert mm < 0.3 and deg < 0.1
    assert set(arts[0].table("camera_poses").column("camera").to_pylist()) == {"mocap"}


def test_a_session_of_too_few_tracked_poses_is_refused(tmp_path: Path) -> None:
    from cutpipe.calibrate.mocap import calibrate_mocap
    from cutpipe.calibrate.params import CalibrateParams
    from cutpipe.core.errors import CalibrationError

    with pytest.raises(CalibrationError, match=r"cal\.mcap: the motion-capture calibration needs"):
        calibrate_mocap(
            [], np.zeros(2, np.int64), np.tile(np.eye(4), (2, 1, 1)), np.zeros(2, np.int64),
            np.tile(np.eye(4), (2, 1, 1)), CalibrateParams(), "cal.mcap",
        )  # fmt: skip
