"""Ingest against the generator's ground truth, and the same content from every container."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pytest

from cutpipe.core.artifacts import InputRef, Store
from cutpipe.core.config import Config
from cutpipe.core.frames import pq_from_transform
from cutpipe.ingest.stage import ingest_params, ingest_recording
from cutpipe.synth import CalibrationParams, generate_calibration, truth_paths

FULL = CalibrationParams(n_poses=4, dwell_s=1.0, move_s=0.8, camera_rate_hz=6.0, scale=1.0)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("calib")
    rec = generate_calibration(out, seed=11, fmt="mcap", params=FULL)
    data = ingest_recording(rec, Config())
    truth = np.load(truth_paths(rec)[1], allow_pickle=False)
    return rec, data, truth


def test_one_row_per_message_of_each_topic(session):
    rec, data, truth = session
    topics = data.report["topics"]
    assert data.tables["wrench"].num_rows == topics["/ft_sensor/wrench"]["count"]
    assert data.tables["flange_pose"].num_rows == topics["/robot/flange_pose"]["count"]
    n_images = (
        topics["/cam1/image_raw/compressed"]["count"]
        + topics["/cam2/image_raw/compressed"]["count"]
    )
    assert data.tables["marker_observations"].num_rows == n_images == len(truth["image_t_ns"])


def observations_against_truth(data, truth):
    obs = data.tables["marker_observations"].to_pydict()
    index = {
        (int(t), int(c)): i
        for i, (t, c) in enumerate(zip(truth["image_t_ns"], truth["image_camera"], strict=True))
    }
    rows = [
        index[(t, 0 if c == "cam1" else 1)] for t, c in zip(obs["t_ns"], obs["camera"], strict=True)
    ]
    return obs, np.array(rows)


def test_marker_found_exactly_where_it_is_visible(session):
    _, data, truth = session
    obs, rows = observations_against_truth(data, truth)
    assert np.array_equal(np.array(obs["detected"]), truth["image_visible"][rows])


def test_marker_pose_accuracy_against_truth(session):
    _, data, truth = session
    obs, rows = observations_against_truth(data, truth)
    det = np.array(obs["detected"])
    p = np.column_stack([obs[a] for a in "xyz"])[det]
    q = np.column_stack([obs[a] for a in ("qw", "qx", "qy", "qz")])[det]
    p_true, q_true = pq_from_transform(truth["image_T_cam_marker"][rows[det]])
    err_mm = 1000 * np.linalg.norm(p - p_true, axis=1)
    err_deg = np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q * q_true, axis=1)), 0, 1)))
    assert np.all(np.linalg.norm(p_true, axis=1) > 0.6)  # a real distance, ~1 m
    assert np.median(err_mm) <= 0.6, np.median(err_mm)
    assert np.median(err_deg) <= 0.2, np.median(err_deg)


def test_wrench_is_raw_and_matches_the_generated_load(session):
    _, data, truth = session
    w = data.tables["wrench"]
    assert set(w.column("frame_id").to_pylist()) == {"ft_sensor"}
    t = w.column("t_ns").to_numpy()
    assert np.array_equal(t, truth["traj_t_ns"])
    f = np.column_stack([w.column(c).to_numpy() for c in ("fx", "fy", "fz", "tx", "ty", "tz")])
    import json

    info = json.loads(truth_paths(session[0])[0].read_text())
    model = (
        truth["gravity_wrench_sensor"]
        + truth["inertial_wrench_sensor"]
        + np.r_[info["force_bias"], info["torque_bias"]]
    )
    resid = f - model
    assert np.all(np.abs(resid.mean(axis=0)) < 0.01)
    assert 0.02 < resid[:, 0].std() < 0.1  # the generator's white noise, nothing else


def test_flange_pose_is_the_true_trajectory(session):
    _, data, truth = session
    fp = data.tables["flange_pose"].to_pydict()
    idx = np.searchsorted(truth["traj_t_ns"], fp["t_ns"])
    assert np.array_equal(truth["traj_t_ns"][idx], fp["t_ns"])
    x = np.column_stack([fp[a] for a in "xyz"])
    q = np.column_stack([fp[a] for a in ("qw", "qx", "qy", "qz")])
    assert np.abs(x - truth["traj_x"][idx]).max() < 1e-4
    assert np.all(np.abs(np.sum(q * truth["traj_quat_wxyz"][idx], axis=1)) > 1 - 1e-8)
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0)  # sign continuous


SMALL = CalibrationParams(
    n_poses=2, dwell_s=0.5, move_s=0.5, camera_rate_hz=4.0, scale=0.5, wrench_rate_hz=200.0
)


def test_every_container_gives_the_same_tables(tmp_path):
    """The same session in all five containers: byte-identical artifact content."""
    hashes = {}
    for i, fmt in enumerate(("mcap", "mcap-ros1", "bag1", "bag2", "bag2-mcap")):
        rec = generate_calibration(tmp_path / fmt, seed=5, fmt=fmt, params=SMALL)
        data = ingest_recording(rec, Config())
        art = Store(tmp_path / "store").write(
            data,
            key=f"{i:064x}",
            params=ingest_params(Config()),
            inputs={"recording": InputRef.of_file(rec)},
        )
        assert all(isinstance(t, pa.Table) for t in data.tables.values())
        # the data files (the content hash also covers each container's own file hash)
        hashes[fmt] = json.dumps(art.manifest["files"], sort_keys=True)
    assert len(set(hashes.values())) == 1, hashes
