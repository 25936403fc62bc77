"""Recordings written the way other tools write them, for ingest tests.

Each container is written with the tool a lab would use, not with cutpipe:
MCAP ROS 2 with ``mcap_ros2.writer.Writer``, MCAP ROS 1 with
``mcap_ros1.writer.Writer`` (genpy classes from the ROS 1 definitions), ROS 1
bags with ``rosbags.rosbag1.Writer``, ROS 2 bag directories (sqlite3 and mcap
storage) with ``rosbags.rosbag2.Writer``. Message definitions come from the
rosbags Humble (ROS 2) and Noetic (ROS 1) stores, as a real recorder embeds them.

Messages are plain dicts so that tests can describe bad recordings in a line::

    write_foreign(tmp_path / "demo.mcap", "mcap-ros2", [
        wrench(1_000_000, force=(0, 0, float("nan"))),
        wrench(1_000_000),                      # duplicate stamp
        string("/ft_sensor/wrench", "oops"),    # wrong type on a topic
    ])

Keys: ``topic``, ``type`` (short ``WrenchStamped`` or full ``pkg/msg/Type``),
``stamp_ns`` (header.stamp), ``log_ns`` (log time, default the stamp),
``frame_id`` and the type's fields in ROS 2 spelling (``k``, ``d``...);
``force``/``torque`` and ``position``/``quat_xyzw`` are given as tuples.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mcap_ros1._vendor.genpy import Time as GenpyTime
from mcap_ros1._vendor.genpy.dynamic import generate_dynamic
from mcap_ros1.writer import Writer as McapRos1Writer
from mcap_ros2.writer import Writer as McapRos2Writer
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

FORMATS = ("mcap-ros2", "mcap-ros1", "bag1", "bag2-sqlite3", "bag2-mcap")
SUFFIX = {
    "mcap-ros2": ".mcap",
    "mcap-ros1": ".mcap",
    "bag1": ".bag",
    "bag2-sqlite3": "",
    "bag2-mcap": "",
}
_PKG = {
    "WrenchStamped": "geometry_msgs",
    "PoseStamped": "geometry_msgs",
    "CameraInfo": "sensor_msgs",
    "CompressedImage": "sensor_msgs",
    "Image": "sensor_msgs",
    "JointState": "sensor_msgs",
    "String": "std_msgs",
}
ROS2 = get_typestore(Stores.ROS2_HUMBLE)
ROS1 = get_typestore(Stores.ROS1_NOETIC)


# --- message dicts ----------------------------------------------------------------------


def wrench(
    stamp_ns: int,
    force: Sequence[float] = (0.0, 0.0, 0.0),
    torque: Sequence[float] = (0.0, 0.0, 0.0),
    frame_id: str = "ft_sensor",
    topic: str = "/ft_sensor/wrench",
    **kw: Any,
) -> dict[str, Any]:
    return dict(
        topic=topic,
        type="WrenchStamped",
        stamp_ns=stamp_ns,
        frame_id=frame_id,
        force=tuple(force),
        torque=tuple(torque),
        **kw,
    )


def pose(
    stamp_ns: int,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    quat_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    frame_id: str = "world",
    topic: str = "/robot/flange_pose",
    **kw: Any,
) -> dict[str, Any]:
    return dict(
        topic=topic,
        type="PoseStamped",
        stamp_ns=stamp_ns,
        frame_id=frame_id,
        position=tuple(position),
        quat_xyzw=tuple(quat_xyzw),
        **kw,
    )


def camera_info(
    stamp_ns: int,
    topic: str = "/cam1/camera_info",
    width: int = 640,
    height: int = 480,
    k: Sequence[float] = (600, 0, 320, 0, 600, 240, 0, 0, 1),
    d: Sequence[float] = (0.1, -0.05, 0.001, 0.002, 0.0),
    distortion_model: str = "plumb_bob",
    **kw: Any,
) -> dict[str, Any]:
    return dict(
        topic=topic,
        type="CameraInfo",
        stamp_ns=stamp_ns,
        frame_id="cam1",
        width=width,
        height=height,
        k=list(k),
        d=list(d),
        distortion_model=distortion_model,
        **kw,
    )


def compressed_image(
    stamp_ns: int,
    data: bytes = b"\xff\xd8\xff\xe0fakejpeg",
    fmt: str = "jpeg",
    topic: str = "/cam1/image_raw/compressed",
    **kw: Any,
) -> dict[str, Any]:
    return dict(
        topic=topic,
        type="CompressedImage",
        stamp_ns=stamp_ns,
        frame_id="cam1",
        format=fmt,
        data=data,
        **kw,
    )


def image(
    stamp_ns: int,
    width: int = 4,
    height: int = 2,
    encoding: str = "mono8",
    topic: str = "/cam1/image_raw",
    **kw: Any,
) -> dict[str, Any]:
    channels = 1 if encoding in ("mono8", "8UC1") else 3
    step = width * channels
    data = bytes(range(step * height))
    return dict(
        topic=topic,
        type="Image",
        stamp_ns=stamp_ns,
        frame_id="cam1",
        width=width,
        height=height,
        encoding=encoding,
        step=step,
        data=data,
        **kw,
    )


def joint_state(
    stamp_ns: int,
    name: Sequence[str] = ("j1", "j2"),
    position: Sequence[float] = (0.1, 0.2),
    velocity: Sequence[float] = (),
    effort: Sequence[float] = (),
    topic: str = "/joint_states",
    **kw: Any,
) -> dict[str, Any]:
    return dict(
        topic=topic,
        type="JointState",
        stamp_ns=stamp_ns,
        name=list(name),
        position=list(position),
        velocity=list(velocity),
        effort=list(effort),
        **kw,
    )


def string(topic: str, data: str, log_ns: int = 0) -> dict[str, Any]:
    return dict(topic=topic, type="String", data=data, log_ns=log_ns)


# --- conversion -------------------------------------------------------------------------


def full_type(name: str) -> str:
    return name if "/" in name else f"{_PKG[name]}/msg/{name}"


def ros_dict(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The nested ROS 2 field dict of a message spec."""
    skip = {
        "topic",
        "type",
        "stamp_ns",
        "log_ns",
        "frame_id",
        "force",
        "torque",
        "position",
        "quat_xyzw",
    }
    out: dict[str, Any] = {k: v for k, v in spec.items() if k not in skip}
    if "stamp_ns" in spec:
        sec, nsec = divmod(int(spec["stamp_ns"]), 1_000_000_000)
        out["header"] = {
            "stamp": {"sec": sec, "nanosec": nsec},
            "frame_id": spec.get("frame_id", ""),
        }
    vec = ("x", "y", "z", "w")
    if "force" in spec:
        out["wrench"] = {
            "force": dict(zip(vec, spec["force"], strict=False)),
            "torque": dict(zip(vec, spec["torque"], strict=False)),
        }
    if "quat_xyzw" in spec:
        out["pose"] = {
            "position": dict(zip(vec, spec["position"], strict=False)),
            "orientation": dict(zip(vec, spec["quat_xyzw"], strict=True)),
        }
    if spec.get("type") == "PoseStamped" and "position" in spec and "pose" not in out:
        raise ValueError("PoseStamped needs position and quat_xyzw")
    if "position" in spec and "pose" not in out:
        out["position"] = spec["position"]
    return out


