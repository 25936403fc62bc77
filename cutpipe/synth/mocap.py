"""A motion-capture system tracking the knife's rigid body.

The rigid body B is fixed on the tool: ``T_body_flange`` (the flange in B); the
system's frame M is fixed in the world: ``T_world_mocap``. It publishes
``T_mocap_body`` as a ``geometry_msgs/msg/PoseStamped`` (frame ``mocap``) on
``/mocap/knife/pose`` at :data:`RATE_HZ`, with white noise of
:data:`NOISE_M` per axis in position and :data:`NOISE_DEG` per axis in rotation,
stamped on its own clock: ``offset_s`` late (its stamp minus the robot-clock time).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.frames import (
    continuous_quat_signs,
    invert_transform,
    quat_from_matrix,
    transform_from_rt,
)
from cutpipe.synth.writers import POSE, PosePayload, Stream

__all__ = [
    "NOISE_DEG",
    "NOISE_M",
    "RATE_HZ",
    "TOPIC",
    "T_BODY_FLANGE",
    "T_WORLD_MOCAP",
    "stream",
    "with_mocap",
]

TOPIC = "/mocap/knife/pose"
RATE_HZ = 120.0
NOISE_M = 2e-4
NOISE_DEG = 0.1
#: The rigid body's markers sit on the handle, 9 cm behind the flange and turned.
T_BODY_FLANGE = transform_from_rt(
    Rotation.from_rotvec([0.4, -0.3, 1.1]).as_matrix(), [0.03, -0.02, 0.09]
)
#: The system's frame: on the ceiling corner, z up, turned about z.
T_WORLD_MOCAP = transform_from_rt(
    Rotation.from_euler("z", 35, degrees=True).as_matrix(), [-1.2, 0.8, -0.4]
)

PoseFn = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


def stream(
    pose: PoseFn, t0_ns: int, duration_s: float, key: tuple[int, ...], offset_s: float
) -> tuple[Stream, dict[str, Any]]:
    """The motion-capture stream of one session and its truth.

    Parameters
    ----------
    pose : callable
        ``t_s (n,) -> (x_world (n, 3) m, R_world_flange (n, 3, 3))``, the session's motion.
    t0_ns : int
    duration_s : float
    key : tuple of int
        Seeds the noise.
    offset_s : float, s
        The system's clock: its stamp minus the robot-clock time of the pose.
    """
    n = int(np.floor(duration_s * RATE_HZ)) + 1
    t_s = np.arange(n) / RATE_HZ
    x, R = pose(t_s)
    T_wf = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    T_wf[:, :3, :3], T_wf[:, :3, 3] = R, x
    T_mb = invert_transform(T_WORLD_MOCAP) @ T_wf @ invert_transform(T_BODY_FLANGE)
    rng = np.random.default_rng([*key, 7])
    p = T_mb[:, :3, 3] + rng.normal(0.0, NOISE_M, (n, 3))
    dR = Rotation.from_rotvec(rng.normal(0.0, np.deg2rad(NOISE_DEG), (n, 3))).as_matrix()
    q = continuous_quat_signs(quat_from_matrix(dR @ T_mb[:, :3, :3]))
    stamps = t0_ns + np.round((t_s + offset_s) * 1e9).astype(np.int64)

    def items() -> Iterator[tuple[int, PosePayload]]:
        for i, t in enumerate(stamps.tolist()):
            yield t, PosePayload(p[i], q[i])

    truth = {
        "T_world_mocap": T_WORLD_MOCAP.tolist(),
        "T_body_flange": T_BODY_FLANGE.tolist(),
        "mocap_offset_s": offset_s,
        "mocap_rate_hz": RATE_HZ,
        "mocap_noise_m": NOISE_M,
        "mocap_noise_deg": NOISE_DEG,
    }
    return Stream(TOPIC, POSE, "mocap", items()), truth


def with_mocap(
    streams: list[Stream],
    info: dict[str, Any],
    pose: PoseFn,
    t0_ns: int,
    duration_s: float,
    key: tuple[int, ...],
    offset_s: float,
    cameras: bool,
) -> list[Stream]:
    """The session's streams with the motion-capture stream, without the cameras' if not
    ``cameras`` (their images are then never rendered); its truth goes into ``info``."""
    mocap, truth = stream(pose, t0_ns, duration_s, key, offset_s)
    info["mocap"] = truth
    kept = streams if cameras else [s for s in streams if not s.topic.startswith("/cam")]
    return [*kept, mocap]
