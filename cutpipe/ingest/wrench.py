"""``geometry_msgs/msg/WrenchStamped`` from raw bytes to columns, without a message object each.

The wrench is the one high-rate topic (1 kHz). Once the length of frame_id is
known, a WrenchStamped has a fixed layout:

- CDR: 4-byte encapsulation header (``00 01`` little, ``00 00`` big endian),
  int32 sec, uint32 nanosec, uint32 strlen + chars incl. NUL, padding to 8-byte
  alignment counted from after the header, 6 float64;
- ROS 1: uint32 seq, uint32 secs, uint32 nsecs, uint32 strlen + chars (no NUL),
  6 float64, no padding.

:func:`decode_wrench` groups messages by length, joins each group into one
buffer and views it with one numpy structured dtype, after checking the
layout (encapsulation, strlen, NUL). Whatever does not fit is deserialized by
rosbags instead, so odd messages are decoded, or refused, never misread.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.errors import IngestError, library_reason
from cutpipe.ingest.containers import Raw, default_typestore

__all__ = ["WRENCH_COLUMNS", "WrenchColumns", "decode_wrench", "stamp_ns"]

WRENCH_COLUMNS = ("fx", "fy", "fz", "tx", "ty", "tz")
_WRENCH = "geometry_msgs/msg/WrenchStamped"
I64 = NDArray[np.int64]
F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WrenchColumns:
    """A wrench topic as columns.

    Attributes
    ----------
    t_ns : array, shape (n,), int64 nanoseconds (header.stamp)
    values : array, shape (n, 6), float64, N and N·m, order fx fy fz tx ty tz
    frame_id : str
        The frame of every sample (the sensor frame S for raw wrenches).
    """

    t_ns: I64
    values: F64
    frame_id: str


def stamp_ns(msg: Any) -> int:
    """``header.stamp`` of a rosbags message as int nanoseconds."""
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _wrench_dtype(encoding: str, strlen: int, big: bool) -> tuple[np.dtype[Any], int]:
    """Structured dtype of a WrenchStamped message whose frame_id is ``strlen`` bytes long.

    ``strlen`` is the serialized length field (CDR: including the NUL). Returns the
    dtype and the message length it implies.
    """
    order = ">" if big else "<"
    if encoding == "cdr":
        body = 12 + strlen  # sec, nanosec, strlen, chars; alignment counts after the header
        offset = 4 + body + (-body % 8)
        names, offsets = ["sec", "nsec"], [4, 8]
    else:
        offset = 16 + strlen  # seq, secs, nsecs, strlen, chars; no padding in ROS 1
        names, offsets = ["sec", "nsec"], [4, 8]
    sec = f"{order}i4" if encoding == "cdr" else f"{order}u4"
    dtype = np.dtype(
        {
            "names": [*names, "values"],
            "formats": [sec, f"{order}u4", (f"{order}f8", 6)],
            "offsets": [*offsets, offset],
            "itemsize": offset + 48,
        }
    )
    return dtype, offset + 48


def _fast_groups(
    raws: Sequence[Raw], encoding: str
) -> tuple[list[tuple[I64, NDArray[np.uint8], np.dtype[Any], int]], I64]:
    """Split messages into groups of one layout; return the groups and the odd rows."""
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=len(raws))
    groups, odd = [], []
    for length in np.unique(lengths):
        idx = np.flatnonzero(lengths == length)
        buf = b"".join(raws) if len(idx) == len(raws) else b"".join([raws[i] for i in idx.tolist()])
        rows = np.frombuffer(buf, dtype=np.uint8).reshape(len(idx), int(length))
        if length < 64:
            odd.append(idx)
            continue
        if encoding == "cdr":
            big = rows[:, 1] == 0  # encapsulation 0x0000 CDR_BE, 0x0001 CDR_LE
            ok = (rows[:, 0] == 0) & (rows[:, 1] <= 1)
            lens = np.where(big, rows[:, 12:16].view(">u4")[:, 0], rows[:, 12:16].view("<u4")[:, 0])
        else:
            big = np.zeros(len(idx), dtype=bool)
            ok = np.ones(len(idx), dtype=bool)
            lens = rows[:, 12:16].view("<u4")[:, 0]
        keys = lens.astype(np.int64) * 2 + big  # one scalar per layout: strlen and byte order
        for key in np.unique(keys[ok]).tolist():
            strlen, is_big = key // 2, bool(key % 2)
            sel = ok & (keys == key)
            dtype, size = _wrench_dtype(encoding, strlen, is_big)
            fits = size == length and (encoding != "cdr" or strlen > 0)
            if not fits or (encoding == "cdr" and np.any(rows[sel, 15 + strlen] != 0)):
                ok &= ~sel
                continue
            every = bool(sel.all())
            groups.append((idx if every else idx[sel], rows if every else rows[sel], dtype, strlen))
        odd.append(idx[~ok])
    return groups, np.concatenate([np.zeros(0, dtype=np.int64), *odd])


def decode_wrench(raws: Sequence[Raw], encoding: str, *, topic: str, path: str) -> WrenchColumns:
    """Decode serialized ``geometry_msgs/msg/WrenchStamped`` messages to columns.

    Messages are grouped by layout (length, frame_id length, byte order); each group
    is joined and viewed with one numpy structured dtype. Anything that does not fit
    the layout is deserialized with the default typestore instead.

    Parameters
    ----------
    raws : sequence of bytes, length n
        Serialized messages in log-time order.
    encoding : {'cdr', 'ros1'}
    topic, path : str
        Named in errors.

    Raises
    ------
    IngestError
        The frame_id changes within the topic, or a message does not deserialize.
    """
    n = len(raws)
    t_ns = np.empty(n, dtype=np.int64)
    values = np.empty((n, 6), dtype=np.float64)
    frames: dict[str, int] = {}
    groups, odd = _fast_groups(raws, encoding) if n else ([], np.zeros(0, dtype=np.int64))
    for idx, rows, dtype, strlen in groups:
        view = rows.reshape(-1).view(dtype)
        t_ns[idx] = view["sec"].astype(np.int64) * 1_000_000_000 + view["nsec"]
        values[idx] = view["values"]
        names = rows[:, 16 : 16 + strlen - (encoding == "cdr")]
        for first in np.flatnonzero(np.any(names != names[:1], axis=1))[:1]:
            frames.setdefault(bytes(names[first]).decode(errors="replace"), int(idx[first]))
        frames.setdefault(bytes(names[0]).decode(errors="replace"), int(idx[0]))
    store = default_typestore("ros1" if encoding == "ros1" else "cdr")
    for i in odd.tolist():
        try:
            if encoding == "ros1":
                msg: Any = store.deserialize_ros1(raws[i], _WRENCH)
            else:
                msg = store.deserialize_cdr(raws[i], _WRENCH)
        except Exception as err:  # rosbags SerdeError, struct.error, UnicodeDecodeError
            msg_ = f"{topic} in {path}: message {i} is not a {_WRENCH} ({library_reason(err)})"
            raise IngestError(msg_) from err
        f, t = msg.wrench.force, msg.wrench.torque
        t_ns[i] = stamp_ns(msg)
        values[i] = (f.x, f.y, f.z, t.x, t.y, t.z)
        frames.setdefault(msg.header.frame_id, i)
    if len(frames) > 1:
        seen = ", ".join(
            f"{k!r} from message {v}" for k, v in sorted(frames.items(), key=lambda x: x[1])
        )
        raise IngestError(
            f"{topic} in {path}: column frame_id: frame_id changes within the topic ({seen})"
        )
    return WrenchColumns(t_ns, values, next(iter(frames), ""))
