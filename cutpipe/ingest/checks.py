"""Validation of decoded columns and topic types, in the words of docs/contract.md (Bad input).

Each check raises :class:`IngestError` naming the file, the topic, the column
and the reason; :func:`count_gaps` counts a local problem (dropped samples)
for the stage to report instead.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cutpipe.core.errors import IngestError
from cutpipe.ingest.containers import TopicInfo

__all__ = [
    "StampOrder",
    "check_finite",
    "check_stamps",
    "check_type",
    "count_gaps",
    "expected_types",
    "order_stamps",
]

IMAGE_TYPES = ("sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image")
_INFO = ("sensor_msgs/msg/CameraInfo",)

#: Accepted message types per role (the ``[topics]`` keys of the config).
expected_types: Mapping[str, tuple[str, ...]] = {
    "cam1_image": IMAGE_TYPES,
    "cam2_image": IMAGE_TYPES,
    "cam1_info": _INFO,
    "cam2_info": _INFO,
    "wrench": ("geometry_msgs/msg/WrenchStamped",),
    "flange_pose": ("geometry_msgs/msg/PoseStamped",),
    "flange_pose_tf": ("tf2_msgs/msg/TFMessage",),  # a frame chain on /tf
    "joint_states": ("sensor_msgs/msg/JointState",),
    "arm_damping": ("geometry_msgs/msg/Vector3Stamped",),
    "tool_pose": ("geometry_msgs/msg/PoseStamped",),
}


def check_type(info: TopicInfo, role: str, path: str) -> None:
    """Refuse a topic whose type does not fit its role (see :data:`expected_types`)."""
    accepted = expected_types[role]
    if info.msgtype not in accepted:
        raise IngestError(
            f"{info.topic} in {path}: expected {' or '.join(accepted)}, got {info.msgtype}"
        )


def check_stamps(t_ns: ArrayLike, topic: str, path: str) -> None:
    """Refuse duplicate or decreasing header stamps, naming the first offending index."""
    t = np.asarray(t_ns, dtype=np.int64)
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        i = int(bad[0]) + 1
        kind = "duplicate" if t[i] == t[i - 1] else "non-monotonic"
        raise IngestError(
            f"{topic} in {path}: column t_ns: {kind} header stamp at index {i} "
            f"({t[i - 1]} ns then {t[i]} ns)"
        )


@dataclass(frozen=True)
class StampOrder:
    """How to put a topic's samples in stamp order.

    Attributes
    ----------
    index : array, shape (m,), int64
        The samples to keep, in increasing stamp order.
    out_of_order : int
        Samples whose stamp is earlier than the one received before it.
    duplicates : int
        Exact duplicates dropped (same stamp and same values as a kept sample).
    """

    index: NDArray[np.int64]
    out_of_order: int
    duplicates: int

    def as_dict(self) -> dict[str, int]:
        return {"out_of_order": self.out_of_order, "duplicates": self.duplicates}


def order_stamps(t_ns: ArrayLike, values: ArrayLike, topic: str, path: str) -> StampOrder:
    """Sort a topic's samples by header stamp and drop exact duplicates.

    Messages may arrive out of stamp order (transport reordering): they are
    sorted and counted. A sample repeated with the same stamp and the same
    values is dropped and counted. Two *different* samples with one stamp
    cannot be ordered and are refused.

    Parameters
    ----------
    t_ns : array, shape (n,), int64 ns, in arrival order
    values : array, shape (n, ...), the samples (compared for duplicates; NaN equals NaN)

    Raises
    ------
    IngestError
        For two different samples with the same stamp, naming both indices.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    v = np.asarray(values).reshape(len(t), -1)
    out_of_order = int(np.count_nonzero(np.diff(t) < 0))
    order = np.argsort(t, kind="stable")
    ts = t[order]
    same = np.flatnonzero(np.diff(ts) == 0)
    if same.size:
        a, b = v[order[same]], v[order[same + 1]]
        equal = (a == b) | (_isnan(a) & _isnan(b))
        bad = np.flatnonzero(~equal.all(axis=1))
        if bad.size:
            i, j = sorted((int(order[same[bad[0]]]), int(order[same[bad[0]] + 1])))
            raise IngestError(
                f"{topic} in {path}: column t_ns: samples {i} and {j} have the same header "
                f"stamp ({int(ts[same[bad[0]]])} ns) but different values"
            )
    keep = np.ones(len(t), dtype=bool)
    keep[same + 1] = False
    return StampOrder(order[keep].astype(np.int64), out_of_order, int(same.size))


def _isnan(a: NDArray[np.generic]) -> NDArray[np.bool_]:
    out: NDArray[np.bool_] = (
        np.isnan(a) if np.issubdtype(a.dtype, np.floating) else np.zeros(a.shape, dtype=bool)
    )
    return out


def check_finite(
    values: ArrayLike,
    columns: Sequence[str],
    topic: str,
    path: str,
    *,
    t_ns: ArrayLike | None = None,
) -> None:
    """Refuse NaN or infinite samples, saying how many per column and the first time.

    Parameters
    ----------
    values : array, shape (n,) or (n, len(columns))
    t_ns : array, shape (n,), int64 nanoseconds, optional
        Named for the first bad sample; the index is named otherwise.
    """
    v = np.asarray(values, dtype=np.float64)
    v = v.reshape(len(v), -1) if v.size else v.reshape(0, len(columns))
    bad = ~np.isfinite(v)
    if not bad.any():
        return
    rows = np.flatnonzero(bad.any(axis=1))
    first = int(rows[0])
    when = f"index {first}" + (f", t_ns={int(np.asarray(t_ns)[first])}" if t_ns is not None else "")
    counts = ", ".join(
        f"{int(c)} in {name}" for name, c in zip(columns, bad.sum(axis=0), strict=True) if c
    )
    raise IngestError(f"{topic} in {path}: NaN or infinite samples ({counts}); first at {when}")


def count_gaps(t_ns: ArrayLike, factor: float = 1.5) -> int:
    """The number of gaps longer than ``factor`` times the median sample period.

    A dropped sample is a local problem: the stage goes on and reports this count.
    """
    d = np.diff(np.asarray(t_ns, dtype=np.int64))
    if len(d) < 2:
        return 0
    return int(np.count_nonzero(d > factor * np.median(d)))
