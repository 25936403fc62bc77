"""Numerically synthesised calibration sessions with known truth (no images).

Two cameras look at the work area; the robot holds the tool in ``n_poses``
static poses joined by minimum-jerk moves. Marker corners are projected into
both cameras with ``cv2.projectPoints`` plus Gaussian pixel noise, the PnP pose
comes from ``cv2.solvePnP`` (IPPE square) as in ingest, and the wrench follows
the gravity model with bias and noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import pyarrow as pa
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import CameraModel, marker_corners
from cutpipe.core.constants import GRAVITY_WORLD as G_WORLD
from cutpipe.core.frames import invert_transform, pq_from_transform, transform_from_rt

T0_NS = 1_700_000_000_000_000_000


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """T_world_cam of an optical frame at ``eye`` looking at ``target`` (y down ~ -z_world)."""
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return transform_from_rt(np.stack([x, y, z], axis=1), eye)


@dataclass
class Session:
    T_world_cam: dict[str, np.ndarray]
    T_marker_flange: np.ndarray
    T_flange_sensor: np.ndarray
    cameras: dict[str, CameraModel]
    mass_kg: float
    com_sensor_m: np.ndarray
    force_bias: np.ndarray
    torque_bias: np.ndarray
    T_world_flange_poses: np.ndarray
    tables: dict[str, pa.Table] = field(default_factory=dict)


def _pose_candidates(
    rng: np.random.Generator,
    center: np.ndarray,
    R_nom: np.ndarray,
    tilt_deg: float,
    box_m: float,
    translate_only: bool,
) -> tuple:
    x = center + rng.uniform(-0.5, 0.5, 3) * box_m
    if translate_only:
        return x, R_nom
    rv = np.deg2rad(rng.uniform(-tilt_deg, tilt_deg, 3))
    return x, Rotation.from_rotvec(rv).as_matrix() @ R_nom


def make_session(
    seed: int = 0,
    n_poses: int = 16,
    *,
    noise_px: float = 0.2,
    tilt_deg: float = 35.0,
    translate_only: bool = False,
    hide_cam2: bool = False,
    with_cameras: bool = True,
    with_wrench: bool = True,
    frame_id: str = "ft_sensor",
    force_noise_n: float = 0.05,
    torque_noise_nm: float = 0.002,
    dwell_s: float = 1.2,
    move_s: float = 0.8,
    camera_rate_hz: float = 15.0,
    wrench_rate_hz: float = 200.0,
    pose_rate_hz: float = 100.0,
    size_m: float = 0.06,
    camera_offset_s: tuple[float, float] = (0.0, 0.0),
    pnp_size_m: float | None = None,
    pivot: bool = False,
) -> Session:
    """A session of ``n_poses`` static poses; the marker's true side is ``size_m``.

    ``pnp_size_m`` is the side ingest solves the PnP poses with (the config's; default
    the true side). ``pivot`` rotates the flange about the marker's centre, fixed in the
    world (a remote centre of motion: the marker's side is then unobservable).
    """
    rng = np.random.default_rng(seed)
    center = np.array([0.55, 0.0, 0.35])
    cams = {
        "cam1": look_at(center + [0.55, 0.45, 0.55], center),
        "cam2": look_at(center + [0.55, -0.45, 0.55], center),
    }
    model = {
        c: CameraModel(
            K=np.array([[900.0 + 20 * i, 0, 640], [0, 900.0 + 20 * i, 360], [0, 0, 1]]),
            D=np.array([0.05, -0.1, 0.001, -0.0005, 0.02]),
            width=1280,
            height=720,
        )
        for i, c in enumerate(cams)
    }
    # Marker faces the mean camera direction; flange 0.12 m behind it, rotated.
    n = np.mean([cams[c][:3, 3] for c in cams], axis=0) - center
    R_world_marker_nom = look_at(center, center + n)[:3, :3]  # z of marker towards cameras
    R_z180 = Rotation.from_euler("z", 180, degrees=True).as_matrix()
    R_world_marker_nom = R_world_marker_nom @ R_z180
    T_marker_flange = transform_from_rt(
        Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix(), [0.02, -0.015, -0.12]
    )
    R_nom = R_world_marker_nom @ T_marker_flange[:3, :3]
    T_flange_sensor = transform_from_rt(
        Rotation.from_euler("z", 30, degrees=True).as_matrix(), [0.0, 0.0, 0.04]
    )
    poses = []
    for _ in range(5000):
        if len(poses) == n_poses:
            break
        x, R = _pose_candidates(rng, center, R_nom, tilt_deg, 0.25, translate_only)
        if pivot:  # the marker's centre stays at ``center``
            x = center - R @ invert_transform(T_marker_flange)[:3, 3]
        T_wf = transform_from_rt(R, x)
        T_wm = T_wf @ invert_transform(T_marker_flange)
        ok = True
        for c in cams:
            to_cam = cams[c][:3, 3] - T_wm[:3, 3]
            if T_wm[:3, 2] @ to_cam / np.linalg.norm(to_cam) < 0.5:
                ok = False
        if ok:
            poses.append(T_wf)
    T_wf_poses = np.stack(poses)

    # Flange trajectory: dwell, minimum-jerk move, dwell, ...
    period = dwell_s + move_s
    duration = n_poses * dwell_s + (n_poses - 1) * move_s

    R_poses = Rotation.from_matrix(T_wf_poses[:, :3, :3])
    rv_seg = (R_poses[:-1].inv() * R_poses[1:]).as_rotvec() if n_poses > 1 else np.zeros((0, 3))

    def flange_at(t: np.ndarray) -> np.ndarray:
        k = np.minimum((t // period).astype(int), n_poses - 1)
        tau = np.clip((t - k * period - dwell_s) / move_s, 0.0, 1.0)
        tau = np.where(k == n_poses - 1, 0.0, tau)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        k1 = np.minimum(k + 1, n_poses - 1)
        kk = np.minimum(k, n_poses - 2) if n_poses > 1 else k
        rv = rv_seg[kk] * s[:, None] if n_poses > 1 else np.zeros((t.size, 3))
        R = (R_poses[k] * Rotation.from_rotvec(rv)).as_matrix()
        x = T_wf_poses[k, :3, 3] + s[:, None] * (T_wf_poses[k1, :3, 3] - T_wf_poses[k, :3, 3])
        out = np.zeros((t.size, 4, 4))
        out[:, :3, :3] = R
        out[:, :3, 3] = x
        out[:, 3, 3] = 1.0
        return out

    def t_ns_of(rate: float) -> tuple[np.ndarray, np.ndarray]:
        t = np.arange(0.0, duration, 1.0 / rate)
        return t, T0_NS + np.round(t * 1e9).astype(np.int64)

    tables: dict[str, pa.Table] = {}
    t, t_ns = t_ns_of(pose_rate_hz)
    T = flange_at(t)
    p, q = pq_from_transform(T)
    tables["flange_pose"] = pa.table(
        {
            "t_ns": t_ns,
            "x": p[:, 0],
            "y": p[:, 1],
            "z": p[:, 2],
            "qw": q[:, 0],
            "qx": q[:, 1],
            "qy": q[:, 2],
            "qz": q[:, 3],
        }
    )
    mass, com = 0.8, np.array([0.02, -0.01, 0.045])
    fb, tb = np.array([0.4, -0.25, 0.8]), np.array([0.02, -0.015, 0.01])
    if with_wrench:
        t, t_ns = t_ns_of(wrench_rate_hz)
        T = flange_at(t) @ T_flange_sensor
        g_s = np.einsum("nji,j->ni", T[:, :3, :3], G_WORLD)
        f = fb + mass * g_s + rng.normal(0, force_noise_n, g_s.shape)
        tq = tb + np.cross(mass * com, g_s) + rng.normal(0, torque_noise_nm, g_s.shape)
        cols = {"t_ns": t_ns}
        for i, a in enumerate(("fx", "fy", "fz")):
            cols[a] = f[:, i]
        for i, a in enumerate(("tx", "ty", "tz")):
            cols[a] = tq[:, i]
        cols["frame_id"] = np.full(t_ns.size, frame_id)
        tables["wrench"] = pa.table(cols)
    if with_cameras:
        rows = []
        info = []
        obj = marker_corners(size_m)
        obj_pnp = marker_corners(pnp_size_m or size_m)
        for c in cams:
            m = model[c]
            info.append(
                {
                    "camera": c,
                    "width": m.width,
                    "height": m.height,
                    "K": m.K.ravel().tolist(),
                    "D": m.D.tolist(),
                    "distortion_model": "plumb_bob",
                }
            )
            t, t_ns = t_ns_of(camera_rate_hz)
            t = t + (0.013 if c == "cam2" else 0.0)
            t_ns = t_ns + (13_000_000 if c == "cam2" else 0)
            # The camera stamps its frames late by its clock offset.
            t_ns = t_ns + int(round(camera_offset_s[int(c == "cam2")] * 1e9))
            T_cm = invert_transform(cams[c]) @ flange_at(t) @ invert_transform(T_marker_flange)
            for i in range(t.size):
                row = {"t_ns": int(t_ns[i]), "camera": c}
                seen = not (hide_cam2 and c == "cam2")
                if seen:
                    pc = obj @ T_cm[i, :3, :3].T + T_cm[i, :3, 3]
                    uv, _ = cv2.projectPoints(pc, np.zeros(3), np.zeros(3), m.K, m.D)
                    uv = uv.reshape(4, 2) + rng.normal(0, noise_px, (4, 2))
                    ok, rvec, tvec = cv2.solvePnP(
                        obj_pnp, uv, m.K, m.D, flags=cv2.SOLVEPNP_IPPE_SQUARE
                    )
                    R_cm = Rotation.from_rotvec(rvec.ravel()).as_matrix()
                    Tp = transform_from_rt(R_cm, tvec.ravel())
                    pp, qq = pq_from_transform(Tp)
                    row.update(detected=True, status="ok", reproj_px=0.2)
                    for k in range(4):
                        row[f"u{k}"], row[f"v{k}"] = float(uv[k, 0]), float(uv[k, 1])
                else:
                    pp, qq = np.full(3, np.nan), np.full(4, np.nan)
                    row.update(detected=False, status="no_marker", reproj_px=np.nan)
                    for k in range(4):
                        row[f"u{k}"], row[f"v{k}"] = np.nan, np.nan
                row.update(x=pp[0], y=pp[1], z=pp[2], qw=qq[0], qx=qq[1], qy=qq[2], qz=qq[3])
                rows.append(row)
        rows.sort(key=lambda r: (r["t_ns"], r["camera"]))
        tables["marker_observations"] = pa.Table.from_pylist(rows)
        tables["camera_info"] = pa.Table.from_pylist(info)
    return Session(
        cams, T_marker_flange, T_flange_sensor, model, mass, com, fb, tb, T_wf_poses, tables
    )
