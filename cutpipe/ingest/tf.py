"""The robot's flange pose from a frame chain on ``/tf`` and ``/tf_static``.

``[topics] flange_pose = "tf:base_link->tool0"`` names the chain: the
``tf2_msgs/msg/TFMessage`` transforms of ``/tf`` (dynamic) and ``/tf_static``
(static) are collected per edge (parent, child), the path from ``base_link`` down
to ``tool0`` is found through the tree's parent links, and ``T_base_tool`` is
composed at every stamp of the chain's dynamic edges (their union, within the span
all of them cover): each dynamic edge is interpolated there, linearly in position
and by slerp (``scipy.spatial.transform.Slerp``) in rotation. A stamp at which an
edge would be bridged across a gap of more than :data:`MAX_GAP_S` is left out and
counted (a local problem, like a dropped message). The root of the chain is W.

Fatal (IngestError): a chain whose frames are not connected in the tree, a frame
with two parents, a chain without a dynamic edge (the robot never moves), no
stamp left.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from cutpipe.core.errors import IngestError

__all__ = ["MAX_GAP_S", "TF_TOPICS", "TFChain", "compose_chain", "parse_chain"]

#: The topics of the tree: dynamic, static.
TF_TOPICS = ("/tf", "/tf_static")
#: Largest gap between two samples of one edge that is interpolated across, s.
MAX_GAP_S = 0.1
_CHAIN = re.compile(r"tf:([^\s>]+)->([^\s>]+)")

Array = NDArray[np.float64]


def parse_chain(spec: str) -> tuple[str, str] | None:
    """``"tf:base_link->tool0"`` -> ``("base_link", "tool0")``; a topic name -> None."""
    m = _CHAIN.fullmatch(spec)
    return (m.group(1), m.group(2)) if m else None


@dataclass(frozen=True)
class TFChain:
    """The composed chain.

    Attributes
    ----------
    t_ns : array, shape (n,), int64 ns
    p : array, shape (n, 3), m
        Position of the chain's last frame in its first (``T_base_tool``).
    quat_wxyz : array, shape (n, 4)
    report : dict
        The edges used (parent, child, source, samples), the stamps left out.
    """

    t_ns: NDArray[np.int64]
    p: Array
    quat_wxyz: Array
    report: dict[str, Any]


def _frame(name: str) -> str:
    return name.lstrip("/")  # ROS 1 frame ids may carry a leading slash


def _samples(msgs: Iterable[Any]) -> dict[tuple[str, str], list[tuple[int, list[float]]]]:
    edges: dict[tuple[str, str], list[tuple[int, list[float]]]] = {}
    for msg in msgs:
        for ts in msg.transforms:
            st, tr, q = ts.header.stamp, ts.transform.translation, ts.transform.rotation
            t = int(st.sec) * 1_000_000_000 + int(getattr(st, "nanosec", getattr(st, "nsec", 0)))
            key = (_frame(ts.header.frame_id), _frame(ts.child_frame_id))
            edges.setdefault(key, []).append((t, [tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w]))
    return edges


def _path(parents: dict[str, str], base: str, tool: str, spec: str, where: str) -> list[str]:
    """The frames from ``tool`` up to ``base``, reversed: base, ..., tool."""
    path = [tool]
    while path[-1] != base:
        up = parents.get(path[-1])
        if up is None or len(path) > len(parents):
            frames = ", ".join(sorted(set(parents) | set(parents.values()))) or "none"
            raise IngestError(
                f"/tf in {where}: [topics] flange_pose {spec!r}: no chain of transforms from "
                f"{base} to {tool}; name two connected frames of /tf, /tf_static: {frames}"
            )
        path.append(up)
    return path[::-1]


def compose_chain(dynamic: Iterable[Any], static: Iterable[Any], spec: str, where: str) -> TFChain:
    """``T_base_tool`` at every stamp of the chain's dynamic edges.

    Parameters
    ----------
    dynamic, static : iterables of tf2_msgs/msg/TFMessage
        The deserialized messages of ``/tf`` and ``/tf_static``.
    spec : str
        ``tf:<base>-><tool>``.
    where : str
        The recording's name, for messages.
    """
    chain = parse_chain(spec)
    if chain is None:
        raise IngestError(f"{where}: [topics] flange_pose {spec!r}: expected tf:<base>-><tool>")
    base, tool = chain
    dyn, stat = _samples(dynamic), _samples(static)
    parents: dict[str, str] = {}
    for parent, child in [*dyn, *stat]:
        if parents.setdefault(child, parent) != parent:
            raise IngestError(
                f"/tf in {where}: frame {child} has two parents ({parents[child]}, {parent}): "
                "not a tree"
            )
    frames = _path(parents, base, tool, spec, where)
    edges = list(zip(frames[:-1], frames[1:], strict=True))
    moving = [e for e in edges if e in dyn]
    if not moving:
        raise IngestError(
            f"/tf in {where}: the chain {base}->{tool} has no transform on /tf (only static "
            "ones): the flange never moves; record /tf"
        )
    series: dict[tuple[str, str], tuple[NDArray[np.int64], Array]] = {}
    for e in moving:
        rows = sorted(dyn[e], key=lambda r: r[0])
        t = np.array([r[0] for r in rows], dtype=np.int64)
        v = np.array([r[1] for r in rows], dtype=np.float64)
        keep = np.concatenate([[True], np.diff(t) > 0])  # one sample per stamp
        series[e] = (t[keep], v[keep])
    lo = max(int(t[0]) for t, _ in series.values())
    hi = min(int(t[-1]) for t, _ in series.values())
    stamps = np.unique(np.concatenate([t for t, _ in series.values()]))
    stamps = stamps[(stamps >= lo) & (stamps <= hi)]
    ok = np.ones(len(stamps), dtype=bool)
    for t, _ in series.values():
        i = np.clip(np.searchsorted(t, stamps), 1, max(len(t) - 1, 1))
        exact = np.isin(stamps, t)
        gap = (t[i] - t[i - 1]) * 1e-9 if len(t) > 1 else np.zeros(len(stamps))
        ok &= exact | (gap <= MAX_GAP_S)
    stamps = stamps[ok]
    if len(stamps) == 0:
        raise IngestError(
            f"/tf in {where}: the chain {base}->{tool} has no stamp where every transform "
            f"is known within {MAX_GAP_S:g} s: its transforms do not overlap in time"
        )
    T = np.broadcast_to(np.eye(4), (len(stamps), 4, 4)).copy()
    used = []
    for e in edges:
        E = np.broadcast_to(np.eye(4), (len(stamps), 4, 4)).copy()
        if e in series:
            t, v = series[e]
            tq = t.astype(np.float64)
            x = stamps.astype(np.float64)
            rot = Rotation.from_quat(v[:, 3:]) if len(t) > 1 else None
            E[:, :3, :3] = (
                Slerp(tq, rot)(x).as_matrix()
                if rot is not None
                else Rotation.from_quat(v[0, 3:]).as_matrix()
            )
            E[:, :3, 3] = np.column_stack([np.interp(x, tq, v[:, j]) for j in range(3)])
            used.append({"parent": e[0], "child": e[1], "topic": "/tf", "samples": len(t)})
        else:
            v = np.asarray(stat[e][-1][1])
            E[:, :3, :3] = Rotation.from_quat(v[3:]).as_matrix()
            E[:, :3, 3] = v[:3]
            used.append({"parent": e[0], "child": e[1], "topic": "/tf_static", "samples": 1})
        T = T @ E
    q_xyzw = Rotation.from_matrix(T[:, :3, :3]).as_quat(canonical=True)  # w >= 0, as PoseStamped
    report = {
        "chain": f"{base}->{tool}",
        "transforms": used,
        "stamps": int(len(stamps)),
        "left_out_gaps": int((~ok).sum()),
        "max_gap_s": MAX_GAP_S,
    }
    return TFChain(stamps, T[:, :3, 3], q_xyzw[:, [3, 0, 1, 2]], report)
