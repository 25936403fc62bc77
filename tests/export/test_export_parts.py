"""The pure parts of the export against closed forms and numpy: resampling, slerp, stats."""

from __future__ import annotations

from pathlib import Path

import av
import cv2
import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import ImageJob
from cutpipe.core.frames import quat_slerp
from cutpipe.export import ExportError, resample_demo
from cutpipe.export.cameras import frame_indices
from cutpipe.export.episodes import phase_segments, sample_times
from cutpipe.export.stats import (
    histogram_stats,
    pixel_histogram,
    quantile_from_counts,
    vector_stats,
)
from cutpipe.export.video import VideoFile
from cutpipe.ingest.images import decode_rgb

AXIS = np.array([0.0, 0.6, 0.8])


def _demo(n: int = 51, rate: int = 50, phase: bool = False) -> pa.Table:
    """A demo moving at 0.1 m/s along x, turning at 1 rad/s about AXIS, force = 2 t."""
    t = np.arange(n) / rate
    q = Rotation.from_rotvec(t[:, None] * AXIS).as_quat(scalar_first=True)
    cols = {
        "t_ns": (10**12 + np.arange(n) * (10**9 // rate)).astype(np.int64),
        "x": 0.1 * t, "y": np.zeros(n), "z": np.full(n, 0.2),
        "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3],
        "fx": 2.0 * t, "fy": np.zeros(n), "fz": -np.ones(n),
        "tx": np.zeros(n), "ty": np.zeros(n), "tz": np.zeros(n),
    }  # fmt: skip
    if phase:
        cols["phase"] = ["approach"] * 10 + ["press"] * 20 + ["slice"] * (n - 30)
    return pa.table(cols)


def test_at_half_the_demo_rate_every_other_sample_is_taken() -> None:
    demo = _demo()
    ep = resample_demo(demo, 25, "d")
    assert ep.length == 26
    np.testing.assert_array_equal(ep.t_ns, demo.column("t_ns").to_numpy()[::2])
    np.testing.assert_array_equal(ep.state[:, 0], demo.column("x").to_numpy()[::2])
    np.testing.assert_array_equal(ep.state[:, 3], demo.column("qw").to_numpy()[::2])
    np.testing.assert_array_equal(ep.action[:-1], ep.state[1:, :7])
    np.testing.assert_array_equal(ep.action[-1], ep.state[-1, :7])


def test_between_samples_pose_and_wrench_follow_the_closed_form() -> None:
    ep = resample_demo(_demo(), 30, "d")  # 30 Hz frames fall between 50 Hz samples
    t = (ep.t_ns - ep.t_ns[0]) * 1e-9
    np.testing.assert_allclose(ep.state[:, 0], 0.1 * t, atol=1e-12)
    np.testing.assert_allclose(ep.state[:, 7], 2.0 * t, atol=1e-12)
    want = Rotation.from_rotvec(t[:, None] * AXIS).as_quat(scalar_first=True)
    np.testing.assert_allclose(ep.state[:, 3:7], want, atol=1e-12)


def test_slerp_is_exact_at_keys_and_keeps_the_sign_of_the_series() -> None:
    q = -Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.0]]).as_quat(scalar_first=True)
    out = quat_slerp([0.0, 1.0], q, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(out[[0, 2]], q)
    half = Rotation.from_rotvec([0, 0, 0.5]).as_quat(scalar_first=True)
    np.testing.assert_allclose(out[1], -half, atol=1e-15)


def test_sample_times_are_rounded_nanoseconds_up_to_the_last_sample() -> None:
    t = sample_times(0, 10**9, 30)
    assert len(t) == 31 and t[1] == 33_333_333 and t[2] == 66_666_667 and t[-1] == 10**9
    assert len(sample_times(5, 5 + 10**9 - 1, 30)) == 30
    assert len(sample_times(0, 33_333_333, 30)) == 2  # 33 333 333.3 ns rounds into the span


def test_a_demo_shorter_than_two_frames_is_refused() -> None:
    with pytest.raises(ExportError, match=r"demo d: .* needs at least 2"):
        resample_demo(_demo(n=3), 10, "d")


def test_phase_labels_are_those_of_the_sample_at_or_before_each_frame() -> None:
    ep = resample_demo(_demo(phase=True), 25, "d")
    assert phase_segments(ep.phase) == [
        {"phase": "approach", "from_frame": 0, "to_frame": 5},
        {"phase": "press", "from_frame": 5, "to_frame": 15},
        {"phase": "slice", "from_frame": 15, "to_frame": 26},
    ]
    assert phase_segments(None) is None


def test_frames_take_the_last_image_at_or_before_them() -> None:
    img = np.array([100, 200, 300])
    np.testing.assert_array_equal(
        frame_indices(img, np.array([50, 100, 199, 200, 250, 400])), [0, 0, 0, 1, 1, 2]
    )


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, 255), min_size=1, max_size=300),
    st.sampled_from([0.01, 0.1, 0.5, 0.9, 0.99]),
)
def test_quantiles_from_pixel_counts_equal_numpy(values: list[int], q: float) -> None:
    counts = np.bincount(values, minlength=256)
    assert quantile_from_counts(counts, q) == pytest.approx(np.quantile(values, q), abs=1e-9)


