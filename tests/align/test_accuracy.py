"""Fused pose and compensated wrench against the generator's truth (true calibration)."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from cutpipe.align import AlignParams, align_demo
from tests.align.conftest import FAST, Demos
from tests.align.truth import (
    calibration_from_truth,
    camera_rmse,
    fused_at_camera_frames,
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


@pytest.mark.parametrize("k", [0, 1])
def test_fused_pose_is_not_worse_than_the_best_camera(aligned, k) -> None:  # type: ignore[no-untyped-def]
    d, _, data = aligned[k]
    figures = fused_at_camera_frames(d.recordings[k], d.artifacts[k], d.config.marker.size_m)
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
