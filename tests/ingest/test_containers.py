"""Every container of the contract reads the same, and every broken one is refused."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from cutpipe.core.errors import IngestError
from cutpipe.ingest.containers import TopicInfo, normalize_msgtype, open_recording
from cutpipe.ingest.decode import (
    camera_model_from_info,
    decode_joint_states,
    decode_pose_stamped,
    decode_wrench,
    image_job_from_msg,
)
from tests.ingest.foreign_writers import (
    FORMATS,
    ROS2,
    SUFFIX,
    camera_info,
    compressed_image,
    image,
    joint_state,
    make_msg,
    pose,
    ros_dict,
    wrench,
    write_foreign,
)

T0 = 1_700_000_000_123_456_789
WRENCH = "/ft_sensor/wrench"


def demo_messages() -> list[dict[str, Any]]:
    msgs = [
        wrench(T0 + i * 1_000_000, force=(i, -1.5, 2.25), torque=(0.1, 0.2, -i / 7))
        for i in range(20)
    ]
    msgs += [
        pose(T0 + i * 10_000_000, position=(i, 2, 3), quat_xyzw=(0, 0, 0.6, 0.8)) for i in range(3)
    ]
    msgs += [
        camera_info(T0),
        compressed_image(T0 + 5, fmt="rgb8; jpeg compressed bgr8"),
        image(T0 + 7, encoding="bgr8"),
        joint_state(T0 + 9),
        joint_state(T0 + 11),
    ]
    return msgs


def write(tmp_path: Path, fmt: str, msgs: list[dict[str, Any]], stem: str = "demo_03") -> Path:
    return write_foreign(tmp_path / f"{stem}{SUFFIX[fmt]}", fmt, msgs)


def decoded(path: Path) -> dict[str, Any]:
    """Everything decoded from a recording, as plain values for comparison."""
    with open_recording(path) as rec:
        rows = list(rec.raw_messages(rec.topics))
        by_topic: dict[str, list[Any]] = {}
        for topic, _, raw in rows:
            by_topic.setdefault(topic, []).append(raw)
        objs = {t: [rec.deserialize(r, t) for r in raws] for t, raws in by_topic.items()}
        w = decode_wrench(
            by_topic[WRENCH], rec.topics[WRENCH].encoding, topic=WRENCH, path=rec.name
        )
        p = decode_pose_stamped(objs["/robot/flange_pose"])
        j = decode_joint_states(objs["/joint_states"])
        cam = camera_model_from_info(objs["/cam1/camera_info"][0], "/cam1/camera_info", rec.name)
        jobs = [
            image_job_from_msg(objs[t][0], rec.topics[t].msgtype, "cam1", t, rec.name)
            for t in ("/cam1/image_raw/compressed", "/cam1/image_raw")
        ]
        return {
            "log_times": [t for _, t, _ in rows],
            "counts": {t: i.count for t, i in rec.topics.items()},
            "types": {t: i.msgtype for t, i in rec.topics.items()},
            "wrench": (w.t_ns.tolist(), w.values.tolist(), w.frame_id),
            "pose": (p.t_ns.tolist(), p.position.tolist(), p.quat_wxyz.tolist()),
            "joints": (j.names, j.position.tolist(), np.isnan(j.velocity).all()),
            "camera": (cam.K.tolist(), cam.D.tolist(), cam.width, cam.height),
            "jobs": jobs,
        }


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    return decoded(write(tmp_path_factory.mktemp("ref"), "bag2-sqlite3", demo_messages()))


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_container_gives_one_row_per_message_in_log_time_order(
    tmp_path: Path, fmt: str
) -> None:
    msgs = demo_messages()
    got = decoded(write(tmp_path, fmt, msgs))
    assert len(got["log_times"]) == len(msgs)
    assert got["log_times"] == sorted(m["stamp_ns"] for m in msgs)
    assert got["counts"][WRENCH] == 20 and got["counts"]["/joint_states"] == 2


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_container_decodes_to_identical_values(
    tmp_path: Path, fmt: str, reference: dict[str, Any]
) -> None:
    got = decoded(write(tmp_path, fmt, demo_messages()))
    assert got == reference
    t_ns, values, frame = got["wrench"]
    assert t_ns[3] == T0 + 3_000_000 and values[3] == [3, -1.5, 2.25, 0.1, 0.2, -3 / 7]
    assert frame == "ft_sensor"
    assert got["pose"][2][0] == pytest.approx([0.8, 0, 0, 0.6])
    assert [j.fmt for j in got["jobs"]] == ["jpeg", "bgr8"]


def test_topics_describe_type_encoding_and_count(tmp_path: Path) -> None:
    with open_recording(write(tmp_path, "mcap-ros1", demo_messages())) as rec:
        assert rec.topics[WRENCH] == TopicInfo(
            WRENCH, "geometry_msgs/msg/WrenchStamped", "ros1", 20
        )
    assert normalize_msgtype("geometry_msgs/WrenchStamped") == "geometry_msgs/msg/WrenchStamped"


@pytest.mark.parametrize("fmt", ["mcap-ros2", "mcap-ros1", "bag1", "bag2-mcap"])
def test_messages_written_out_of_order_come_back_in_log_time_order(
    tmp_path: Path, fmt: str
) -> None:
    stamps = [T0 + k * 1000 for k in (5, 1, 9, 3, 3, 7, 0, 8, 2, 6, 4)]
    msgs = [wrench(t, force=(i, 0, 0)) for i, t in enumerate(stamps)]
    path = write_foreign(tmp_path / f"x{SUFFIX[fmt]}", fmt, msgs, chunk_size=200)
    with open_recording(path) as rec:
        rows = list(rec.raw_messages([WRENCH]))
    assert [t for _, t, _ in rows] == sorted(stamps)
    if fmt.startswith("mcap"):  # ties keep file order, as in the mcap library
        cols = decode_wrench([r for *_, r in rows], rec.topics[WRENCH].encoding, topic="", path="")
        assert cols.values[3:5, 0].tolist() == [3, 4]


def _mcap_without_summary(path: Path, chunked: bool) -> Path:
    typ = "geometry_msgs/msg/WrenchStamped"
    with path.open("wb") as f:
        w = Writer(
            f,
            use_chunking=chunked,
            use_statistics=False,
            use_summary_offsets=False,
            compression=CompressionType.NONE,
        )
        w.start(profile="ros2")
        schema = w.register_schema(
            typ, "ros2msg", ROS2.generate_msgdef(typ, ros_version=2)[0].encode()
        )
        channel = w.register_channel(WRENCH, "cdr", schema)
        for k in (2, 0, 1):
            raw = ROS2.serialize_cdr(make_msg(ROS2, typ, ros_dict(wrench(T0 + k))), typ)
            w.add_message(channel, T0 + k, bytes(raw), T0 + k)
        w.finish()
    return path


@pytest.mark.parametrize("chunked", [True, False])
def test_mcap_without_chunks_or_statistics_is_read_in_order(tmp_path: Path, chunked: bool) -> None:
    with open_recording(_mcap_without_summary(tmp_path / "bare.mcap", chunked)) as rec:
        assert rec.topics[WRENCH].count == 3
        assert [t for _, t, _ in rec.raw_messages([WRENCH])] == [T0, T0 + 1, T0 + 2]


def test_mcap_topic_of_unsupported_encoding_is_refused_only_when_asked_for(tmp_path: Path) -> None:
    path = tmp_path / "json.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        w.add_message(w.register_channel("/notes", "json", 0), 1, b"{}", 1)
        w.finish()
    with open_recording(path) as rec:
        assert rec.topics == {}
        with pytest.raises(
            IngestError, match=r"/notes in json\.mcap: unsupported message encoding 'json'"
        ):
            list(rec.raw_messages(["/notes"]))


def test_missing_topic_is_refused_naming_file_and_topics(tmp_path: Path) -> None:
    with open_recording(write(tmp_path, "mcap-ros2", [wrench(T0)])) as rec:
        with pytest.raises(
            IngestError,
            match=r"demo_03\.mcap: no topic /cam1/camera_info \(topics: /ft_sensor/wrench\)",
        ):
            list(rec.raw_messages(["/cam1/camera_info"]))


def test_undecodable_message_is_refused_naming_topic(tmp_path: Path) -> None:
    with open_recording(write(tmp_path, "bag1", [wrench(T0)])) as rec:
        with pytest.raises(
            IngestError, match=r"/ft_sensor/wrench in demo_03\.bag: cannot deserialize"
        ):
            rec.deserialize(b"\x01\x02", WRENCH)


# --- broken containers ------------------------------------------------------------------


def test_path_that_does_not_exist_is_refused(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match=r"nothere\.mcap: no such file"):
        open_recording(tmp_path / "nothere.mcap")


def test_unknown_extension_is_refused_saying_which_are_accepted(tmp_path: Path) -> None:
    (tmp_path / "demo.db3").write_bytes(b"x")
    with pytest.raises(
        IngestError, match=r"demo\.db3: unknown extension '\.db3' \(accepted: \.mcap, \.bag"
    ):
        open_recording(tmp_path / "demo.db3")


@pytest.mark.parametrize("name", ["empty.mcap", "empty.bag"])
def test_empty_file_is_refused(tmp_path: Path, name: str) -> None:
    (tmp_path / name).write_bytes(b"")
    with pytest.raises(IngestError, match=rf"{name}: empty file"):
        open_recording(tmp_path / name)


@pytest.mark.parametrize("name", ["noise.mcap", "noise.bag"])
def test_random_bytes_are_refused(tmp_path: Path, name: str) -> None:
    (tmp_path / name).write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(IngestError, match=rf"{name}: (not an MCAP file|not a readable ROS 1 bag)"):
        open_recording(tmp_path / name)


def test_directory_without_metadata_is_refused(tmp_path: Path) -> None:
    (tmp_path / "session").mkdir()
    with pytest.raises(IngestError, match=r"session: directory without metadata\.yaml"):
        open_recording(tmp_path / "session")


# A truncated MCAP gives its complete chunks instead: tests/safety/test_mcap_recover.py.
@pytest.mark.parametrize("fmt", ["bag1"])
@pytest.mark.parametrize("keep", [0.3, 0.7, 0.97])
def test_truncated_file_is_refused(tmp_path: Path, fmt: str, keep: float) -> None:
    path = write(tmp_path, fmt, demo_messages())
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(IngestError, match=rf"{path.name}: (truncated or corrupt|not a readable)"):
        with open_recording(path) as rec:
            list(rec.raw_messages(rec.topics))


def test_mcap_with_a_corrupt_chunk_is_refused_during_iteration(tmp_path: Path) -> None:
    msgs = [wrench(T0 + i * 1000, force=(i, i, i)) for i in range(400)]
    path = write_foreign(tmp_path / "demo.mcap", "mcap-ros2", msgs, chunk_size=4000)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with open_recording(path) as rec:  # the summary is intact: opening works
        with pytest.raises(IngestError, match=r"demo\.mcap: truncated or corrupt MCAP"):
            list(rec.raw_messages([WRENCH]))


@pytest.mark.parametrize("fmt", ["bag2-sqlite3", "bag2-mcap"])
def test_ros2_bag_with_corrupt_storage_is_refused(tmp_path: Path, fmt: str) -> None:
    path = write(tmp_path, fmt, demo_messages())
    storage = next(p for p in path.iterdir() if p.name != "metadata.yaml")
    data = storage.read_bytes()
    storage.write_bytes(data[: len(data) // 2])
    with pytest.raises(
        IngestError, match=r"demo_03: (not a readable|truncated or corrupt) ROS 2 bag"
    ):
        with open_recording(path) as rec:
            list(rec.raw_messages(rec.topics))


def test_ros2_bag_with_garbage_metadata_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, "bag2-sqlite3", [wrench(T0)])
    (path / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    with pytest.raises(IngestError, match=r"demo_03/metadata.yaml: not valid YAML \(.* line \d+"):
        open_recording(path)
