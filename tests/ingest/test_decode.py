"""Decoding to columns: the wrench fast path against rosbags, and every refusal."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cutpipe.core.errors import IngestError
from cutpipe.ingest import decode
from cutpipe.ingest import wrench as wrench_mod
from cutpipe.ingest.containers import TopicInfo
from cutpipe.ingest.decode import (
    camera_model_from_info,
    check_finite,
    check_stamps,
    check_type,
    count_gaps,
    decode_joint_states,
    decode_pose_stamped,
    decode_wrench,
    image_job_from_msg,
)
from tests.ingest.foreign_writers import (
    ROS1,
    ROS2,
    camera_info,
    compressed_image,
    image,
    joint_state,
    make_msg,
    pose,
    ros_dict,
    wrench,
)

WS = "geometry_msgs/msg/WrenchStamped"


def serialize(
    specs: list[dict[str, Any]], encoding: str, little_endian: bool = True
) -> list[bytes]:
    if encoding == "ros1":
        return [bytes(ROS1.serialize_ros1(make_msg(ROS1, WS, ros_dict(s)), WS)) for s in specs]
    return [
        bytes(ROS2.serialize_cdr(make_msg(ROS2, WS, ros_dict(s)), WS, little_endian=little_endian))
        for s in specs
    ]


def msg(spec: dict[str, Any], typ: str, store: Any = ROS2) -> Any:
    return make_msg(store, typ, ros_dict(spec))


def columns_via_rosbags(raws: list[bytes], encoding: str) -> tuple[list[int], list[list[float]]]:
    store, t, v = (ROS1 if encoding == "ros1" else ROS2), [], []
    for raw in raws:
        m: Any = (
            store.deserialize_ros1(raw, WS)
            if encoding == "ros1"
            else store.deserialize_cdr(raw, WS)
        )
        t.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
        f, q = m.wrench.force, m.wrench.torque
        v.append([f.x, f.y, f.z, q.x, q.y, q.z])
    return t, v


# --- wrench fast path -------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ["cdr", "ros1"])
@pytest.mark.parametrize("frame_len", [0, 1, 2, 3, 4, 5, 7, 8, 9, 12, 17, 31])
def test_fast_wrench_path_matches_rosbags_for_every_frame_id_length(
    encoding: str, frame_len: int
) -> None:
    specs = [
        wrench(
            1_000_000_000 * i + 17 * i,
            force=(i, -i, 0.5),
            torque=(1e-9, 2e9, -0.0),
            frame_id="s" * frame_len,
        )
        for i in range(7)
    ]
    raws = serialize(specs, encoding)
    cols = decode_wrench(raws, encoding, topic="/w", path="d.mcap")
    t, v = columns_via_rosbags(raws, encoding)
    assert cols.t_ns.dtype == np.int64 and cols.values.shape == (7, 6)
    assert cols.t_ns.tolist() == t and cols.values.tolist() == v
    assert cols.frame_id == "s" * frame_len


def test_fast_wrench_path_reads_big_endian_cdr_and_memoryviews() -> None:
    specs = [wrench(5_000_000_123 + i, force=(1, 2, 3), frame_id="sensor") for i in range(3)]
    big = serialize(specs, "cdr", little_endian=False)
    little = [memoryview(r) for r in serialize(specs, "cdr")]
    a = decode_wrench(big + little, "cdr", topic="/w", path="d.mcap")
    t, v = columns_via_rosbags(big, "cdr")
    assert a.t_ns.tolist() == t * 2 and a.values.tolist() == v * 2


def test_fast_wrench_path_uses_no_per_message_deserialisation(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def refuse(*_: Any) -> None:
        raise AssertionError("slow path used")

    store = wrench_mod.default_typestore("cdr")
    monkeypatch.setattr(store, "deserialize_cdr", refuse)
    raws = serialize([wrench(i, frame_id="x" * (i % 5 + 1)) for i in range(10)], "cdr")
    decode.decode_wrench(raws[:1] * 3 + raws[5:6], "cdr", topic="/w", path="d")


@pytest.mark.parametrize("encoding", ["cdr", "ros1"])
def test_slow_path_gives_the_same_columns(encoding: str, monkeypatch: pytest.MonkeyPatch) -> None:
    raws = serialize([wrench(3 + i, force=(i, 1, 2), frame_id="abc") for i in range(4)], encoding)
    fast = decode_wrench(raws, encoding, topic="/w", path="d")
    monkeypatch.setattr(
        wrench_mod, "_fast_groups", lambda r, e: ([], np.arange(len(r), dtype=np.int64))
    )
    slow = decode_wrench(raws, encoding, topic="/w", path="d")
    assert slow.t_ns.tolist() == fast.t_ns.tolist() and slow.values.tolist() == fast.values.tolist()
    assert slow.frame_id == fast.frame_id == "abc"


@pytest.mark.parametrize("encoding", ["cdr", "ros1"])
def test_wrench_with_a_broken_layout_is_refused_naming_the_message(encoding: str) -> None:
    raws = serialize([wrench(i) for i in range(3)], encoding)
    broken = bytearray(raws[1])
    broken[12] ^= 0x40  # the frame_id length field
    with pytest.raises(IngestError, match=rf"/ft in d\.bag: message 1 is not a {WS}"):
        decode_wrench([raws[0], bytes(broken), raws[2]], encoding, topic="/ft", path="d.bag")
    with pytest.raises(IngestError, match=r"message 0 is not"):
        decode_wrench([b"\x00\x01\x00\x00abc"], encoding, topic="/ft", path="d.bag")


@pytest.mark.parametrize("encoding", ["cdr", "ros1"])
def test_wrench_frame_id_change_is_refused(encoding: str) -> None:
    raws = serialize(
        [wrench(1, frame_id="S"), wrench(2, frame_id="S"), wrench(3, frame_id="E")]
        + [wrench(4, frame_id="flange")],
        encoding,
    )
    with pytest.raises(
        IngestError,
        match=r"/ft in d\.mcap: column frame_id: frame_id changes "
        r"within the topic \('S' from message 0, 'E' from message 2",
    ):
        decode_wrench(raws, encoding, topic="/ft", path="d.mcap")


def test_empty_wrench_topic_gives_empty_columns() -> None:
    cols = decode_wrench([], "cdr", topic="/w", path="d")
    assert cols.t_ns.shape == (0,) and cols.values.shape == (0, 6) and cols.frame_id == ""


finite = st.floats(allow_nan=False, allow_infinity=True, width=64)


@settings(max_examples=60, deadline=None)
@given(
    encoding=st.sampled_from(["cdr", "ros1"]),
    frame_id=st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=20),
    samples=st.lists(
        st.tuples(
            st.integers(0, 2**31 - 1),
            st.integers(0, 999_999_999),
            st.lists(finite, min_size=6, max_size=6),
        ),
        min_size=1,
        max_size=30,
    ),
)
def test_decode_wrench_inverts_serialisation(
    encoding: str, frame_id: str, samples: list[tuple[int, int, list[float]]]
) -> None:
    specs = [
        wrench(sec * 10**9 + nsec, force=v[:3], torque=v[3:], frame_id=frame_id)
        for sec, nsec, v in samples
    ]
    cols = decode_wrench(serialize(specs, encoding), encoding, topic="/w", path="d")
    assert cols.t_ns.tolist() == [s["stamp_ns"] for s in specs]
    assert cols.values.tolist() == [[*s["force"], *s["torque"]] for s in specs]
    assert cols.frame_id == frame_id


# --- poses, joints, cameras, images -----------------------------------------------------


def test_pose_quaternions_become_unit_wxyz_with_continuous_signs() -> None:
    q = [(0, 0, 0, 2.0), (0, 0, 0, -1.0), (0.6, 0, 0, -0.8)]
    msgs = [
        msg(pose(10 + i, position=(i, 0, 1), quat_xyzw=qi), "geometry_msgs/msg/PoseStamped")
        for i, qi in enumerate(q)
    ]
    cols = decode_pose_stamped(msgs)
    assert cols.t_ns.tolist() == [10, 11, 12] and cols.position[2].tolist() == [2, 0, 1]
    np.testing.assert_allclose(cols.quat_wxyz, [[1, 0, 0, 0], [1, 0, 0, 0], [0.8, -0.6, 0, 0]])


def test_zero_quaternion_is_refused() -> None:
    m = msg(pose(5, quat_xyzw=(0, 0, 0, 0)), "geometry_msgs/msg/PoseStamped")
    with pytest.raises(
        IngestError, match=r"/p in d\.mcap: column orientation: zero quaternion at index 0"
    ):
        decode_pose_stamped([m], topic="/p", path="d.mcap")


def test_joint_states_fill_empty_fields_with_nan() -> None:
    typ = "sensor_msgs/msg/JointState"
    msgs = [msg(joint_state(1, velocity=(1, 2)), typ), msg(joint_state(2, position=()), typ)]
    cols = decode_joint_states(msgs)
    assert cols.names == ("j1", "j2") and cols.t_ns.tolist() == [1, 2]
    assert np.array_equal(cols.position, [[0.1, 0.2], [np.nan, np.nan]], equal_nan=True)
    assert np.array_equal(cols.velocity, [[1, 2], [np.nan, np.nan]], equal_nan=True)
    assert np.isnan(cols.effort).all()


def test_joint_states_refuse_changing_names_and_wrong_lengths() -> None:
    typ = "sensor_msgs/msg/JointState"
    with pytest.raises(IngestError, match=r"/js in d: column name: joint names change at index 1"):
        decode_joint_states(
            [msg(joint_state(1), typ), msg(joint_state(2, name=("a", "b")), typ)],
            topic="/js",
            path="d",
        )
    with pytest.raises(IngestError, match=r"column effort: 1 values for 2 joints at index 0"):
        decode_joint_states([msg(joint_state(1, effort=(3,)), typ)], topic="/js", path="d")


@pytest.mark.parametrize("store", [ROS2, ROS1], ids=["ros2", "ros1"])
def test_camera_info_gives_camera_model(store: Any) -> None:
    m = msg(
        camera_info(1, distortion_model="rational_polynomial", d=range(8)),
        "sensor_msgs/msg/CameraInfo",
        store,
    )
    cam = camera_model_from_info(m, "/cam1/camera_info", "d.bag")
    assert cam.K[0].tolist() == [600, 0, 320] and cam.D.tolist() == list(range(8))
    assert (cam.width, cam.height, cam.distortion_model) == (640, 480, "rational_polynomial")


def test_camera_info_without_model_or_distortion_is_undistorted_plumb_bob() -> None:
    m = msg(camera_info(1, distortion_model="", d=()), "sensor_msgs/msg/CameraInfo")
    cam = camera_model_from_info(m, "/c", "d")
    assert cam.distortion_model == "plumb_bob" and cam.D.tolist() == [0] * 5


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        (
            {"distortion_model": "equidistant"},
            r"column distortion_model: unsupported 'equidistant'",
        ),
        ({"d": (1, 2, 3)}, r"column d: plumb_bob needs 5 coefficients, got 3"),
        ({"k": (0,) * 9}, r"column k: invalid intrinsic matrix \[0\.0, 0\.0"),
        ({"width": 0}, r"column width/height: zero image size 0x480"),
    ],
)
def test_bad_camera_info_is_refused_naming_topic_and_value(
    fields: dict[str, Any], match: str
) -> None:
    m = msg(camera_info(1, **fields), "sensor_msgs/msg/CameraInfo")
    with pytest.raises(IngestError, match=r"/cam2/camera_info in s\.mcap: " + match):
        camera_model_from_info(m, "/cam2/camera_info", "s.mcap")


@pytest.mark.parametrize(
    ("fmt", "want"),
    [
        ("jpeg", "jpeg"),
        ("JPG", "jpeg"),
        ("png", "png"),
        ("rgb8; jpeg compressed bgr8", "jpeg"),
        ("bgr8; png compressed bgr8", "png"),
    ],
)
def test_compressed_image_formats_are_normalised(fmt: str, want: str) -> None:
    m = msg(compressed_image(42, fmt=fmt, data=b"abc"), "sensor_msgs/msg/CompressedImage")
    job = image_job_from_msg(m, "sensor_msgs/msg/CompressedImage", "cam2", "/c", "d")
    assert (job.camera, job.t_ns, job.fmt, job.data) == ("cam2", 42, want, b"abc")


@pytest.mark.parametrize("enc", ["mono8", "bgr8", "rgb8"])
def test_raw_images_keep_their_buffer_layout(enc: str) -> None:
    m = msg(image(7, width=3, height=2, encoding=enc), "sensor_msgs/msg/Image")
    job = image_job_from_msg(m, "sensor_msgs/msg/Image", "cam1", "/c", "d")
    channels = 1 if enc == "mono8" else 3
    assert (job.fmt, job.width, job.height, job.step) == (enc, 3, 2, 3 * channels)
    assert job.data == bytes(range(6 * channels))


@pytest.mark.parametrize(
    ("typ", "spec", "match"),
    [
        ("CompressedImage", compressed_image(1, fmt="tiff"), r"column format: unsupported 'tiff'"),
        (
            "CompressedImage",
            compressed_image(1, fmt="16UC1; compressedDepth png"),
            r"column format: unsupported",
        ),
        ("CompressedImage", compressed_image(1, data=b""), r"column data: empty image"),
        ("Image", image(1, encoding="bayer_rggb8"), r"column encoding: unsupported 'bayer_rggb8'"),
        ("Image", {**image(1), "height": 50}, r"column data: 8 bytes do not hold a 4x50 mono8"),
    ],
)
def test_unsupported_images_are_refused_naming_topic(
    typ: str, spec: dict[str, Any], match: str
) -> None:
    full = f"sensor_msgs/msg/{typ}"
    with pytest.raises(IngestError, match=r"/cam1/x in d\.mcap: " + match):
        image_job_from_msg(msg(spec, full), full, "cam1", "/cam1/x", "d.mcap")


# --- validation -------------------------------------------------------------------------


def test_check_type_names_topic_file_expected_and_found() -> None:
    info = TopicInfo("/ft_sensor/wrench", "std_msgs/msg/String", "cdr", 3)
    want = (
        "/ft_sensor/wrench in demo_03.mcap: expected geometry_msgs/msg/WrenchStamped, "
        "got std_msgs/msg/String"
    )
    with pytest.raises(IngestError) as err:
        check_type(info, "wrench", "demo_03.mcap")
    assert str(err.value) == want
    check_type(TopicInfo("/c", "sensor_msgs/msg/Image", "cdr", 1), "cam2_image", "d")


@pytest.mark.parametrize(
    ("t", "match"),
    [
        ([1, 2, 2, 3], r"duplicate header stamp at index 2 \(2 ns then 2 ns\)"),
        ([1, 5, 3], r"non-monotonic header stamp at index 2 \(5 ns then 3 ns\)"),
    ],
)
def test_check_stamps_refuses_duplicates_and_reversals(t: list[int], match: str) -> None:
    with pytest.raises(IngestError, match=r"/w in d\.bag: column t_ns: " + match):
        check_stamps(np.array(t), "/w", "d.bag")
    check_stamps(np.array([1, 2, 3]), "/w", "d.bag")


def test_check_finite_says_how_many_which_column_and_when() -> None:
    v = np.zeros((5, 6))
    v[3, 0] = np.nan
    v[2, 5] = np.inf
    v[4, 5] = -np.inf
    match = (
        r"/w in d\.mcap: NaN or infinite samples \(1 in fx, 2 in tz\); "
        r"first at index 2, t_ns=120"
    )
    with pytest.raises(IngestError, match=match):
        check_finite(v, decode.WRENCH_COLUMNS, "/w", "d.mcap", t_ns=np.arange(100, 150, 10))
    check_finite(np.ones(3), ["x"], "/w", "d")


def test_count_gaps_counts_gaps_longer_than_factor_times_median_period() -> None:
    t = np.cumsum([0] + [1_000_000] * 10 + [2_000_000] + [1_000_000] * 5 + [5_000_000])
    assert count_gaps(t) == 2
    assert count_gaps(t, factor=3.0) == 1
    assert count_gaps([1, 2]) == 0
