"""A recording unlike the sample, end to end at default settings, against the truth.

One small rendered rig (scale 0.4, 15 Hz cameras, 200 Hz F/T) whose cameras
stamp 30 ms late and 20 ms early, with jittered and dropped samples,
reordered and duplicated messages, 0.4 s holds and cameras that start late:
ingest sorts and counts, calibrate recovers the offsets, align applies them.
The full grid is bench/bench_grid.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cutpipe.align.params import AlignParams
from cutpipe.align.stage import align_demo
from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.stage import calibrate
from cutpipe.core.artifacts import Store
from cutpipe.core.config import Config, config_from_dict
from cutpipe.ingest.run import run_ingest
from cutpipe.synth import CalibrationParams, DemoParams, generate_calibration, generate_demos
from cutpipe.synth.timing import TimingParams
from tests.align.truth import table_pose_rmse
from tests.calibrate.conftest import pose_error

TIMING = TimingParams(
    camera_offset_s=(0.03, -0.02),
    jitter=0.2,
    drop_fraction=0.05,
    reorder_fraction=0.03,
    duplicate_fraction=0.02,
    cameras_late_s=0.2,
)
CAL = CalibrationParams(
    n_poses=8, dwell_s=0.4, move_s=0.6, scale=0.4, camera_rate_hz=15.0, wrench_rate_hz=200.0
)
DEMO = DemoParams(duration_s=2.5, pad_s=0.3, scale=0.4, camera_rate_hz=15.0, wrench_rate_hz=200.0)


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict, Config, Store]:
    out = tmp_path_factory.mktemp("rig")
    cal = generate_calibration(out, seed=5, params=CAL, timing=TIMING)
    (demo,) = generate_demos(out, seed=5, n_demos=1, params=DEMO, timing=TIMING)
    truth = json.loads(cal.with_name(cal.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_from_dict(
        {"tool": {"T_flange_sensor": truth["T_flange_sensor"]}, "ingest": {"workers": 1}}
    )
    return cal, demo, truth, cfg, Store(out / "store")


def test_disordered_offset_session_calibrates_and_aligns(rig) -> None:  # type: ignore[no-untyped-def]
    cal_rec, demo_rec, truth, cfg, store = rig
    rec, _ = run_ingest(store, cal_rec, cfg)
    timing = rec.report["timing"]
    assert all(c["out_of_order"] > 0 for c in timing.values())
    assert sum(c["duplicates"] for c in timing.values()) > 0
    t = rec.table("flange_pose").column("t_ns").to_numpy()
    assert np.all(np.diff(t) > 0)

    data = calibrate(rec, cfg, CalibrateParams())
    a = data.arrays["calibration"]
    assert data.report["windows"]["used"] == 8
    for k, want in enumerate(TIMING.camera_offset_s, start=1):
        assert abs(float(a[f"time_offset_s_cam{k}"]) - want) < 0.002
    for cam in ("cam1", "cam2"):
        mm, deg = pose_error(a[f"T_world_{cam}"], np.asarray(truth[f"T_world_{cam}"]))
        assert mm < 1.0 and deg < 0.06  # a low-resolution render; the bench has the targets
    assert abs(float(a["mass_kg"]) - truth["mass_kg"]) < 0.002

    demo, _ = run_ingest(store, demo_rec, cfg)
    corrected = align_demo(demo, a, cfg, AlignParams())
    zero = {**a, "time_offset_s_cam1": np.array(0.0), "time_offset_s_cam2": np.array(0.0)}
    uncorrected = align_demo(demo, zero, cfg, AlignParams())
    good = table_pose_rmse(corrected.tables["demo"], demo_rec)
    bad = table_pose_rmse(uncorrected.tables["demo"], demo_rec)
    assert good[0] < 0.6 * bad[0]
    assert corrected.report["time_offset_s"]["cam1"] == pytest.approx(0.03, abs=0.002)
