"""The export read back with pyarrow, PyAV, pandas and lerobot-doctor, against the demos."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import av
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from lerobot_doctor.dataset_loader import load_dataset
from lerobot_doctor.runner import Severity, run_checks

from cutpipe.export import ExportParams
from cutpipe.export.cameras import frame_indices
from cutpipe.export.episodes import STATE_NAMES
from cutpipe.export.run import run_export
from cutpipe.export.sources import read_camera_images
from cutpipe.ingest.images import decode_rgb
from tests.export.conftest import Demos

CAMS = ("observation.images.cam1", "observation.images.cam2")
STATS_KEYS = {"min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"}


@pytest.fixture(scope="module")
def exported(demos: Demos, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("lerobot") / "ds"
    run_export([demos.aligned.path], out, ExportParams(fps=50, task="cut foam"))
    return out


def _episodes(root: Path) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = pq.read_table(
        root / "meta/episodes/chunk-000/file-000.parquet"
    ).to_pylist()
    return rows


def _hashes(root: Path) -> dict[str, str]:
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def test_the_export_passes_lerobot_doctor(exported: Path) -> None:
    report = run_checks(load_dataset(str(exported)))
    failed = [
        f"{r.name}: {m.message}"
        for r in report.results
        for m in r.messages
        if m.severity == Severity.FAIL
    ]
    assert failed == []
    assert report.codebase_version == "v3.0"


def test_info_json_follows_lerobot_v3(exported: Path, demos: Demos) -> None:
    info = json.loads((exported / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0"
    assert info["total_episodes"] == len(demos.demos) == 3
    assert info["total_frames"] == sum(r["length"] for r in _episodes(exported))
    assert info["splits"] == {"train": "0:3"}
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] == (
        "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
    )
    f = info["features"]
    assert f["observation.state"] == {"dtype": "float32", "shape": [13], "names": list(STATE_NAMES)}
    assert f["action"]["names"] == ["x", "y", "z", "qw", "qx", "qy", "qz"]
    for key in CAMS:
        assert f[key]["dtype"] == "video" and f[key]["names"] == ["height", "width", "channels"]
        assert f[key]["info"]["video.codec"] == "h264"
        assert f[key]["info"]["video.fps"] == 50
    assert [k for k in f][-5:] == [
        "timestamp",
        "frame_index",
        "episode_index",
        "index",
        "task_index",
    ]


def test_every_state_and_action_is_the_demo_sample(exported: Path, demos: Demos) -> None:
    data = pq.read_table(exported / "data/chunk-000/file-000.parquet")
    assert data.schema.field("observation.state").type.list_size == 13
    state = np.array(data.column("observation.state").to_pylist(), dtype=np.float32)
    action = np.array(data.column("action").to_pylist(), dtype=np.float32)
    rows = _episodes(exported)
    assert [r["length"] for r in rows] == [d.report["samples"] for d in demos.demos]
    assert len({r["length"] for r in rows}) == 3  # different lengths
    for row, demo in zip(rows, demos.demos, strict=True):
        a, b = row["dataset_from_index"], row["dataset_to_index"]
        t = demo.table("demo")
        want = np.column_stack([t.column(c).to_numpy() for c in STATE_NAMES]).astype(np.float32)
        np.testing.assert_array_equal(state[a:b], want)
        np.testing.assert_array_equal(action[a : b - 1], want[1:, :7])
        np.testing.assert_array_equal(action[b - 1], want[-1, :7])
        ts = data.column("timestamp").to_numpy()[a:b]
        np.testing.assert_array_equal(ts, (np.arange(b - a) / 50).astype(np.float32))
        assert data.column("frame_index").to_pylist()[a:b] == list(range(b - a))
        assert set(data.column("episode_index").to_pylist()[a:b]) == {row["episode_index"]}
    assert data.column("index").to_pylist() == list(range(data.num_rows))


def test_videos_hold_one_frame_per_row_at_lerobots_timestamps(exported: Path) -> None:
    rows = _episodes(exported)
    for key in CAMS:
        with av.open(str(exported / f"videos/{key}/chunk-000/file-000.mp4")) as c:
            s = c.streams.video[0]
            pts = np.array([float(fr.pts * s.time_base) for fr in c.decode(s)])
        assert len(pts) == sum(r["length"] for r in rows)
        for r in rows:
            frm, to = r[f"videos/{key}/from_timestamp"], r[f"videos/{key}/to_timestamp"]
            assert to - frm == pytest.approx(r["length"] / 50)
            # What LeRobot's decoder asks for: from_timestamp + timestamp, tolerance 1e-4 s.
            query = frm + np.arange(r["length"]) / 50
            sel = pts[(pts >= frm - 1e-9) & (pts < to - 1e-9)]
            np.testing.assert_allclose(sel, query, atol=1e-4)


def test_frames_show_the_last_image_before_them_and_black_for_a_missing_camera(
    exported: Path, demos: Demos
) -> None:
    rows = _episodes(exported)
    side = json.loads((exported / "meta/cutpipe.json").read_text())
    assert side["episodes"][2]["cameras"]["cam2"]["source"] == "missing: black frames"
    for cam in ("cam1", "cam2"):
        key = f"observation.images.{cam}"
        with av.open(str(exported / f"videos/{key}/chunk-000/file-000.mp4")) as c:
            frames = [fr.to_ndarray(format="rgb24") for fr in c.decode(video=0)]
        for ep, (row, rec) in enumerate(zip(rows, demos.recordings, strict=True)):
            got = frames[row["dataset_from_index"] : row["dataset_to_index"]]
            if ep == 2 and cam == "cam2":
                assert max(float(g.mean()) for g in got) < 2.0
                continue
            images = read_camera_images(rec, {cam: f"/{cam}/image_raw/compressed"})[cam]
            t_ns = np.array(demos.demos[ep].table("demo").column("t_ns").to_numpy())
            idx = frame_indices(images.t_ns, t_ns)
            for k in range(0, len(got), 7):
                want = decode_rgb(images.jobs[idx[k]])
                assert want is not None
                h, w = want.shape[:2]
                err = np.abs(got[k][:h, :w].astype(float) - want).mean()
                other = np.abs(got[k][:h, :w].astype(float) - decode_rgb(images.jobs[0])).mean()
                assert err < 3.0, (cam, ep, k, err)  # lossy, but this image
                assert idx[k] == idx[0] or err < other


def test_stats_are_lerobots_keys_and_the_data_figures(exported: Path) -> None:
    stats = json.loads((exported / "meta/stats.json").read_text())
    data = pq.read_table(exported / "data/chunk-000/file-000.parquet")
    state = np.array(data.column("observation.state").to_pylist(), dtype=np.float64)
    assert set(stats) == {*CAMS, "observation.state", "action", "timestamp", "frame_index",
                          "episode_index", "index", "task_index"}  # fmt: skip
    for feat in stats.values():
        assert set(feat) == STATS_KEYS
    s = stats["observation.state"]
    np.testing.assert_allclose(s["mean"], state.mean(0))
    np.testing.assert_allclose(s["q90"], np.quantile(state, 0.9, axis=0))
    assert s["count"] == [len(state)]
    assert np.asarray(stats[CAMS[0]]["mean"]).shape == (3, 1, 1)
    assert 0.0 <= np.min(stats[CAMS[0]]["q01"]) <= np.max(stats[CAMS[0]]["q99"]) <= 1.0
    row = _episodes(exported)[0]
    np.testing.assert_allclose(
        row["stats/observation.state/max"], state[: row["length"]].max(0), rtol=1e-6
    )


def test_tasks_read_back_as_lerobot_reads_them(exported: Path) -> None:
    tasks = pd.read_parquet(exported / "meta/tasks.parquet")
    assert tasks.index.name == "task"
    assert tasks.loc["cut foam"].task_index == 0
    assert tasks.iloc[0].name == "cut foam"


def test_provenance_names_inputs_and_calibration(exported: Path, demos: Demos) -> None:
    side = json.loads((exported / "meta/cutpipe.json").read_text())
    assert side["writer"] == "cutpipe export lerobot"
    for ep, demo in zip(side["episodes"], demos.demos, strict=True):
        assert ep["demo"]["content_hash"] == demo.content_hash
        assert ep["recording"]["content_hash"] == demo_input_hash(demo, "recording")
        assert ep["calibration"]["content_hash"] in side["calibrations"]
        assert ep["phases"] is None
    (cal,) = side["calibrations"].values()
    assert np.asarray(cal["arrays"]["T_world_cam1"]).shape == (4, 4)


def demo_input_hash(demo: Any, name: str) -> str:
    """The content hash of the container behind a demo's recording artifact."""
    from cutpipe.core.artifacts import open_artifact

    rec = open_artifact(Path(demo.manifest["inputs"][name]["path"]))
    return str(rec.manifest["inputs"]["recording"]["content_hash"])


