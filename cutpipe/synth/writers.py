"""Write synthetic streams into the recording containers of the data contract.

Formats: ``mcap`` (standalone MCAP, ROS 2 CDR, ``ros2msg`` schemas),
``mcap-ros1`` (standalone MCAP, ROS 1 encoding, ``ros1msg`` schemas),
``bag1`` (ROS 1 ``.bag``), ``bag2`` (ROS 2 bag directory, sqlite3 storage) and
``bag2-mcap`` (ROS 2 bag directory, mcap storage). Streams are merged in time
order lazily (``heapq.merge``), so images are rendered while they are written;
log time is the header stamp. The output appears atomically: it is written
under a temporary name in the target folder and renamed at the end.
"""

from __future__ import annotations

import heapq
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.msg import denormalize_msgtype
from rosbags.typesys.store import Typestore

from cutpipe.core.camera import CameraModel
from cutpipe.core.frames import quat_xyzw_from_wxyz

__all__ = [
    "FORMATS",
    "CameraInfoPayload",
    "ImagePayload",
    "PosePayload",
    "Vector3Payload",
    "Stream",
    "TFPayload",
    "WrenchPayload",
    "recording_path",
    "write_recording",
]

FORMATS: Final = ("mcap", "mcap-ros1", "bag1", "bag2", "bag2-mcap")

POSE: Final = "geometry_msgs/msg/PoseStamped"
WRENCH: Final = "geometry_msgs/msg/WrenchStamped"
IMAGE: Final = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO: Final = "sensor_msgs/msg/CameraInfo"
VECTOR3: Final = "geometry_msgs/msg/Vector3Stamped"
TF: Final = "tf2_msgs/msg/TFMessage"


@dataclass(frozen=True, eq=False)
class PosePayload:
    """A pose: ``p`` shape (3,) metres, ``quat_wxyz`` shape (4,)."""

    p: NDArray[np.float64]
    quat_wxyz: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WrenchPayload:
    """A wrench: ``force`` shape (3,) N, ``torque`` shape (3,) N·m."""

    force: NDArray[np.float64]
    torque: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Vector3Payload:
    """A stamped vector ``v`` shape (3,) (e.g. the arm damping semi-axes, N·s/m)."""

    v: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ImagePayload:
    """An encoded image (``fmt`` is ``jpeg`` or ``png``)."""

    fmt: str
    data: bytes


@dataclass(frozen=True, eq=False)
class CameraInfoPayload:
    """The intrinsics of a camera."""

    camera: CameraModel


@dataclass(frozen=True, eq=False)
class TFPayload:
    """Transforms of a ``tf2_msgs/msg/TFMessage``: ``(parent, child, p (3,) m, quat_wxyz (4,))``
    each, ``T_parent_child``, all at the item's stamp."""

    transforms: tuple[tuple[str, str, NDArray[np.float64], NDArray[np.float64]], ...]


Payload = (
    PosePayload | WrenchPayload | ImagePayload | CameraInfoPayload | Vector3Payload | TFPayload
)


@dataclass(frozen=True, eq=False)
class Stream:
    """One topic: ``(t_ns, payload)`` items in non-decreasing time order.

    An item may also be ``(log_ns, stamp_ns, payload)``: written at log time
    ``log_ns`` (non-decreasing) with header stamp ``stamp_ns`` (any order).
    ``items`` may be a generator; it is consumed once, while writing.
    """

    topic: str
    msgtype: str
    frame_id: str
    items: Iterable[tuple[int, Payload] | tuple[int, int, Payload]]


def recording_path(out_dir: Path, stem: str, fmt: str) -> Path:
    """Where ``write_recording`` puts recording ``stem`` in format ``fmt``."""
    if fmt in ("mcap", "mcap-ros1"):
        return out_dir / f"{stem}.mcap"
    if fmt == "bag1":
        return out_dir / f"{stem}.bag"
    if fmt in ("bag2", "bag2-mcap"):
        return out_dir / stem
    raise ValueError(f"unknown recording format {fmt!r}; expected one of {', '.join(FORMATS)}")


