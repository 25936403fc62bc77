"""Every container format: readable, one message per sample, byte-identical reruns."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from cutpipe.synth import FORMATS, generate_calibration, write_recording
from cutpipe.synth.writers import WRENCH, Stream, WrenchPayload

from .conftest import SEED, TINY_CALIBRATION
from .helpers import load_truth, read_messages, stamp_ns, topic_counts, wrench_array


def _tree_bytes(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_format_is_readable_with_one_message_per_sample(fmt: str, tmp_path: Path) -> None:
    rec = generate_calibration(tmp_path, seed=SEED, fmt=fmt, params=TINY_CALIBRATION)
    info, arrays = load_truth(rec)
    msgs = read_messages(rec)
    counts = topic_counts(msgs)
    n_info = int(np.floor(info["duration_s"])) + 1
    assert counts == {
        "/ft_sensor/wrench": info["n_wrench"],
        "/robot/flange_pose": int(np.floor(info["duration_s"] * 100 + 1e-9)) + 1,
        "/cam1/camera_info": n_info,
        "/cam2/camera_info": n_info,
        "/cam1/image_raw/compressed": int(np.sum(arrays["image_camera"] == 0)),
        "/cam2/image_raw/compressed": int(np.sum(arrays["image_camera"] == 1)),
    }
    stamps = [t for _, t, _ in msgs]
    assert stamps == sorted(stamps)
    for _, t, m in msgs:  # log time is the header stamp
        assert stamp_ns(m.header.stamp) == t
    _, w = wrench_array(msgs)
    assert np.all(np.isfinite(w)) and w.shape == (info["n_wrench"], 6)
    cam_info = next(m for topic, _, m in msgs if topic == "/cam1/camera_info")
    K = getattr(cam_info, "k", None)
    K = np.asarray(cam_info.K if K is None else K).reshape(3, 3)
    np.testing.assert_allclose(K, info["cameras"]["cam1"]["K"])
    assert cam_info.distortion_model == "plumb_bob"


@pytest.mark.parametrize("fmt", FORMATS)
def test_same_seed_gives_byte_identical_files(fmt: str, tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    generate_calibration(a, seed=SEED, fmt=fmt, params=TINY_CALIBRATION)
    generate_calibration(b, seed=SEED, fmt=fmt, params=TINY_CALIBRATION)
    files_a = _tree_bytes(a)
    assert len(files_a) >= 3
    assert files_a == _tree_bytes(b)


def test_another_seed_gives_another_scene(tmp_path: Path) -> None:
    a = generate_calibration(tmp_path / "a", seed=1, fmt="mcap", params=TINY_CALIBRATION)
    b = generate_calibration(tmp_path / "b", seed=2, fmt="mcap", params=TINY_CALIBRATION)
    assert load_truth(a)[0]["T_world_cam1"] != load_truth(b)[0]["T_world_cam1"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_failed_write_leaves_nothing_behind(fmt: str, tmp_path: Path) -> None:
    def broken() -> Iterator[tuple[int, WrenchPayload]]:
        yield 1, WrenchPayload(np.zeros(3), np.zeros(3))
        raise RuntimeError("boom")

    target = tmp_path / ("rec.mcap" if fmt.startswith("mcap") else "rec")
    with pytest.raises(RuntimeError, match="boom"):
        write_recording(target, fmt, [Stream("/ft_sensor/wrench", WRENCH, "ft_sensor", broken())])
    assert list(tmp_path.iterdir()) == []
