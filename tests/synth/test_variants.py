"""The generator's pose-source variants in every container: the /tf chain and motion capture."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.config import config_from_dict
from cutpipe.ingest.containers import open_recording
from cutpipe.ingest.stage import ingest_recording
from cutpipe.synth import FORMATS, CalibrationParams, generate_calibration, mocap
from cutpipe.synth.tfchain import TF_CHAIN


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_tf_and_mocap_variant_is_written_and_read_back_in_every_container(
    tmp_path: Path, fmt: str
) -> None:
    p = CalibrationParams(
        n_poses=3, wrench_rate_hz=50.0, flange_pose_tf=True, mocap=True, cameras=False
    )
    rec = generate_calibration(tmp_path, seed=2, params=p, fmt=fmt)
    with open_recording(rec) as r:
        assert r.topics["/tf_static"].count == 1
        assert abs(r.topics["/tf"].count - p.duration_s * p.pose_rate_hz) <= 1
        assert abs(r.topics[mocap.TOPIC].count - p.duration_s * mocap.RATE_HZ) <= 1
        assert not any(t.startswith("/cam") for t in r.topics)
        assert "/robot/flange_pose" not in r.topics
    data = ingest_recording(rec, config_from_dict({"topics": {"flange_pose": TF_CHAIN}}))
    truth = np.load(rec.with_name(rec.name.split(".")[0] + ".truth.npz"))
    fp = data.tables["flange_pose"]
    t = fp.column("t_ns").to_numpy()
    k = np.searchsorted(truth["traj_t_ns"], t)
    assert np.array_equal(truth["traj_t_ns"][k], t)
    x = np.column_stack([fp.column(c).to_numpy() for c in "xyz"])
    np.testing.assert_allclose(x, truth["traj_x"][k], atol=1e-9)
    info = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())["mocap"]
    assert info["mocap_offset_s"] == p.mocap_offset_s and data.tables["tool_pose"].num_rows > 0
