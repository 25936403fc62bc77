"""Static windows of the flange pose stream."""

from __future__ import annotations

import numpy as np

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.static import find_static_windows
from cutpipe.core.frames import transform_from_rt
from tests.calibrate.conftest import pose_error
from tests.calibrate.numeric import make_session


def _stream(session):  # type: ignore[no-untyped-def]
    t = session.tables["flange_pose"]
    from cutpipe.core.frames import transform_from_pq

    p = np.column_stack([t.column(a).to_numpy() for a in ("x", "y", "z")])
    q = np.column_stack([t.column(a).to_numpy() for a in ("qw", "qx", "qy", "qz")])
    return t.column("t_ns").to_numpy(), transform_from_pq(p, q)


def test_static_windows_find_every_dwell_with_its_pose(session16) -> None:  # type: ignore[no-untyped-def]
    t_ns, T = _stream(session16)
    windows = find_static_windows(t_ns, T, CalibrateParams()).windows
    assert len(windows) == 16
    assert not any(w.too_short for w in windows)
    for w, T_true in zip(windows, session16.T_world_flange_poses, strict=True):
        mm, deg = pose_error(w.T_world_flange, T_true)
        assert mm < 1e-6 and deg < 1e-6
        assert 0.8 < w.duration_s < 1.2


def test_static_windows_flag_too_short_dwells() -> None:
    s = make_session(seed=1, n_poses=6, dwell_s=0.5, with_cameras=False)
    t_ns, T = _stream(s)
    windows = find_static_windows(t_ns, T, CalibrateParams(min_static_s=0.5)).windows
    assert len(windows) == 6
    assert all(w.too_short for w in windows)
    assert all(w.reject.startswith("too short (0.") for w in windows)
    assert all("< min_static_s 0.50 s" in w.reject for w in windows)
    # At default settings the same 0.5 s dwells are accepted.
    windows = find_static_windows(t_ns, T, CalibrateParams()).windows
    assert len(windows) == 6 and not any(w.reject for w in windows)


def test_static_windows_carry_detections_and_mean_wrench(session16, recording_of) -> None:  # type: ignore[no-untyped-def]
    from cutpipe.calibrate.inputs import read_session

    data = read_session(recording_of(session16))
    assert data.flange_t_ns is not None and data.T_world_flange is not None
    windows = find_static_windows(
        data.flange_t_ns,
        data.T_world_flange,
        CalibrateParams(),
        data.observations,
        data.wrench_t_ns,
        data.wrench_sensor,
    ).windows
    for w in windows:
        assert w.n_detections("cam1") >= 10 and w.n_detections("cam2") >= 10
        assert w.n_wrench >= 150 and w.wrench_sensor is not None


def test_a_still_stream_is_one_window() -> None:
    t_ns = np.arange(300, dtype=np.int64) * 10_000_000
    T = np.repeat(transform_from_rt(np.eye(3), [0.5, 0, 0.3])[None], 300, axis=0)
    (w,) = find_static_windows(t_ns, T, CalibrateParams()).windows
    assert abs(w.duration_s - 0.8 * 2.99) < 1e-6  # TRIM_FRACTION at each end
    (w,) = find_static_windows(t_ns, T, CalibrateParams(trim_s=0.1)).windows
    assert abs(w.duration_s - (2.99 - 0.2)) < 1e-6