class _Builder:
    """Build typestore message objects for ROS 1 or ROS 2."""

    def __init__(self, store: Typestore, ros1: bool) -> None:
        self.t = store.types
        self.ros1 = ros1
        self.seq: dict[str, int] = {}

    def header(self, topic: str, t_ns: int, frame_id: str) -> Any:
        stamp = self.t["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        if self.ros1:
            seq = self.seq.get(topic, 0)
            self.seq[topic] = seq + 1
            return self.t["std_msgs/msg/Header"](seq=seq, stamp=stamp, frame_id=frame_id)
        return self.t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

    def _transform(
        self, stream: Stream, t_ns: int, parent: str, child: str, p: Any, quat_wxyz: Any
    ) -> Any:
        t = self.t
        qx, qy, qz, qw = (float(v) for v in quat_xyzw_from_wxyz(quat_wxyz))
        tr = t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](*(float(v) for v in p)),
            rotation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
        )
        return t["geometry_msgs/msg/TransformStamped"](
            header=self.header(stream.topic, t_ns, parent), child_frame_id=child, transform=tr
        )

    def build(self, stream: Stream, t_ns: int, payload: Payload) -> Any:
        h = self.header(stream.topic, t_ns, stream.frame_id)
        t = self.t
        if isinstance(payload, PosePayload):
            qx, qy, qz, qw = (float(v) for v in quat_xyzw_from_wxyz(payload.quat_wxyz))
            px, py, pz = (float(v) for v in payload.p)
            pose = t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=px, y=py, z=pz),
                orientation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
            )
            return t[POSE](header=h, pose=pose)
        if isinstance(payload, WrenchPayload):
            v3 = t["geometry_msgs/msg/Vector3"]
            f = v3(*(float(v) for v in payload.force))
            tau = v3(*(float(v) for v in payload.torque))
            return t[WRENCH](header=h, wrench=t["geometry_msgs/msg/Wrench"](force=f, torque=tau))
        if isinstance(payload, TFPayload):
            return t[TF](transforms=[self._transform(stream, t_ns, *x) for x in payload.transforms])
        if isinstance(payload, Vector3Payload):
            vec = t["geometry_msgs/msg/Vector3"](*(float(v) for v in payload.v))
            return t[VECTOR3](header=h, vector=vec)
        if isinstance(payload, ImagePayload):
            data = np.frombuffer(payload.data, dtype=np.uint8)
            return t[IMAGE](header=h, format=payload.fmt, data=data)
        cam = payload.camera
        K = np.asarray(cam.K, dtype=np.float64)
        arrays = {
            "D": np.asarray(cam.D, dtype=np.float64),
            "K": K.reshape(9),
            "R": np.eye(3).reshape(9),
            "P": np.hstack([K, np.zeros((3, 1))]).reshape(12),
        }
        if not self.ros1:
            arrays = {k.lower(): v for k, v in arrays.items()}
        roi = t["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        return t[CAMERA_INFO](
            header=h,
            height=cam.height,
            width=cam.width,
            distortion_model=cam.distortion_model,
            binning_x=0,
            binning_y=0,
            roi=roi,
            **arrays,
        )


def _merged(streams: list[Stream]) -> Iterator[tuple[int, int, int, Payload]]:
    """``(log time, stream index, header stamp, payload)`` in log-time order."""

    def tagged(i: int, s: Stream) -> Iterator[tuple[int, int, int, Payload]]:
        for item in s.items:
            if len(item) == 3:
                yield int(item[0]), i, int(item[1]), item[2]
            else:
                yield int(item[0]), i, int(item[0]), item[1]

    gens = [tagged(i, s) for i, s in enumerate(streams)]
    return heapq.merge(*gens, key=lambda item: (item[0], item[1]))