def _default(base: str) -> Any:
    return "" if base == "string" else False if base == "bool" else 0


def make_msg(store: Typestore, typename: str, value: Mapping[str, Any]) -> Any:
    """A rosbags message of ``store`` from a nested dict; missing fields get defaults.

    Keys match field names case-insensitively, so ``k`` fills ROS 1's ``K``.
    """
    kwargs: dict[str, Any] = {}
    for fname, (node, detail) in store.fielddefs[typename][1]:
        v = value.get(fname, value.get(fname.lower()))
        if node == 2:  # NAME: nested message
            kwargs[fname] = make_msg(store, detail, v or {})
        elif node == 1:  # BASE
            kwargs[fname] = _default(detail[0]) if v is None else v
        else:  # ARRAY / SEQUENCE
            (enode, edetail), count = detail
            items = list(v) if v is not None else []
            if node == 3 and not items:
                items = [0.0] * count
            if enode == 2:
                kwargs[fname] = [make_msg(store, edetail, x) for x in items]
            elif edetail[0] == "string":
                kwargs[fname] = items
            else:
                buf = np.frombuffer(v, np.uint8) if isinstance(v, bytes) else items
                kwargs[fname] = np.array(buf, dtype=edetail[0])
    return store.types[typename](**kwargs)


def _plain(value: Any) -> Any:
    """A nested dict with ``bytes``/lists, as ``mcap_ros2`` expects."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return list(value)
    return value


def _genpy(obj: Any, cls: Any, classes: Mapping[str, Any]) -> Any:
    """A genpy message of ``cls`` from a rosbags ROS 1 message."""
    kwargs: dict[str, Any] = {}
    for slot, slot_type in zip(cls.__slots__, cls._slot_types, strict=True):
        v = getattr(obj, slot)
        base = slot_type.split("[")[0]
        if slot_type == "time":
            kwargs[slot] = GenpyTime(v.sec, v.nanosec)
        elif base in classes:
            sub = classes[base]
            kwargs[slot] = (
                [_genpy(x, sub, classes) for x in v]
                if "[" in slot_type
                else _genpy(v, sub, classes)
            )
        elif slot_type.startswith("uint8["):
            kwargs[slot] = bytes(np.asarray(v, dtype=np.uint8))
        elif isinstance(v, np.ndarray):
            kwargs[slot] = v.tolist()
        else:
            kwargs[slot] = v
    return cls(**kwargs)


_CLASSES: dict[str, Any] = {}


def _ros1_classes(typ: str) -> Any:
    if typ not in _CLASSES:
        _CLASSES[typ] = generate_dynamic(typ.replace("/msg/", "/"), ROS1.generate_msgdef(typ)[0])
    return _CLASSES[typ]


# --- writing ----------------------------------------------------------------------------


def write_foreign(
    path: Path, fmt: str, messages: Sequence[Mapping[str, Any]], *, chunk_size: int = 1 << 20
) -> Path:
    """Write ``messages`` (dicts, see module doc) to ``path`` in container ``fmt``.

    ``fmt`` is one of :data:`FORMATS`; bag directories are created at ``path``.
    ``chunk_size`` (bytes) applies to the standalone MCAP writers. Returns ``path``.
    """
    rows = [
        (m["topic"], full_type(m["type"]), int(m.get("log_ns", m.get("stamp_ns", 0))), ros_dict(m))
        for m in messages
    ]
    if fmt == "mcap-ros2":
        with path.open("wb") as f, McapRos2Writer(f, chunk_size=chunk_size) as w:
            schemas: dict[str, Any] = {}
            for topic, typ, log_ns, value in rows:
                if typ not in schemas:
                    schemas[typ] = w.register_msgdef(
                        typ, ROS2.generate_msgdef(typ, ros_version=2)[0]
                    )
                w.write_message(
                    topic, schemas[typ], _plain(value), log_time=log_ns, publish_time=log_ns
                )
    elif fmt == "mcap-ros1":
        with path.open("wb") as f, McapRos1Writer(f, chunk_size=chunk_size) as w1:
            for topic, typ, log_ns, value in rows:
                ros1_name = typ.replace("/msg/", "/")
                classes = _ros1_classes(typ)
                msg = _genpy(make_msg(ROS1, typ, value), classes[ros1_name], classes)
                w1.write_message(topic, msg, log_time=log_ns, publish_time=log_ns)
    elif fmt == "bag1":
        with Bag1Writer(path) as b1:
            conns1: dict[str, Any] = {}
            for topic, typ, log_ns, value in rows:
                if topic not in conns1:
                    conns1[topic] = b1.add_connection(topic, typ, typestore=ROS1)
                b1.write(
                    conns1[topic], log_ns, ROS1.serialize_ros1(make_msg(ROS1, typ, value), typ)
                )
    elif fmt in ("bag2-sqlite3", "bag2-mcap"):
        plugin = StoragePlugin.SQLITE3 if fmt == "bag2-sqlite3" else StoragePlugin.MCAP
        with Bag2Writer(path, version=9, storage_plugin=plugin) as b2:
            conns2: dict[str, Any] = {}
            for topic, typ, log_ns, value in rows:
                if topic not in conns2:
                    conns2[topic] = b2.add_connection(topic, typ, typestore=ROS2)
                b2.write(conns2[topic], log_ns, ROS2.serialize_cdr(make_msg(ROS2, typ, value), typ))
    else:
        raise ValueError(f"unknown format {fmt!r}, one of {FORMATS}")
    return path