def test_a_re_export_replaces_the_previous_one_byte_for_byte(exported: Path, demos: Demos) -> None:
    before = _hashes(exported)
    run_export([demos.aligned.path], exported, ExportParams(fps=50, task="cut foam"))
    assert _hashes(exported) == before
    assert not [p for p in exported.parent.iterdir() if p.name.startswith(".")]


def test_files_roll_over_and_episodes_point_into_them(
    demos: Demos, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import cutpipe.export.cameras as cameras
    import cutpipe.export.run as run

    monkeypatch.setattr(cameras, "VIDEO_FILES_SIZE_IN_MB", 0)  # a new file per episode
    monkeypatch.setattr(run.layout, "DATA_FILES_SIZE_IN_MB", 0)
    out = tmp_path / "ds"
    run_export([d.path for d in demos.demos], out, ExportParams(fps=25, codec="av1"))
    info = json.loads((out / "meta/info.json").read_text())
    assert info["features"][CAMS[0]]["info"]["video.codec"] == "av1"
    rows = _episodes(out)
    assert [r["data/file_index"] for r in rows] == [0, 1, 2]
    for r in rows:
        data = pq.read_table(
            out / info["data_path"].format(chunk_index=0, file_index=r["data/file_index"])
        )
        assert data.column("index").to_pylist() == list(
            range(r["dataset_from_index"], r["dataset_to_index"])
        )
        for key in CAMS:
            assert r[f"videos/{key}/file_index"] == r["episode_index"]
            assert r[f"videos/{key}/from_timestamp"] == 0.0
            path = out / info["video_path"].format(
                video_key=key, chunk_index=0, file_index=r[f"videos/{key}/file_index"]
            )
            with av.open(str(path)) as c:
                assert sum(1 for _ in c.decode(video=0)) == r["length"]
    report = run_checks(load_dataset(str(out)))
    assert report.overall_severity != Severity.FAIL


def _lerobot_decode(path: Path, timestamps: list[float], tolerance_s: float = 1e-4) -> np.ndarray:
    """LeRobot's ``decode_video_frames_pyav``: seek to the keyframe before the first
    timestamp, decode forward, take the frame nearest each timestamp within tolerance."""
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        c.seek(round(min(timestamps) / s.time_base) - 1, backward=True, any_frame=False, stream=s)
        frames, ts = [], []
        for fr in c.decode(s):
            ts.append(float(fr.pts * s.time_base))
            frames.append(fr.to_ndarray(format="rgb24"))
            if ts[-1] >= max(timestamps):
                break
    dist = np.abs(np.array(timestamps)[:, None] - np.array(ts)[None, :])
    assert (dist.min(axis=1) < tolerance_s).all()
    return np.stack([frames[i] for i in dist.argmin(axis=1)])


def test_lerobot_loading_reads_rows_and_frames(exported: Path, tmp_path: Path) -> None:
    """As ``LeRobotDataset`` loads and indexes a v3.0 dataset: the data through Hugging
    Face ``datasets`` with the features of ``info.json``, a frame's video by its episode's
    file index and ``from_timestamp + timestamp``."""
    from datasets import Dataset, Features, List, Value

    info = json.loads((exported / "meta/info.json").read_text())
    feats = Features(
        {
            k: Value(f["dtype"])
            if f["shape"] == [1]
            else List(Value(f["dtype"]), length=f["shape"][0])
            for k, f in info["features"].items()
            if f["dtype"] != "video"
        }
    )
    data = Dataset.from_parquet(
        [str(p) for p in sorted((exported / "data").glob("*/*.parquet"))],
        features=feats,
        cache_dir=str(tmp_path),
    )
    episodes = Dataset.from_parquet(
        [str(p) for p in sorted((exported / "meta/episodes").glob("*/*.parquet"))],
        cache_dir=str(tmp_path),
    )
    assert len(data) == info["total_frames"] and len(episodes) == info["total_episodes"]
    for idx in (0, 57, len(data) - 1):
        item = data[idx]
        ep = episodes[item["episode_index"]]
        assert ep["dataset_from_index"] <= idx < ep["dataset_to_index"]
        assert len(item["observation.state"]) == 13
        for key in CAMS:
            path = exported / info["video_path"].format(
                video_key=key,
                chunk_index=ep[f"videos/{key}/chunk_index"],
                file_index=ep[f"videos/{key}/file_index"],
            )
            query = ep[f"videos/{key}/from_timestamp"] + item["timestamp"]
            frame = _lerobot_decode(path, [query])[0]
            assert frame.shape == tuple(info["features"][key]["shape"])
            with av.open(str(path)) as c:  # the same frame as decoding the file in order
                k = round(query * info["fps"])
                in_order = next(f for i, f in enumerate(c.decode(video=0)) if i == k)
                np.testing.assert_array_equal(frame, in_order.to_ndarray(format="rgb24"))
