"""The synthetic world: two cameras, the sensorised knife and the tissue block.

World W is the robot base (z up, gravity ``(0, 0, -9.81)`` m/s²). The tissue
block sits around ``(0.55, 0, 0.10)`` m. Two cameras look at the work area
from the +x side, 60–90° apart in azimuth. The tool carries the flange frame
E, the F/T sensor S (``T_flange_sensor``, the config default) and the ArUco
marker T on the handle, mounted so that its face points at the cameras in the
nominal cutting pose. The knife blade runs along ``x_E`` with its edge facing
``+z_E``; contact forces act at :attr:`Scene.p_blade_flange`.

Everything random in a scene is drawn from ``np.random.default_rng([seed, 0])``
(:func:`make_scene`), so a calibration session and the demos generated with
the same seed share one scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import CameraModel, MarkerSpec
from cutpipe.core.frames import invert_transform, transform_from_rt

__all__ = [
    "DEFAULT_T_FLANGE_SENSOR",
    "R_WORLD_FLANGE_NOMINAL",
    "Scene",
    "SceneParams",
    "TissueBlock",
    "make_scene",
]

Array = NDArray[np.float64]

#: The mechanical sensor-to-flange transform of the config default (docs/contract.md).
DEFAULT_T_FLANGE_SENSOR: tuple[tuple[float, ...], ...] = (
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.04),
    (0.0, 0.0, 0.0, 1.0),
)

#: Nominal cutting orientation: tool axis z_E down, blade x_E along world +y
#: (the slicing direction), y_E along world +x (towards the cameras).
R_WORLD_FLANGE_NOMINAL: Array = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass(frozen=True)
class SceneParams:
    """Ranges the scene is drawn from (uniform within each range).

    Attributes
    ----------
    width, height, fx : nominal image size (pixels) and focal length (pixels)
        at ``scale = 1``.
    scale : float
        Resolution scale; image size and intrinsics scale together.
    camera_distance_m, camera_elevation_deg, camera_separation_deg : (lo, hi)
        Camera placement around the look-at target.
    mass_kg : (lo, hi)
        Tool mass below the sensor.
    com_radial_m, com_axial_m : (lo, hi)
        Centre of mass in S: off-axis distance and height along z_S.
    force_bias_n, torque_bias_nm : float
        Each bias component is uniform in ``±`` this value.
    """

    width: int = 1280
    height: int = 720
    fx: float = 900.0
    scale: float = 1.0
    camera_distance_m: tuple[float, float] = (0.8, 1.2)
    camera_elevation_deg: tuple[float, float] = (30.0, 45.0)
    camera_separation_deg: tuple[float, float] = (60.0, 90.0)
    mass_kg: tuple[float, float] = (0.6, 1.0)
    com_radial_m: tuple[float, float] = (0.015, 0.04)
    com_axial_m: tuple[float, float] = (0.02, 0.06)
    force_bias_n: float = 2.0
    torque_bias_nm: float = 0.1
    marker: MarkerSpec = field(default_factory=MarkerSpec)
    T_flange_sensor: tuple[tuple[float, ...], ...] = DEFAULT_T_FLANGE_SENSOR


@dataclass(frozen=True)
class TissueBlock:
    """An axis-aligned block of tissue; only its top face and footprint matter (m)."""

    center_world: tuple[float, float, float] = (0.55, 0.0, 0.10)
    size: tuple[float, float, float] = (0.15, 0.25, 0.04)

    @property
    def z_top(self) -> float:
        """Height of the top face in W, m."""
        return self.center_world[2] + 0.5 * self.size[2]


@dataclass(frozen=True, eq=False)
class Scene:
    """One drawn scene: the ground truth shared by all recordings of a seed.

    Attributes
    ----------
    seed : int
    cameras : (CameraModel, CameraModel)
    T_world_cam : array, shape (2, 4, 4)
        ``T_world_cam1``, ``T_world_cam2``.
    T_marker_flange, T_flange_sensor : array, shape (4, 4)
    mass_kg : float
    com_sensor_m : array, shape (3,), metres in S
    force_bias : array, shape (3,), N in S
    torque_bias : array, shape (3,), N·m in S
    p_blade_flange : array, shape (3,), metres in E
        The blade point where contact forces act.
    p_flange_nominal : array, shape (3,), metres in W
        Flange position of the nominal pose (blade point on the tissue top).
    marker : MarkerSpec
    tissue : TissueBlock
    """

    seed: int
    cameras: tuple[CameraModel, CameraModel]
    T_world_cam: Array
    T_marker_flange: Array
    T_flange_sensor: Array
    mass_kg: float
    com_sensor_m: Array
    force_bias: Array
    torque_bias: Array
    p_blade_flange: Array
    p_flange_nominal: Array
    marker: MarkerSpec
    tissue: TissueBlock

    @property
    def T_flange_marker(self) -> Array:
        """``T_flange_marker``, shape (4, 4)."""
        return invert_transform(self.T_marker_flange)


def _camera_model(params: SceneParams, rng: np.random.Generator) -> CameraModel:
    fx = params.fx * (1.0 + rng.uniform(-0.03, 0.03))
    fy = fx * (1.0 + rng.uniform(-0.005, 0.005))
    cx = 0.5 * (params.width - 1) + rng.uniform(-10.0, 10.0)
    cy = 0.5 * (params.height - 1) + rng.uniform(-8.0, 8.0)
    dist = np.array(
        [
            -0.12 + rng.uniform(-0.02, 0.02),
            0.05 + rng.uniform(-0.01, 0.01),
            rng.uniform(-5e-4, 5e-4),
            rng.uniform(-5e-4, 5e-4),
            0.0,
        ]
    )
    s = params.scale
    # Scale about pixel centres (OpenCV: pixel centres at integer coordinates).
    K = np.array(
        [[fx * s, 0.0, (cx + 0.5) * s - 0.5], [0.0, fy * s, (cy + 0.5) * s - 0.5], [0, 0, 1.0]]
    )
    width = int(round(params.width * s))
    height = int(round(params.height * s))
    return CameraModel(K=K, D=dist, width=width, height=height)


def _look_at(eye: Array, target: Array, roll_rad: float) -> Array:
    """``T_world_cam`` of an OpenCV optical frame at ``eye`` looking at ``target``."""
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.array([0.0, 0.0, 1.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z]) @ Rotation.from_rotvec([0.0, 0.0, roll_rad]).as_matrix()
    return transform_from_rt(R, eye)


def make_scene(seed: int, params: SceneParams | None = None) -> Scene:
    """Draw the scene of a seed.

    Parameters
    ----------
    seed : int
        The scene uses ``np.random.default_rng([seed, 0])``.
    params : SceneParams, optional

    Returns
    -------
    Scene
    """
    p = params or SceneParams()
    rng = np.random.default_rng([seed, 0])
    tissue = TissueBlock()
    target = np.array([0.58, 0.0, 0.25])

    sep = np.deg2rad(rng.uniform(*p.camera_separation_deg))
    center_az = np.deg2rad(rng.uniform(-10.0, 10.0))
    T_world_cam = []
    cams = []
    for sign in (-1.0, 1.0):
        az = center_az + sign * 0.5 * sep
        el = np.deg2rad(rng.uniform(*p.camera_elevation_deg))
        dist = rng.uniform(*p.camera_distance_m)
        eye = target + dist * np.array(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
        )
        aim = target + rng.uniform(-0.03, 0.03, size=3)
        T_world_cam.append(_look_at(eye, aim, np.deg2rad(rng.uniform(-3.0, 3.0))))
        cams.append(_camera_model(p, rng))

    p_blade_flange = np.array([0.08, 0.0, 0.10])
    p_flange_nominal = np.array(tissue.center_world[:2] + (tissue.z_top,)) - (
        R_WORLD_FLANGE_NOMINAL @ p_blade_flange
    )
    T_world_flange_nom = transform_from_rt(R_WORLD_FLANGE_NOMINAL, p_flange_nominal)

    # Marker on the handle, facing the mean direction towards the two cameras.
    p_marker_flange = np.array([-0.02, 0.045, 0.02]) + rng.uniform(-0.005, 0.005, size=3)
    p_marker_world = T_world_flange_nom[:3, :3] @ p_marker_flange + p_flange_nominal
    n = np.zeros(3)
    for T in T_world_cam:
        d = T[:3, 3] - p_marker_world
        n += d / np.linalg.norm(d)
    n /= np.linalg.norm(n)
    x_t = np.cross(np.array([0.0, 0.0, 1.0]), n)
    x_t /= np.linalg.norm(x_t)
    R_world_marker = np.column_stack([x_t, np.cross(n, x_t), n])
    jitter = Rotation.from_rotvec(np.deg2rad(rng.uniform(-5.0, 5.0, size=3))).as_matrix()
    T_world_marker_nom = transform_from_rt(R_world_marker @ jitter, p_marker_world)
    T_marker_flange = invert_transform(T_world_marker_nom) @ T_world_flange_nom

    angle = rng.uniform(0.0, 2.0 * np.pi)
    radial = rng.uniform(*p.com_radial_m)
    com = np.array([radial * np.cos(angle), radial * np.sin(angle), rng.uniform(*p.com_axial_m)])
    return Scene(
        seed=seed,
        cameras=(cams[0], cams[1]),
        T_world_cam=np.stack(T_world_cam),
        T_marker_flange=T_marker_flange,
        T_flange_sensor=np.array(p.T_flange_sensor, dtype=np.float64),
        mass_kg=float(rng.uniform(*p.mass_kg)),
        com_sensor_m=com,
        force_bias=rng.uniform(-p.force_bias_n, p.force_bias_n, size=3),
        torque_bias=rng.uniform(-p.torque_bias_nm, p.torque_bias_nm, size=3),
        p_blade_flange=p_blade_flange,
        p_flange_nominal=p_flange_nominal,
        marker=p.marker,
        tissue=tissue,
    )
