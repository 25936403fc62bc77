"""Fused pose and compensated wrench against the generator's truth (true calibration)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from cutpipe.align import AlignParams, align_demo
from cutpipe.align.fusion import Measurement, fuse_poses
from cutpipe.align.measurements import camera_streams
from cutpipe.core.frames import quat_from_matrix
from tests.align.conftest import FAST, Demos
from tests.align.truth import (
    calibration_from_truth,
    camera_rmse,
    pose_rmse,
    table_pose_rmse,
    wrench_rmse,
)

SEED = 11


@pytest.fixture(scope="module")
def aligned(demos_of: Callable[..., Demos]) -> list[tuple[Demos, int, object]]:
    d = demos_of(SEED, 2, FAST)
    out = []
    for k, (rec, art) in enumerate(zip(d.recordings, d.artifacts, strict=True)):
        out.append((d, k, align_demo(art, calibration_from_truth(rec), d.config, AlignParams())))
    return out


@pytest.mark.parametrize("k", [0, 1])
def test_fused_pose_meets_the_absolute_target(aligned, k) -> None:  # type: ignore[no-untyped-def]
    d, _, data = aligned[k]
    pos_mm, rot_deg = table_pose_rmse(data.tables["demo"], d.recordings[k])
    assert pos_mm <= 0.3
    assert rot_deg <= 0.1


@pytest.mark.parametrize("k", [0, 1])
def test_fused_pose_beats_the_naive_average(aligned, k) -> None:  # type: ignore[no-untyped-def]
    d, _, data = aligned[k]
    pos_mm, _ = table_pose_rmse(data.tables["demo"], d.recordings[k])
    naive = camera_rmse(d.recordings[k], d.artifacts[k].table("marker_observations"))
    assert pos_mm < 0.5 * naive["naive_average"]


def _fused_at_camera_frames(d: Demos, k: int) -> dict[str, tuple[float, float, float]]:
    """Per camera: (raw RMSE at its frames, fused RMSE at the same instants, fused on a
    grid with that camera alone), mm."""
    rec, art = d.recordings[k], d.artifacts[k]
    cal = calibration_from_truth(rec)
    streams = camera_streams(
        art.table("marker_observations"), art.table("camera_info"),
        {c: cal[f"T_world_{c}"] for c in ("cam1", "cam2")}, cal["T_marker_flange"], 0.06,
    )  # fmt: skip
    p = AlignParams()

    def meas(ss: list) -> Measurement:  # type: ignore[type-arg]
        t = np.concatenate([s.t_ns for s in ss])
        o = np.argsort(t, kind="stable")
        sig = [1.1 * np.sqrt(np.mean(s.reproj_px**2)) for s in ss]
        return Measurement(
            t[o], np.concatenate([np.full(len(s.t_ns), i) for i, s in enumerate(ss)])[o],
            np.concatenate([s.T_world_flange[:, :3, 3] for s in ss])[o],
            np.concatenate([s.T_world_flange[:, :3, :3] for s in ss])[o],
            np.concatenate([s.cov_unit * g**2 for s, g in zip(ss, sig, strict=True)])[o],
        )  # fmt: skip

    both = meas(streams)
    lo, hi = max(s.t_ns[0] for s in streams), min(s.t_ns[-1] for s in streams)
    grid = np.arange(lo, hi, 20_000_000, dtype=np.int64)
    out = {}
    for s in streams:
        m = (s.t_ns >= lo) & (s.t_ns <= hi)
        T = s.T_world_flange[m]
        raw = pose_rmse(s.t_ns[m], T[:, :3, 3], quat_from_matrix(T[:, :3, :3]), rec)[0]
        f = fuse_poses(both, s.t_ns[m], p.accel_noise, p.ang_accel_noise, p.gate_chi2)
        fused = pose_rmse(f.t_ns, f.p_world, quat_from_matrix(f.R_world_flange), rec)[0]
        a = fuse_poses(meas([s]), grid, p.accel_noise, p.ang_accel_noise, p.gate_chi2)
        alone = pose_rmse(a.t_ns, a.p_world, quat_from_matrix(a.R_world_flange), rec)[0]
        out[s.camera] = (raw, fused, alone)
    return out


@pytest.mark.parametrize("k", [0, 1])
def test_fused_pose_is_not_worse_than_the_best_camera(aligned, k) -> None:  # type: ignore[no-untyped-def]
    d, _, data = aligned[k]
    figures = _fused_at_camera_frames(d, k)
    best = min(figures, key=lambda c: figures[c][0])
    raw, fused, alone = figures[best]
    # At the best camera's own frames the fusion is well below its raw error ...
    assert fused <= 0.6 * raw
    # ... and on the output grid, better than that camera filtered alone.
    grid_mm, _ = table_pose_rmse(data.tables["demo"], d.recordings[k])
    assert grid_mm <= alone


@pytest.mark.parametrize("k", [0, 1])
def test_compensated_wrench_meets_the_target(aligned, k) -> None:  # type: ignore[no-untyped-def]
    d, _, data = aligned[k]
    force_n, torque_nm = wrench_rmse(data.tables["demo"], d.recordings[k])
    assert force_n <= 0.1
    assert torque_nm <= 0.01
