"""Decoding of the contract's messages into numpy columns, with validation.

The wrench (1 kHz) is decoded from raw bytes (:mod:`cutpipe.ingest.wrench`);
the other topics carry few messages and are decoded from rosbags message
objects (:meth:`Recording.deserialize`). Field names follow ROS 2 (``k``,
``d``); the ROS 1 spellings (``K``, ``D``) are accepted too. The checks of
:mod:`cutpipe.ingest.checks` are re-exported here, so that a stage needs only
this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CameraModel, ImageJob
from cutpipe.core.errors import IngestError
from cutpipe.core.frames import continuous_quat_signs, quat_wxyz_from_xyzw
from cutpipe.ingest.checks import (
    IMAGE_TYPES,
    check_finite,
    check_stamps,
    check_type,
    count_gaps,
    expected_types,
    order_stamps,
)
from cutpipe.ingest.wrench import WRENCH_COLUMNS, WrenchColumns, decode_wrench, stamp_ns

__all__ = [
    "WRENCH_COLUMNS",
    "JointStateColumns",
    "PoseColumns",
    "WrenchColumns",
    "camera_model_from_info",
    "check_finite",
    "check_stamps",
    "check_type",
    "count_gaps",
    "decode_joint_states",
    "decode_pose_stamped",
    "decode_wrench",
    "expected_types",
    "image_job_from_msg",
    "order_stamps",
    "stamp_ns",
]

I64 = NDArray[np.int64]
F64 = NDArray[np.float64]


class PoseColumns(NamedTuple):
    """A PoseStamped topic as columns (unpacks as ``t_ns, position, quat_wxyz``).

    Attributes
    ----------
    t_ns : array, shape (n,), int64 nanoseconds (header.stamp)
    position : array, shape (n, 3), metres
    quat_wxyz : array, shape (n, 4)
        Unit norm, sign-continuous along the series.
    """

    t_ns: I64
    position: F64
    quat_wxyz: F64


@dataclass(frozen=True, eq=False)
class JointStateColumns:
    """A JointState topic: ``t_ns`` (n,) int64 ns, ``names`` (J,), and ``position``
    (n, J) rad or m, ``velocity`` (n, J), ``effort`` (n, J) N·m or N; NaN where a
    message leaves the field empty."""

    t_ns: I64
    names: tuple[str, ...]
    position: F64
    velocity: F64
    effort: F64


def decode_pose_stamped(msgs: Sequence[Any], *, topic: str = "", path: str = "") -> PoseColumns:
    """Columns of ``geometry_msgs/msg/PoseStamped`` messages (rosbags objects).

    Quaternions are reordered to ``(w, x, y, z)`` (:func:`quat_wxyz_from_xyzw`),
    normalised and made sign-continuous along the series.

    Raises
    ------
    IngestError
        A quaternion of zero norm.
    """
    t_ns = np.array([stamp_ns(m) for m in msgs], dtype=np.int64)
    position = np.array(
        [(m.pose.position.x, m.pose.position.y, m.pose.position.z) for m in msgs], dtype=np.float64
    ).reshape(-1, 3)
    o = [m.pose.orientation for m in msgs]
    quat_wxyz = quat_wxyz_from_xyzw(np.array([(q.x, q.y, q.z, q.w) for q in o]).reshape(-1, 4))
    norm = np.linalg.norm(quat_wxyz, axis=1)
    if np.any(bad := norm < 1e-9):
        i = int(np.flatnonzero(bad)[0])
        msg = (
            f"{topic} in {path}: column orientation: zero quaternion at index {i} (t_ns={t_ns[i]})"
        )
        raise IngestError(msg)
    quat_wxyz = continuous_quat_signs(quat_wxyz / norm[:, None])
    return PoseColumns(t_ns, position, quat_wxyz)


def decode_joint_states(
    msgs: Sequence[Any], *, topic: str = "", path: str = ""
) -> JointStateColumns:
    """Columns of ``sensor_msgs/msg/JointState`` messages; joint names from the first.

    Raises
    ------
    IngestError
        The joint names change, or a field has a length other than 0 or J.
    """
    names = tuple(msgs[0].name) if msgs else ()
    n, n_joints = len(msgs), len(names)
    cols = {f: np.full((n, n_joints), np.nan) for f in ("position", "velocity", "effort")}
    for i, m in enumerate(msgs):
        if tuple(m.name) != names:
            raise IngestError(
                f"{topic} in {path}: column name: joint names change at index {i} "
                f"({list(names)} then {list(m.name)})"
            )
        for field, col in cols.items():
            v = np.asarray(getattr(m, field), dtype=np.float64)
            if len(v) == n_joints:
                col[i] = v
            elif len(v):
                raise IngestError(
                    f"{topic} in {path}: column {field}: {len(v)} values for "
                    f"{n_joints} joints at index {i}"
                )
    t_ns = np.array([stamp_ns(m) for m in msgs], dtype=np.int64)
    return JointStateColumns(t_ns, names, cols["position"], cols["velocity"], cols["effort"])


_N_COEFFS = {"plumb_bob": 5, "rational_polynomial": 8}


def camera_model_from_info(msg: Any, topic: str, path: str) -> CameraModel:
    """A :class:`CameraModel` from a ``sensor_msgs/msg/CameraInfo`` (ROS 2 or ROS 1 names).

    An empty ``distortion_model`` with no or all-zero coefficients is read as
    undistorted ``plumb_bob``.

    Raises
    ------
    IngestError
        A distortion model other than plumb_bob / rational_polynomial, a coefficient
        count that does not match it, a zero or non-finite K, or a zero image size.
    """
    K = np.asarray(getattr(msg, "k", getattr(msg, "K", ())), dtype=np.float64)
    D = np.asarray(getattr(msg, "d", getattr(msg, "D", ())), dtype=np.float64)
    model = str(msg.distortion_model)
    where = f"{topic} in {path}"
    if model == "" and not np.any(D):
        model, D = "plumb_bob", np.zeros(5)
    if model not in _N_COEFFS:
        raise IngestError(
            f"{where}: column distortion_model: unsupported {model!r} "
            "(accepted: plumb_bob, rational_polynomial)"
        )
    if len(D) != _N_COEFFS[model]:
        raise IngestError(
            f"{where}: column d: {model} needs {_N_COEFFS[model]} coefficients, got {len(D)}"
        )
    if K.shape != (9,) or not np.all(np.isfinite(K)) or K[0] == 0 or K[4] == 0:
        raise IngestError(f"{where}: column k: invalid intrinsic matrix {K.tolist()}")
    if int(msg.width) == 0 or int(msg.height) == 0:
        raise IngestError(f"{where}: column width/height: zero image size {msg.width}x{msg.height}")
    return CameraModel(K.reshape(3, 3), D, int(msg.width), int(msg.height), model)


_RAW_CHANNELS = {"mono8": 1, "bgr8": 3, "rgb8": 3}


def _compressed_fmt(fmt: str) -> str | None:
    """``jpeg`` or ``png`` from a CompressedImage format (``"rgb8; jpeg compressed bgr8"``)."""
    text = fmt.strip().lower()
    if "compresseddepth" in text:
        return None
    codec = text.split(";", 1)[1].split()[0] if ";" in text else text
    return {"jpeg": "jpeg", "jpg": "jpeg", "png": "png"}.get(codec.strip())


def image_job_from_msg(msg: Any, msgtype: str, camera: str, topic: str, path: str) -> ImageJob:
    """An :class:`ImageJob` from a ``CompressedImage`` or ``Image`` message.

    Raises
    ------
    IngestError
        An unsupported type, format or encoding, or a buffer smaller than declared.
    """
    where = f"{topic} in {path}"
    data = bytes(np.asarray(msg.data, dtype=np.uint8).tobytes())
    if msgtype == "sensor_msgs/msg/CompressedImage":
        fmt = _compressed_fmt(str(msg.format))
        if fmt is None:
            raise IngestError(
                f"{where}: column format: unsupported {msg.format!r} (accepted: jpeg, png)"
            )
        if not data:
            raise IngestError(f"{where}: column data: empty image at t_ns={stamp_ns(msg)}")
        return ImageJob(camera, stamp_ns(msg), fmt, data)
    if msgtype == "sensor_msgs/msg/Image":
        enc = str(msg.encoding)
        if enc not in _RAW_CHANNELS:
            raise IngestError(
                f"{where}: column encoding: unsupported {enc!r} (accepted: mono8, bgr8, rgb8)"
            )
        w, h, step = int(msg.width), int(msg.height), int(msg.step)
        if step < w * _RAW_CHANNELS[enc] or len(data) < step * h or w == 0 or h == 0:
            raise IngestError(
                f"{where}: column data: {len(data)} bytes do not hold a {w}x{h} "
                f"{enc} image with step {step}"
            )
        return ImageJob(camera, stamp_ns(msg), enc, data, w, h, step)
    raise IngestError(f"{where}: expected {' or '.join(IMAGE_TYPES)}, got {msgtype}")
