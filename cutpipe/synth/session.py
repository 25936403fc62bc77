"""Record one synthetic session: sample a motion into streams, write, keep the truth.

Shared by :mod:`cutpipe.synth.calibration` and :mod:`cutpipe.synth.demos`.
Randomness of a session comes from ``np.random.default_rng([*key, tag])``
with ``key`` naming the session (e.g. ``(seed, 1)`` for the calibration) and
``tag`` the purpose (0 wrench noise, 1 camera phases, 10 + k camera k
rendering); camera backgrounds belong to the scene (``[seed, 5, k]``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.camera import CAMERAS
from cutpipe.core.frames import continuous_quat_signs, quat_from_matrix, transform_from_pq
from cutpipe.synth.motion import Motion, acceleration_world
from cutpipe.synth.scene import Scene
from cutpipe.synth.sensors import (
    ImageRenderParams,
    T_cam_marker_series,
    camera_frame_times_ns,
    contact_wrench_flange,
    contact_wrench_sensor,
    gravity_wrench_sensor,
    image_frames,
    load_wrench_sensor,
    make_background,
)
from cutpipe.synth.timing import TimingParams, disorder, sample_times
from cutpipe.synth.writers import (
    CAMERA_INFO,
    IMAGE,
    POSE,
    TF,
    WRENCH,
    CameraInfoPayload,
    ImagePayload,
    Payload,
    PosePayload,
    Stream,
    WrenchPayload,
)

__all__ = ["Progress", "SessionSpec", "record_session"]

Array = NDArray[np.float64]
ForceFn = Callable[[Array], Array]
OcclusionFn = Callable[[int, NDArray[np.int64]], NDArray[np.bool_]]

#: Dense truth grid, ns.
TRUTH_STEP_NS = 1_000_000


class Progress(Protocol):
    """Progress reporting while images are rendered."""

    def start(self, label: str, total: int) -> None:
        """A recording with ``total`` images begins."""

    def advance(self, n: int) -> None:
        """``n`` more images are done."""


@dataclass(frozen=True, eq=False)
class SessionSpec:
    """What to record.

    Attributes
    ----------
    key : tuple of int
        Seeds the session's random generators.
    t0_ns : int
        Stamp of the first sample, ns.
    motion : Motion
    contact_force_world : callable or None
        ``t_s (n,) -> force (n, 3)`` N in W at the blade point.
    inertial : bool
        Add ``−m a`` to the sensor load.
    flange_pose_topic : bool
        Publish ``/robot/flange_pose`` (calibration sessions).
    flange_pose_tf : bool
        ... as a frame chain on ``/tf`` and ``/tf_static`` instead
        (:mod:`cutpipe.synth.tfchain`; read with ``[topics] flange_pose =
        "tf:base_link->tool0"``).
    occluded : callable or None
        ``(camera index, t_ns (n,)) -> bool (n,)``: frames hidden by a hand
        (true robot-clock times).
    timing : TimingParams
        Clock offsets, jitter, drops, reordering, late starts (default: none).
    """

    key: tuple[int, ...]
    t0_ns: int
    motion: Motion
    camera_rate_hz: float
    wrench_rate_hz: float
    pose_rate_hz: float
    force_noise_n: float
    torque_noise_nm: float
    render: ImageRenderParams
    min_cos: float = 0.3
    contact_force_world: ForceFn | None = None
    inertial: bool = False
    flange_pose_topic: bool = False
    flange_pose_tf: bool = False
    occluded: OcclusionFn | None = None
    timing: TimingParams = TimingParams()


def _times(
    spec: SessionSpec, rate_hz: float, phase_s: float, tag: int, start_s: float, stop_s: float
) -> NDArray[np.int64]:
    """True sample times of one stream (the ideal grid when the timing is ideal)."""
    duration = spec.motion.duration_s
    if spec.timing == TimingParams():
        return camera_frame_times_ns(spec.t0_ns, duration, rate_hz, phase_s)
    rng = np.random.default_rng([*spec.key, 2, tag])
    return sample_times(spec.t0_ns, duration, rate_hz, phase_s, spec.timing, rng, start_s, stop_s)


def _delivered(
    spec: SessionSpec, items: Iterator[tuple[int, Payload]], tag: int
) -> Iterator[tuple[int, Payload]] | Iterator[tuple[int, int, Payload]]:
    """The items as the transport delivers them (reordered, duplicated if asked)."""
    if not spec.timing.disordered:
        return items
    return disorder(items, spec.timing, np.random.default_rng([*spec.key, 2, 100 + tag]))


def _items(t_ns: NDArray[np.int64], payloads: Iterator[Payload]) -> Iterator[tuple[int, Payload]]:
    yield from zip(t_ns.tolist(), payloads, strict=True)


def _seconds(t_ns: NDArray[np.int64], t0_ns: int) -> Array:
    """Seconds from the start of the session, float64."""
    out: Array = (t_ns - t0_ns).astype(np.float64) * 1e-9
    return out


def _raw_wrench(scene: Scene, spec: SessionSpec, t_s: Array) -> Array:
    """Noise-free sensor reading at S in S, shape (n, 6)."""
    _, R = spec.motion.pose(t_s)
    a = acceleration_world(spec.motion, t_s) if spec.inertial else np.zeros((len(t_s), 3))
    w = load_wrench_sensor(scene, R, a)
    if spec.contact_force_world is not None:
        w = w + contact_wrench_sensor(scene, R, spec.contact_force_world(t_s))
    out: Array = w + np.concatenate([scene.force_bias, scene.torque_bias])[None, :]
    return out


def record_session(
    scene: Scene, spec: SessionSpec, progress: Progress | None = None, label: str = ""
) -> tuple[list[Stream], dict[str, Any], dict[str, NDArray[Any]]]:
    """Build the streams of a session and its truth.

    Returns
    -------
    streams : list of Stream
        Lazy: images are rendered while the streams are consumed.
    info : dict
        JSON-ready timing facts (rates, camera phases, counts).
    arrays : dict of arrays
        The truth arrays of :mod:`cutpipe.synth.truth` (without demo phase).
    """
    from cutpipe.synth.render import marker_visible

    duration = spec.motion.duration_s
    dur_ns = int(round(duration * 1e9))
    streams: list[Stream] = []

    # Dense truth at 1 kHz.
    traj_t_ns = spec.t0_ns + np.arange(0, dur_ns + 1, TRUTH_STEP_NS, dtype=np.int64)
    t_s = _seconds(traj_t_ns, spec.t0_ns)
    x, R = spec.motion.pose(t_s)
    a = acceleration_world(spec.motion, t_s) if spec.inertial else np.zeros_like(x)
    force = (
        spec.contact_force_world(t_s) if spec.contact_force_world is not None else np.zeros_like(x)
    )
    arrays: dict[str, NDArray[Any]] = {
        "traj_t_ns": traj_t_ns,
        "traj_x": x,
        "traj_quat_wxyz": continuous_quat_signs(quat_from_matrix(R)),
        "wrench_flange_true": contact_wrench_flange(scene, R, force),
        "gravity_wrench_sensor": gravity_wrench_sensor(scene, R),
    }
    if spec.inertial:
        arrays["inertial_wrench_sensor"] = (
            load_wrench_sensor(scene, R, a) - arrays["gravity_wrench_sensor"]
        )

    # F/T sensor.
    tm = spec.timing
    w_ns = _times(spec, spec.wrench_rate_hz, 0.0, 0, tm.wrench_late_s, tm.wrench_late_s)
    w = _raw_wrench(scene, spec, _seconds(w_ns, spec.t0_ns))
    noise_rng = np.random.default_rng([*spec.key, 0])
    w = w + noise_rng.normal(size=w.shape) * np.repeat(
        [spec.force_noise_n, spec.torque_noise_nm], 3
    )
    wrench_items = (WrenchPayload(row[:3], row[3:]) for row in w)
    streams.append(
        Stream(
            "/ft_sensor/wrench",
            WRENCH,
            "ft_sensor",
            _delivered(spec, _items(w_ns, wrench_items), 0),
        )
    )

    if spec.flange_pose_topic:
        p_ns = _times(spec, spec.pose_rate_hz, 0.0, 1, 0.0, 0.0)
        px, pR = spec.motion.pose(_seconds(p_ns, spec.t0_ns))
        pq = continuous_quat_signs(quat_from_matrix(pR))
        if spec.flange_pose_tf:
            from cutpipe.synth.tfchain import tf_streams

            tf_items, tf_static = tf_streams(
                spec.t0_ns, p_ns, _seconds(p_ns, spec.t0_ns), transform_from_pq(px, pq)
            )
            streams.append(tf_static)
            streams.append(Stream("/tf", TF, "", _delivered(spec, tf_items, 1)))
        else:
            pose_items = (PosePayload(px[i], pq[i]) for i in range(len(p_ns)))
            p_items = _delivered(spec, _items(p_ns, pose_items), 1)
            streams.append(Stream("/robot/flange_pose", POSE, "world", p_items))

    # Cameras: own phase each, asynchronous.
    phase_rng = np.random.default_rng([*spec.key, 1])
    period = 1.0 / spec.camera_rate_hz
    img: dict[str, list[NDArray[Any]]] = {k: [] for k in ("t", "cam", "vis", "occ", "T")}
    frame_gens = []
    phases = []
    for k, name in enumerate(CAMERAS):
        phase = float(np.round(phase_rng.uniform(0.0, period), 6))
        phases.append(phase)
        c_ns = _times(spec, spec.camera_rate_hz, phase, 2 + k, tm.cameras_late_s, 0.0)
        cx, cR = spec.motion.pose(_seconds(c_ns, spec.t0_ns))
        T = T_cam_marker_series(scene, k, cx, cR)
        vis = np.array(
            [marker_visible(scene.cameras[k], Ti, scene.marker, min_cos=spec.min_cos) for Ti in T],
            dtype=bool,
        )
        occ = spec.occluded(k, c_ns) if spec.occluded is not None else np.zeros(len(c_ns), bool)
        shown = vis & ~occ
        img["t"].append(c_ns + int(round(tm.camera_offset_s[k] * 1e9)))  # the camera's stamps
        img["cam"].append(np.full(len(c_ns), k, dtype=np.int8))
        img["vis"].append(shown)
        img["occ"].append(occ)
        img["T"].append(T)
        cam = scene.cameras[k]
        bg = make_background(cam.width, cam.height, np.random.default_rng([scene.seed, 5, k]))
        frames = image_frames(
            scene,
            k,
            T,
            shown,
            bg,
            np.random.default_rng([*spec.key, 10 + k]),
            spec.render,
            progress.advance if progress is not None else None,
        )
        frame_gens.append((img["t"][-1], frames))
        info_ns = spec.t0_ns + np.arange(0, dur_ns + 1, 10**9, dtype=np.int64)
        info_items = iter([CameraInfoPayload(cam)] * len(info_ns))
        streams.append(
            Stream(
                f"/{name}/camera_info", CAMERA_INFO, f"{name}_optical", _items(info_ns, info_items)
            )
        )
    for k, (c_ns, frames) in enumerate(frame_gens):
        items = (ImagePayload("jpeg", data) for data in frames)
        streams.append(
            Stream(
                f"/{CAMERAS[k]}/image_raw/compressed",
                IMAGE,
                f"{CAMERAS[k]}_optical",
                _delivered(spec, _items(c_ns, items), 2 + k),
            )
        )
    order = np.lexsort((np.concatenate(img["cam"]), np.concatenate(img["t"])))
    arrays.update(
        image_t_ns=np.concatenate(img["t"])[order],
        image_camera=np.concatenate(img["cam"])[order],
        image_visible=np.concatenate(img["vis"])[order],
        image_occluded=np.concatenate(img["occ"])[order],
        image_T_cam_marker=np.concatenate(img["T"])[order],
    )
    n_images = int(order.size)
    if progress is not None:
        progress.start(label, n_images)
    info: dict[str, Any] = {
        "t0_ns": spec.t0_ns,
        "duration_s": duration,
        "camera_rate_hz": spec.camera_rate_hz,
        "camera_phase_s": phases,
        "wrench_rate_hz": spec.wrench_rate_hz,
        "flange_pose_rate_hz": spec.pose_rate_hz if spec.flange_pose_topic else None,
        "force_noise_n": spec.force_noise_n,
        "torque_noise_nm": spec.torque_noise_nm,
        "inertial_term": spec.inertial,
        "n_images": n_images,
        "n_images_visible": int(arrays["image_visible"].sum()),
        "n_wrench": int(len(w_ns)),
        "jpeg_quality": spec.render.jpeg_quality,
    }
    if tm != TimingParams():
        info["timing"] = tm.as_dict()
        info["camera_offset_s"] = list(tm.camera_offset_s)
    return streams, info, arrays