def _ros1_store() -> Typestore:
    """ROS 1 Noetic's types, with ``tf2_msgs/msg/TFMessage`` (rosbags' Noetic store lacks it)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF))
    return store


def _write_mcap(path: Path, streams: list[Stream], ros1: bool) -> None:
    from mcap.writer import Writer

    store = _ros1_store() if ros1 else get_typestore(Stores.ROS2_HUMBLE)
    builder = _Builder(store, ros1)
    with path.open("wb") as fh:
        writer = Writer(fh)
        writer.start(profile="ros1" if ros1 else "ros2", library="cutpipe.synth")
        schemas: dict[str, int] = {}
        channels = []
        for s in streams:
            if s.msgtype not in schemas:
                msgdef, _ = store.generate_msgdef(s.msgtype, ros_version=1 if ros1 else 2)
                name = denormalize_msgtype(s.msgtype) if ros1 else s.msgtype
                enc = "ros1msg" if ros1 else "ros2msg"
                schemas[s.msgtype] = writer.register_schema(name, enc, msgdef.encode())
            channels.append(
                writer.register_channel(s.topic, "ros1" if ros1 else "cdr", schemas[s.msgtype])
            )
        seqs = [0] * len(streams)
        for t_ns, i, stamp, payload in _merged(streams):
            msg = builder.build(streams[i], stamp, payload)
            if ros1:
                data = bytes(store.serialize_ros1(msg, streams[i].msgtype))
            else:
                data = bytes(store.serialize_cdr(msg, streams[i].msgtype))
            writer.add_message(
                channels[i], log_time=t_ns, data=data, publish_time=t_ns, sequence=seqs[i]
            )
            seqs[i] += 1
        writer.finish()  # type: ignore[no-untyped-call]


def _write_bag1(path: Path, streams: list[Stream]) -> None:
    store = _ros1_store()
    builder = _Builder(store, ros1=True)
    with Bag1Writer(path) as writer:
        conns = [writer.add_connection(s.topic, s.msgtype, typestore=store) for s in streams]
        for t_ns, i, stamp, payload in _merged(streams):
            msg = builder.build(streams[i], stamp, payload)
            writer.write(conns[i], t_ns, store.serialize_ros1(msg, streams[i].msgtype))


def _write_bag2(path: Path, streams: list[Stream], plugin: StoragePlugin) -> None:
    store = get_typestore(Stores.ROS2_HUMBLE)
    builder = _Builder(store, ros1=False)
    with Bag2Writer(path, version=9, storage_plugin=plugin) as writer:
        conns = [writer.add_connection(s.topic, s.msgtype, typestore=store) for s in streams]
        for t_ns, i, stamp, payload in _merged(streams):
            msg = builder.build(streams[i], stamp, payload)
            writer.write(conns[i], t_ns, store.serialize_cdr(msg, streams[i].msgtype))


def _replace(src: Path, dst: Path) -> None:
    """Move ``src`` to ``dst``; an earlier ``dst`` is removed only once ``src`` is in place."""
    if dst.is_dir() and not dst.is_symlink():
        old = dst.with_name(f".{dst.name}.old-{os.getpid()}")
        dst.rename(old)
        src.rename(dst)
        shutil.rmtree(old)
    else:
        os.replace(src, dst)


def write_recording(path: Path, fmt: str, streams: Iterable[Stream]) -> Path:
    """Write streams into one recording, atomically.

    Parameters
    ----------
    path : Path
        The recording: a file for ``mcap``, ``mcap-ros1``, ``bag1``; a
        directory for ``bag2``, ``bag2-mcap`` (see :func:`recording_path`).
    fmt : str
        One of :data:`FORMATS`.
    streams : iterable of Stream
        Each topic's items in time order; consumed once.

    Returns
    -------
    Path
        ``path``.
    """
    writers: dict[str, Callable[[Path, list[Stream]], None]] = {
        "mcap": lambda p, s: _write_mcap(p, s, ros1=False),
        "mcap-ros1": lambda p, s: _write_mcap(p, s, ros1=True),
        "bag1": _write_bag1,
        "bag2": lambda p, s: _write_bag2(p, s, StoragePlugin.SQLITE3),
        "bag2-mcap": lambda p, s: _write_bag2(p, s, StoragePlugin.MCAP),
    }
    if fmt not in writers:
        raise ValueError(f"unknown recording format {fmt!r}; expected one of {', '.join(FORMATS)}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_dir = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    try:
        # A bag2 directory names its storage file after itself: write it under its own name.
        tmp = tmp_dir / path.name
        writers[fmt](tmp, list(streams))
        _replace(tmp, path)
    finally:
        shutil.rmtree(tmp_dir, ignore_errors=True)
    return path
