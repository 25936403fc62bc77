"""The optional ``/human/arm_damping`` topic (geometry_msgs/Vector3Stamped) → a table.

The three damping semi-axes of the demonstrator's arm along x, y, z of the
world W, N·s/m, ≥ 0 (docs/contract.md, Recordings). Refused, naming the topic: a
sample below zero, non-finite values, two different samples with one stamp, a
frame other than the world's (``frame_id`` one of :data:`WORLD_FRAME_IDS`). Out-of-order stamps are
sorted and exact duplicates dropped, counted as on every other topic.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.errors import IngestError
from cutpipe.ingest.checks import check_finite, order_stamps
from cutpipe.ingest.wrench import stamp_ns

__all__ = ["WORLD_FRAME_IDS", "damping_table"]

#: ``header.frame_id`` values taken for the world frame W.
WORLD_FRAME_IDS = ("world", "W", "map", "base", "base_link")


def damping_table(msgs: Sequence[Any], topic: str, where: str) -> tuple[pa.Table, dict[str, int]]:
    """Columns ``t_ns, dx, dy, dz, frame_id`` of the damping messages (rosbags objects).

    Also returns the topic's timing counts (``out_of_order``, ``duplicates``).
    """
    t_ns = np.array([stamp_ns(m) for m in msgs], dtype=np.int64)
    d = np.array([(m.vector.x, m.vector.y, m.vector.z) for m in msgs], dtype=np.float64)
    d = d.reshape(-1, 3)
    check_finite(d, ("dx", "dy", "dz"), topic, where, t_ns=t_ns)
    order = order_stamps(t_ns, d, topic, where)
    t_ns, d = t_ns[order.index], d[order.index]
    frames = sorted({str(m.header.frame_id) for m in msgs})
    wrong = [f for f in frames if f not in WORLD_FRAME_IDS]
    if wrong:
        raise IngestError(
            f"{topic} in {where}: damping in frame {wrong[0]!r}; expected the world frame "
            f"({', '.join(WORLD_FRAME_IDS)}): the semi-axes are along x, y, z of W"
        )
    if np.any(neg := d < 0):
        i, j = (int(a[0]) for a in np.nonzero(neg))
        raise IngestError(
            f"{topic} in {where}: column d{'xyz'[j]}: negative damping {d[i, j]:g} "
            f"N*s/m at index {i} (t_ns={t_ns[i]}); damping semi-axes are >= 0"
        )
    table = pa.table(
        {
            "t_ns": t_ns,
            "dx": d[:, 0],
            "dy": d[:, 1],
            "dz": d[:, 2],
            "frame_id": pa.array([frames[0] if frames else ""] * len(t_ns), pa.string()),
        }
    )
    return table, order.as_dict()
