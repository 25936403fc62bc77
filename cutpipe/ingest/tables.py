"""The decoded tables of a recording: wrench, poses, joint states.

Each function checks its samples (finite values, stamp order, plausible ranges;
docs/contract.md, Bad input), sorts them by stamp, drops exact duplicates and
implausible samples, and returns the table with the counts for the report.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.errors import IngestError
from cutpipe.core.frames import continuous_quat_signs
from cutpipe.ingest import decode, plausible

__all__ = ["joint_table", "pose_rows", "pose_table", "wrench_table"]


def wrench_table(
    raws: list[bytes | memoryview], encoding: str, topic: str, where: str, limits: plausible.Limits
) -> tuple[pa.Table, dict[str, Any]]:
    """The ``wrench`` table (S, raw) of the raw messages, and its report."""
    cols = decode.decode_wrench(raws, encoding, topic=topic, path=where)
    if len(cols.t_ns) == 0:
        raise IngestError(f"{topic} in {where}: no readable samples (damaged recording?)")
    names = ("fx", "fy", "fz", "tx", "ty", "tz")
    decode.check_finite(cols.values, names, topic, where, t_ns=cols.t_ns)
    order = decode.order_stamps(cols.t_ns, cols.values, topic, where)
    t_ns, values = cols.t_ns[order.index], cols.values[order.index]
    ranges = np.array([limits.force_range_n] * 3 + [limits.torque_range_nm] * 3)
    keep, dropped = _plausible(values, ranges, limits)
    t_ns, values = t_ns[keep], values[keep]
    table = pa.table(
        {
            "t_ns": t_ns,
            **{n: values[:, i] for i, n in enumerate(names)},
            "frame_id": pa.array([cols.frame_id] * len(t_ns), pa.string()),
        }
    )
    gaps = decode.count_gaps(t_ns)
    period = float(np.median(np.diff(t_ns))) * 1e-9 if len(t_ns) > 1 else float("nan")
    return table, {
        "samples": len(t_ns),
        "gaps": gaps,
        "rate_hz": 1.0 / period,
        "frame_id": cols.frame_id,
        **order.as_dict(),
        "dropped": dropped,
    }


def _plausible(
    values: np.ndarray, ranges: np.ndarray, limits: plausible.Limits, quat_norm: Any = None
) -> tuple[np.ndarray, dict[str, int]]:
    """The rows to keep and the count of implausible ones dropped, per reason."""
    bad = plausible.implausible(values, ranges, limits, quat_norm)
    drop = np.zeros(len(values), dtype=bool)
    for b in bad.values():
        drop |= b
    return ~drop, {reason: int(b.sum()) for reason, b in bad.items()}


def pose_table(
    msgs: list[Any], topic: str, where: str, limits: plausible.Limits
) -> tuple[pa.Table, dict[str, int], dict[str, int]]:
    """The pose table of ``PoseStamped`` messages (see :func:`pose_rows`)."""
    t_ns, p, q = decode.decode_pose_stamped(msgs, topic=topic, path=where)
    o = [m.pose.orientation for m in msgs]
    norm = np.linalg.norm(np.array([(a.x, a.y, a.z, a.w) for a in o]).reshape(-1, 4), axis=1)
    return pose_rows(t_ns, p, q, norm, topic, where, limits)


def pose_rows(
    t_ns: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    norm: np.ndarray,
    topic: str,
    where: str,
    limits: plausible.Limits,
) -> tuple[pa.Table, dict[str, int], dict[str, int]]:
    """A pose table (``flange_pose``, ``tool_pose``): checked, in stamp order, implausible
    samples dropped; with the stamp counts and the drops per reason."""
    decode.check_finite(
        np.hstack([p, q]), ("x", "y", "z", "qw", "qx", "qy", "qz"), topic, where, t_ns=t_ns
    )
    order = decode.order_stamps(t_ns, np.hstack([p, q]), topic, where)
    idx = order.index
    t_ns, p, q, norm = t_ns[idx], p[idx], q[idx], norm[idx]
    keep, dropped = _plausible(p, np.full(3, limits.position_range_m), limits, norm)
    t_ns, p = t_ns[keep], p[keep]
    q = continuous_quat_signs(q[keep])
    cols = {"t_ns": t_ns, "x": p[:, 0], "y": p[:, 1], "z": p[:, 2]}
    cols.update({a: q[:, j] for j, a in enumerate(("qw", "qx", "qy", "qz"))})
    return pa.table(cols), order.as_dict(), dropped


def joint_table(msgs: list[Any], topic: str, where: str) -> tuple[pa.Table, dict[str, int]]:
    """The ``joint_states`` table, in stamp order, and its stamp counts."""
    js = decode.decode_joint_states(msgs, topic=topic, path=where)
    values = np.hstack([js.position, js.velocity, js.effort])
    order = decode.order_stamps(js.t_ns, values, topic, where)
    i = order.index
    n = len(i)
    return pa.table(
        {
            "t_ns": js.t_ns[i],
            "name": [list(js.names)] * n,
            "position": list(js.position[i]),
            "velocity": list(js.velocity[i]),
            "effort": list(js.effort[i]),
        }
    ), order.as_dict()
