"""Reading synthetic recordings back in tests."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap_ros1.decoder import DecoderFactory as Ros1DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from cutpipe.synth.truth import truth_paths


def load_truth(recording: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    json_path, npz_path = truth_paths(recording)
    with np.load(npz_path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return json.loads(json_path.read_text()), arrays


def read_messages(recording: Path) -> list[tuple[str, int, Any]]:
    """Every message as ``(topic, log_time_ns, decoded)`` in file order."""
    out: list[tuple[str, int, Any]] = []
    if recording.suffix == ".mcap":
        with recording.open("rb") as fh:
            reader = make_reader(fh, decoder_factories=[Ros2DecoderFactory(), Ros1DecoderFactory()])
            for _, channel, message, msg in reader.iter_decoded_messages(log_time_order=False):
                out.append((channel.topic, message.log_time, msg))
        return out
    store = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([recording], default_typestore=store) as reader:
        for conn, t_ns, raw in reader.messages():
            out.append((conn.topic, t_ns, reader.deserialize(raw, conn.msgtype)))
    return out


def topic_counts(messages: list[tuple[str, int, Any]]) -> Counter[str]:
    return Counter(topic for topic, _, _ in messages)


def wrench_array(messages: list[tuple[str, int, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Stamps (n,) ns and ``fx..tz`` (n, 6) of /ft_sensor/wrench."""
    rows = [(t, m) for topic, t, m in messages if topic == "/ft_sensor/wrench"]
    t = np.array([t for t, _ in rows], dtype=np.int64)
    w = np.array(
        [
            [
                m.wrench.force.x,
                m.wrench.force.y,
                m.wrench.force.z,
                m.wrench.torque.x,
                m.wrench.torque.y,
                m.wrench.torque.z,
            ]
            for _, m in rows
        ]
    )
    return t, w


def stamp_ns(stamp: Any) -> int:
    """A header stamp as int ns (ROS 2 ``sec/nanosec`` or the ROS 1 decoder's ``secs/nsecs``)."""
    if hasattr(stamp, "nanosec"):
        return int(stamp.sec) * 10**9 + int(stamp.nanosec)
    return int(stamp.secs) * 10**9 + int(stamp.nsecs)
