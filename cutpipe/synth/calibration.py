"""A synthetic calibration session: the robot holds the tool in N static poses.

The poses are drawn from ``np.random.default_rng([seed, 1, 0])``: positions
uniform in a box (default 0.3 m) around the work area, orientations the
nominal cutting orientation turned by a rotation vector with every component
uniform in ``±max_tilt_deg``; a pose is kept only if both cameras see the
marker well inside the image and it differs from all earlier poses by at
least ``min_separation_deg``. The robot dwells ``dwell_s`` at each pose and
moves ``move_s`` between poses with minimum jerk.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import CameraModel, MarkerSpec, marker_corners
from cutpipe.core.frames import quat_from_matrix, transform_from_rt
from cutpipe.synth.mocap import with_mocap
from cutpipe.synth.motion import WaypointMotion
from cutpipe.synth.scene import R_WORLD_FLANGE_NOMINAL, Scene, SceneParams, make_scene
from cutpipe.synth.sensors import ImageRenderParams, T_cam_marker_series
from cutpipe.synth.session import Progress, SessionSpec, record_session
from cutpipe.synth.timing import TimingParams
from cutpipe.synth.truth import check_synth_target, scene_truth, write_truth
from cutpipe.synth.writers import recording_path, write_recording

__all__ = ["CalibrationParams", "calibration_motion", "generate_calibration"]

Array = NDArray[np.float64]

#: Stamp of the first sample of a calibration session, ns.
CALIBRATION_T0_NS = 1_700_000_000_000_000_000


@dataclass(frozen=True)
class CalibrationParams:
    """Parameters of a synthetic calibration session.

    Attributes
    ----------
    n_poses : int
        Static poses (≥ 15 needed by the gravity identification in practice).
    dwell_s, move_s : float, s
        Dwell at each pose and minimum-jerk move between poses; the duration
        is ``n_poses dwell_s + (n_poses − 1) move_s``.
    box_m : float
        Side of the cube the flange positions are drawn from, m.
    max_tilt_deg : float
        Bound of each rotation-vector component around the nominal, deg.
    min_separation_deg : float
        Least rotation between any two poses, deg.
    camera_rate_hz, wrench_rate_hz, pose_rate_hz : float
    scale : float
        Image resolution scale (1.0: 1280x720).
    jpeg_quality : int
    force_noise_n, torque_noise_nm : float
        Standard deviation of the white wrench noise.
    inertial : bool
        Add the inertial load ``−m a`` during the moves.
    flange_pose_tf : bool
        The robot publishes the flange as a frame chain on ``/tf`` and ``/tf_static``
        (:mod:`cutpipe.synth.tfchain`, read with ``[topics] flange_pose =
        "tf:base_link->tool0"``) instead of ``/robot/flange_pose``; same truth.
    mocap : bool
        Add a motion-capture system tracking the knife's rigid body
        (:mod:`cutpipe.synth.mocap`: 120 Hz, 0.2 mm / 0.1 deg per axis), its clock
        ``mocap_offset_s`` late.
    cameras : bool
        Record the cameras (False with ``mocap``: a motion-capture-only session).
    """

    n_poses: int = 18
    dwell_s: float = 1.2
    move_s: float = 1.0
    box_m: float = 0.3
    max_tilt_deg: float = 40.0
    min_separation_deg: float = 10.0
    camera_rate_hz: float = 30.0
    wrench_rate_hz: float = 1000.0
    pose_rate_hz: float = 100.0
    scale: float = 1.0
    jpeg_quality: int = 90
    force_noise_n: float = 0.05
    torque_noise_nm: float = 0.002
    inertial: bool = True
    flange_pose_tf: bool = False
    mocap: bool = False
    mocap_offset_s: float = 0.015
    cameras: bool = True

    @property
    def duration_s(self) -> float:
        """Length of the session, s."""
        return self.n_poses * self.dwell_s + (self.n_poses - 1) * self.move_s


def _well_inside(camera: CameraModel, T_cam_marker: Array, size_m: float, margin: float) -> bool:
    corners = marker_corners(size_m)
    p_cam = corners @ T_cam_marker[:3, :3].T + T_cam_marker[:3, 3]
    if np.any(p_cam[:, 2] < 0.2):
        return False
    uv, _ = cv2.projectPoints(p_cam, np.zeros(3), np.zeros(3), camera.K, camera.D)
    uv = uv.reshape(-1, 2)
    mx, my = margin * camera.width, margin * camera.height
    return bool(
        np.all(uv[:, 0] > mx)
        and np.all(uv[:, 0] < camera.width - mx)
        and np.all(uv[:, 1] > my)
        and np.all(uv[:, 1] < camera.height - my)
    )


def calibration_motion(scene: Scene, params: CalibrationParams, seed: int) -> WaypointMotion:
    """Draw the static poses of the session of ``seed`` and join them."""
    from cutpipe.synth.render import marker_visible

    rng = np.random.default_rng([seed, 1, 0])
    center = scene.p_flange_nominal + np.array([0.0, 0.0, 0.08])
    xs: list[Array] = []
    Rs: list[Array] = []
    for _ in range(20000):
        if len(xs) == params.n_poses:
            break
        x = center + rng.uniform(-0.5, 0.5, size=3) * params.box_m
        rv = np.deg2rad(rng.uniform(-params.max_tilt_deg, params.max_tilt_deg, size=3))
        R = Rotation.from_rotvec(rv).as_matrix() @ R_WORLD_FLANGE_NOMINAL
        ok = True
        for k in range(2):
            T = T_cam_marker_series(scene, k, x[None, :], R[None, :, :])[0]
            cam = scene.cameras[k]
            if not (
                marker_visible(cam, T, scene.marker, min_cos=0.5)
                and _well_inside(cam, T, scene.marker.size_m, 0.08)
            ):
                ok = False
                break
        if ok and Rs:
            rel = Rotation.from_matrix(np.einsum("nji,jk->nik", np.stack(Rs), R))
            ok = bool(np.min(rel.magnitude()) >= np.deg2rad(params.min_separation_deg))
        if ok:
            xs.append(x)
            Rs.append(R)
    if len(xs) < params.n_poses:
        raise ValueError(f"could draw only {len(xs)} of {params.n_poses} visible static poses")
    return WaypointMotion(np.stack(xs), np.stack(Rs), params.dwell_s, params.move_s)


def generate_calibration(
    out_dir: Path,
    *,
    seed: int,
    fmt: str = "mcap",
    params: CalibrationParams | None = None,
    progress: Progress | None = None,
    stem: str | None = None,
    timing: TimingParams | None = None,
    marker: MarkerSpec | None = None,
) -> Path:
    """Write a synthetic calibration session and its truth files.

    The scene is :func:`cutpipe.synth.scene.make_scene` of ``seed`` (shared
    with :func:`cutpipe.synth.demos.generate_demos` of the same seed); the
    session's own randomness comes from ``[seed, 1, ...]``.

    Parameters
    ----------
    out_dir : Path
    seed : int
    fmt : str
        ``mcap``, ``mcap-ros1``, ``bag1``, ``bag2`` or ``bag2-mcap``.
    params : CalibrationParams, optional
    progress : Progress, optional
    stem : str, optional
        Recording name; default ``calibration_seed<seed>``.
    timing : TimingParams, optional
        Clock offsets, jitter, drops, reordering, late starts (default: ideal).
    marker : MarkerSpec, optional
        Dictionary, id and size of the marker (default: the contract's, docs/contract.md).

    Returns
    -------
    Path
        The recording (file or bag directory); ``<stem>.truth.json`` and
        ``<stem>.truth.npz`` lie beside it.
    """
    p = params or CalibrationParams()
    scene_params = SceneParams(scale=p.scale)
    if marker is not None:
        scene_params = replace(scene_params, marker=marker)
    scene = make_scene(seed, scene_params)
    motion = calibration_motion(scene, p, seed)
    spec = SessionSpec(
        key=(seed, 1),
        t0_ns=CALIBRATION_T0_NS,
        motion=motion,
        camera_rate_hz=p.camera_rate_hz,
        wrench_rate_hz=p.wrench_rate_hz,
        pose_rate_hz=p.pose_rate_hz,
        force_noise_n=p.force_noise_n,
        torque_noise_nm=p.torque_noise_nm,
        render=ImageRenderParams(jpeg_quality=p.jpeg_quality),
        inertial=p.inertial,
        flange_pose_topic=True,
        flange_pose_tf=p.flange_pose_tf,
        timing=timing or TimingParams(),
    )
    name = stem or f"calibration_seed{seed}"
    path = recording_path(Path(out_dir), name, fmt)
    check_synth_target(path)
    streams, info, arrays = record_session(scene, spec, progress, label=name)
    if p.mocap:
        streams = with_mocap(
            streams, info, motion.pose, CALIBRATION_T0_NS, motion.duration_s, (seed, 1),
            p.mocap_offset_s, p.cameras,
        )  # fmt: skip
    write_recording(path, fmt, streams)

    windows_ns = CALIBRATION_T0_NS + np.round(motion.static_windows_s() * 1e9).astype(np.int64)
    poses = [
        {
            "t_start_ns": int(w[0]),
            "t_end_ns": int(w[1]),
            "T_world_flange": transform_from_rt(R, x).tolist(),
            "quat_wxyz": quat_from_matrix(R).tolist(),
        }
        for w, x, R in zip(windows_ns, motion.x_world, motion.R_world_flange, strict=True)
    ]
    truth = {
        "kind": "calibration",
        "seed": seed,
        "format": fmt,
        "recording": path.name,
        **scene_truth(scene),
        **info,
        "params": {k: getattr(p, k) for k in p.__dataclass_fields__},
        "static_poses": poses,
    }
    write_truth(path, truth, arrays)
    return path
