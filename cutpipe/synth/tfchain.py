"""The robot's flange pose as a ROS frame chain on ``/tf`` and ``/tf_static``.

Real drivers publish the flange through the tree (``robot_state_publisher``):
``world -> base_link`` (static, identity: the robot base is W), ``base_link ->
link3`` and ``link3 -> link6`` (dynamic, at the robot's rate), ``link6 -> tool0``
(static: the flange E). ``link3`` turns about z and rises and falls with time,
so that the chain must be composed to give ``T_world_flange``: the truth is the
same as the ``PoseStamped`` variant's. Read it with ``[topics] flange_pose =
"tf:base_link->tool0"`` (:data:`TF_CHAIN`).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.frames import (
    invert_transform,
    quat_from_matrix,
    transform_from_pq,
    transform_from_rt,
)
from cutpipe.synth.writers import TF, Stream, TFPayload

__all__ = ["TF_CHAIN", "T_LINK6_TOOL0", "tf_streams"]

#: The ``[topics] flange_pose`` value that reads the chain.
TF_CHAIN = "tf:base_link->tool0"
#: The static flange mount, ``T_link6_tool0``.
T_LINK6_TOOL0 = transform_from_rt(
    Rotation.from_euler("xyz", [0.0, 0.0, 90.0], degrees=True).as_matrix(), [0.0, 0.0, 0.082]
)

Array = NDArray[np.float64]


def _T_base_link3(t_s: Array) -> Array:
    """The first joints' transform: a turn about z and a rise, shape (n, 4, 4)."""
    R = Rotation.from_rotvec(np.outer(0.6 * np.sin(0.7 * t_s) + 0.2, [0.0, 0.0, 1.0]))
    p = np.column_stack([np.zeros_like(t_s), np.zeros_like(t_s), 0.16 + 0.05 * np.cos(0.5 * t_s)])
    return transform_from_pq(p, R.as_quat(scalar_first=True))


def _pq(T: Array) -> tuple[Array, Array]:
    return T[..., :3, 3], quat_from_matrix(T[..., :3, :3])


def tf_streams(
    t0_ns: int, t_ns: NDArray[np.int64], t_s: Array, T_world_flange: Array
) -> tuple[Iterator[tuple[int, TFPayload]], Stream]:
    """The ``/tf`` items at the flange samples and the ``/tf_static`` stream.

    Parameters
    ----------
    t0_ns : int
        Stamp of the static transforms, ns.
    t_ns : array, shape (n,), int64 ns
        Stamps of the robot's samples.
    t_s : array, shape (n,), s
        The same, in seconds from the start (for the joints' motion).
    T_world_flange : array, shape (n, 4, 4)

    Returns
    -------
    tf_items : iterator of (t_ns, TFPayload)
        For a ``/tf`` :class:`~cutpipe.synth.writers.Stream` (delivered like the pose).
    tf_static : Stream
    """
    A = _T_base_link3(t_s)
    B = invert_transform(A) @ T_world_flange @ invert_transform(T_LINK6_TOOL0)
    pa_, qa = _pq(A)
    pb, qb = _pq(B)

    def items() -> Iterator[tuple[int, TFPayload]]:
        for i, t in enumerate(t_ns.tolist()):
            yield (
                t,
                TFPayload(
                    (
                        ("base_link", "link3", pa_[i], qa[i]),
                        ("link3", "link6", pb[i], qb[i]),
                    )
                ),
            )

    ps, qs = _pq(T_LINK6_TOOL0)
    static = TFPayload(
        (
            ("world", "base_link", np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])),
            ("link6", "tool0", ps, qs),
        )
    )
    return items(), Stream("/tf_static", TF, "", iter([(t0_ns, static)]))
