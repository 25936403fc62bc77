"""Validation of decoded columns and topic types, in the words of DESIGN.md's bad-input rules.

Each check raises :class:`IngestError` naming the file, the topic, the column
and the reason; :func:`count_gaps` counts a local problem (dropped samples)
for the stage to report instead.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from cutpipe.core.errors import IngestError
from cutpipe.ingest.containers import TopicInfo

__all__ = ["check_finite", "check_stamps", "check_type", "count_gaps", "expected_types"]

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
    "joint_states": ("sensor_msgs/msg/JointState",),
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