def test_image_stats_are_per_channel_over_the_pixels_in_0_1() -> None:
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, (4, 20, 30, 3), dtype=np.uint8)
    s = histogram_stats(sum(pixel_histogram(f) for f in frames), 4)  # type: ignore[arg-type]
    px = frames.reshape(-1, 3).astype(float) / 255
    for key, want in (("mean", px.mean(0)), ("std", px.std(0)), ("min", px.min(0)),
                      ("q10", np.quantile(px, 0.1, axis=0))):  # fmt: skip
        assert s[key].shape == (3, 1, 1)
        np.testing.assert_allclose(s[key].reshape(3), want, atol=1e-12)
    assert s["count"].tolist() == [4]


def test_vector_stats_are_numpys() -> None:
    x = np.random.default_rng(2).normal(size=(50, 3))
    s = vector_stats(x)
    np.testing.assert_allclose(s["std"], x.std(0))
    np.testing.assert_allclose(s["q99"], np.quantile(x, 0.99, axis=0))
    assert vector_stats(np.arange(5))["mean"].shape == (1,)


def test_images_decode_to_rgb_from_every_supported_encoding() -> None:
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 200, 100, 50
    gray = np.full((4, 6), 77, np.uint8)
    jobs = {
        "rgb8": ImageJob("cam1", 0, "rgb8", rgb.tobytes(), 6, 4, 18),
        "bgr8": ImageJob("cam1", 0, "bgr8", rgb[..., ::-1].tobytes(), 6, 4, 18),
        "png": ImageJob("cam1", 0, "png", cv2.imencode(".png", rgb[..., ::-1])[1].tobytes()),
    }
    for name, job in jobs.items():
        np.testing.assert_array_equal(decode_rgb(job), rgb, err_msg=name)
    mono = decode_rgb(ImageJob("cam1", 0, "mono8", gray.tobytes(), 6, 4, 6))
    assert mono is not None and mono.shape == (4, 6, 3) and (mono == 77).all()
    assert decode_rgb(ImageJob("cam1", 0, "jpeg", b"not a jpeg")) is None


@pytest.mark.parametrize("codec", ["h264", "av1"])
def test_videos_encode_with_pts_at_frame_over_fps(tmp_path: Path, codec: str) -> None:
    v = VideoFile(tmp_path / "v.mp4", 20, 64, 64, codec, 30, 2)
    for k in range(12):
        v.write(np.full((64, 64, 3), 20 * k, np.uint8))
    v.close()
    with av.open(str(tmp_path / "v.mp4")) as c:
        s = c.streams.video[0]
        tb = s.time_base
        frames = [(float(f.pts * tb), f.to_ndarray(format="rgb24").mean()) for f in c.decode(s)]
    assert [t for t, _ in frames] == [k / 20 for k in range(12)]
    means = [m for _, m in frames]
    np.testing.assert_allclose(means, [20 * k for k in range(12)], atol=3)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**12), st.integers(0, 60 * 10**9), st.integers(1, 1000))
def test_sample_times_count_and_spacing(t0: int, span: int, fps: int) -> None:
    t = sample_times(t0, t0 + span, fps)
    assert t[0] == t0 and t[-1] <= t0 + span
    assert round(len(t) * 10**9 / fps) > span  # the next frame would be past the end
    np.testing.assert_allclose(np.diff(t), 1e9 / fps, atol=1.0)
