"""Synthetic demonstrations: a person cuts the tissue block, L times.

One scenario template (phase φ ∈ [0, 1] → blade-point position and tool
orientation): approach from above, press into the tissue, slice along world
+y at constant depth, lift off. Each demo plays the template through a smooth
monotone time warp ``φ(u) = u + a1 sin(2πu)/(2π) + a2 sin(4πu)/(4π)``,
``u = clip((t − pad_s) / D, 0, 1)`` (``|a1| + |a2| < 1``), with its own
duration D (speed), a position offset, a tilt about the blade point and hand
tremor. Demo ``i`` of ``seed`` draws these from ``np.random.default_rng([seed,
3, i])`` and shares the scene of ``seed`` with the calibration session.

The demonstrator's arm damping is published on ``/human/arm_damping`` at
100 Hz by the known law of :mod:`cutpipe.synth.damping` (``arm_damping =
False`` leaves the topic out).

Contact: with depth ``d = z_top − z_blade > 0`` inside the block footprint,
the tissue pushes the blade up with ``k1 d + k2 d²`` and drags it with
``μ F_n + c d |v|`` against its horizontal velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.core.camera import MarkerSpec
from cutpipe.synth.calibration import CALIBRATION_T0_NS
from cutpipe.synth.damping import arm_damping
from cutpipe.synth.mocap import with_mocap
from cutpipe.synth.motion import min_jerk
from cutpipe.synth.scene import R_WORLD_FLANGE_NOMINAL, Scene, SceneParams, make_scene
from cutpipe.synth.sensors import ImageRenderParams
from cutpipe.synth.session import Progress, SessionSpec, record_session
from cutpipe.synth.timing import TimingParams
from cutpipe.synth.truth import check_synth_target, scene_truth, write_truth
from cutpipe.synth.writers import VECTOR3, Stream, Vector3Payload, recording_path, write_recording

__all__ = ["DemoMotion", "DemoParams", "demo_motion", "generate_demos"]

Array = NDArray[np.float64]

#: Stamp of the first sample of demo 0; demo i starts ``i`` minutes later.
DEMO_T0_NS = CALIBRATION_T0_NS + 3600 * 10**9

#: Phase knots of the template: start, above the tissue, pressed in, sliced, lifted.
PHASE_KNOTS = (0.0, 0.2, 0.35, 0.8, 1.0)


@dataclass(frozen=True)
class DemoParams:
    """Parameters of the synthetic demos (all demos of one call share them).

    Attributes
    ----------
    duration_s : float
        Nominal length of the cut itself, s; each demo scales it by
        ``1 ± speed_jitter`` and adds ``pad_s`` of holding still before and after.
    warp_amplitude : float
        Bound of ``|a1| + |a2|`` of the time warp (< 1 keeps it monotone).
    offset_m, offset_z_m : float
        Horizontal offset radius bound and vertical offset bound, m.
    tilt_deg : (lo, hi)
        Tilt angle range about a random horizontal axis through the blade point, deg.
    tremor_m, tremor_deg : float
        Amplitude of each of 3 tremor sinusoids (6–11 Hz) per axis.
    depth_m, slice_length_m : float
        Template cut depth and slice length, m.
    stiffness_n_m, stiffness2_n_m2, friction, drag_n_s_m2 : float
        Tissue model ``k1``, ``k2``, ``μ``, ``c``.
    arm_damping : bool
    mocap : bool
        Add a motion-capture system tracking the knife's rigid body
        (:mod:`cutpipe.synth.mocap`: 120 Hz, 0.2 mm / 0.1 deg per axis), its clock
        ``mocap_offset_s`` late.
    cameras : bool
        Record the cameras (False with ``mocap``: a motion-capture-only session).
        Publish the arm damping topic (the law of :mod:`cutpipe.synth.damping`).
    occlusion_fraction : float
        Expected fraction of frames hidden by the hand, per camera.
    camera_rate_hz, wrench_rate_hz, scale, jpeg_quality, force_noise_n, torque_noise_nm
        As in :class:`cutpipe.synth.calibration.CalibrationParams`.
    """

    duration_s: float = 7.0
    pad_s: float = 0.5
    speed_jitter: float = 0.15
    warp_amplitude: float = 0.5
    offset_m: float = 0.02
    offset_z_m: float = 0.002
    tilt_deg: tuple[float, float] = (1.0, 4.0)
    tremor_m: float = 2e-4
    tremor_deg: float = 0.1
    depth_m: float = 0.015
    slice_length_m: float = 0.10
    pitch_deg: float = 8.0
    stiffness_n_m: float = 400.0
    stiffness2_n_m2: float = 2.0e4
    friction: float = 0.5
    drag_n_s_m2: float = 300.0
    occlusion_fraction: float = 0.03
    camera_rate_hz: float = 30.0
    wrench_rate_hz: float = 1000.0
    scale: float = 1.0
    jpeg_quality: int = 90
    force_noise_n: float = 0.05
    torque_noise_nm: float = 0.002
    arm_damping: bool = True
    mocap: bool = False
    mocap_offset_s: float = 0.015
    cameras: bool = True


def _sines(t: Array, amp: Array, freq: Array, phase: Array) -> Array:
    """Sum of sinusoids per axis: amp, freq, phase shape (3, n_terms) → (n, 3)."""
    arg = 2.0 * np.pi * t[:, None, None] * freq[None] + phase[None]
    out: Array = np.sum(amp[None] * np.sin(arg), axis=-1)
    return out


@dataclass(frozen=True, eq=False)
class DemoMotion:
    """One demo: the template seen through warp, offset, tilt and tremor."""

    scene: Scene
    params: DemoParams
    motion_s: float
    a1: float
    a2: float
    offset_world: Array
    tilt_rotvec: Array
    tremor: tuple[Array, ...]

    @property
    def duration_s(self) -> float:
        """Length of the recording, s."""
        return self.motion_s + 2.0 * self.params.pad_s

    def phase(self, t_s: Array) -> Array:
        """Template phase φ in [0, 1] shown at times ``t_s`` (s from the start)."""
        u = np.clip((np.asarray(t_s) - self.params.pad_s) / self.motion_s, 0.0, 1.0)
        out: Array = (
            u
            + self.a1 * np.sin(2 * np.pi * u) / (2 * np.pi)
            + self.a2 * np.sin(4 * np.pi * u) / (4 * np.pi)
        )
        return np.clip(out, 0.0, 1.0)

    def template(self, phi: Array) -> tuple[Array, Array]:
        """Template blade point (n, 3) m in W and ``R_world_flange`` (n, 3, 3)."""
        p, tissue = self.params, self.scene.tissue
        half = 0.5 * p.slice_length_m
        c = np.array([tissue.center_world[0], tissue.center_world[1], tissue.z_top])
        keys = c + np.array(
            [
                [0.0, -half - 0.01, 0.10],
                [0.0, -half - 0.01, 0.005],
                [0.0, -half, -p.depth_m],
                [0.0, half, -p.depth_m],
                [0.0, half + 0.01, 0.08],
            ]
        )
        pitch = np.deg2rad(p.pitch_deg) * np.array([0.0, 0.0, -1.0, -1.0, 0.0])
        knots = np.array(PHASE_KNOTS)
        j = np.clip(np.searchsorted(knots, phi, side="right") - 1, 0, len(knots) - 2)
        s = min_jerk((phi - knots[j]) / (knots[j + 1] - knots[j]))
        tip = keys[j] + s[:, None] * (keys[j + 1] - keys[j])
        ang = pitch[j] + s * (pitch[j + 1] - pitch[j])
        rv = np.column_stack([ang, np.zeros_like(ang), np.zeros_like(ang)])
        R = Rotation.from_rotvec(rv).as_matrix() @ R_WORLD_FLANGE_NOMINAL
        return tip, R

    def blade_pose(self, t_s: Array) -> tuple[Array, Array]:
        """True blade point (n, 3) m in W and ``R_world_flange`` (n, 3, 3)."""
        t = np.asarray(t_s, dtype=np.float64)
        tip, R = self.template(self.phase(t))
        tip = tip + self.offset_world + _sines(t, *self.tremor[:3])
        R_tremor = Rotation.from_rotvec(_sines(t, *self.tremor[3:])).as_matrix()
        R_tilt = Rotation.from_rotvec(self.tilt_rotvec).as_matrix()
        return tip, R_tremor @ R_tilt @ R

    def pose(self, t_s: Array) -> tuple[Array, Array]:
        """Flange pose, see :meth:`cutpipe.synth.motion.Motion.pose`."""
        tip, R = self.blade_pose(t_s)
        return tip - R @ self.scene.p_blade_flange, R

    def contact_force_world(self, t_s: Array, h: float = 1e-4) -> Array:
        """Tissue force on the blade, shape (n, 3), N in W."""
        p, tissue = self.params, self.scene.tissue
        tip, _ = self.blade_pose(t_s)
        v = (self.blade_pose(t_s + h)[0] - self.blade_pose(t_s - h)[0]) / (2 * h)
        d = tissue.z_top - tip[:, 2]
        inside = np.all(
            np.abs(tip[:, :2] - np.array(tissue.center_world[:2]))
            < 0.5 * np.array(tissue.size[:2]),
            axis=1,
        )
        d = np.where(inside & (d > 0), d, 0.0)
        fn = p.stiffness_n_m * d + p.stiffness2_n_m2 * d * d
        vh = v[:, :2]
        speed = np.linalg.norm(vh, axis=1)
        drag = (
            (p.friction * fn + p.drag_n_s_m2 * d * speed)[:, None]
            * vh
            / np.sqrt(speed**2 + 0.005**2)[:, None]
        )
        return np.column_stack([-drag, fn])


def demo_motion(scene: Scene, params: DemoParams, seed: int, index: int) -> DemoMotion:
    """Draw demo ``index`` of ``seed`` (``np.random.default_rng([seed, 3, index])``)."""
    rng = np.random.default_rng([seed, 3, index])
    p = params
    motion_s = p.duration_s * (1.0 + rng.uniform(-p.speed_jitter, p.speed_jitter))
    a1 = rng.uniform(-p.warp_amplitude, p.warp_amplitude)
    rest = p.warp_amplitude - abs(a1)
    a2 = rng.uniform(-rest, rest)
    ang, r = rng.uniform(0, 2 * np.pi), rng.uniform(0.003, p.offset_m)
    offset = np.array([r * np.cos(ang), r * np.sin(ang), rng.uniform(-p.offset_z_m, p.offset_z_m)])
    axis_ang = rng.uniform(0, 2 * np.pi)
    tilt = np.deg2rad(rng.uniform(*p.tilt_deg)) * np.array([np.cos(axis_ang), np.sin(axis_ang), 0])
    tremor: list[Array] = []
    for amp in (p.tremor_m, np.deg2rad(p.tremor_deg)):
        tremor += [
            amp * rng.uniform(0.5, 1.0, size=(3, 3)),
            rng.uniform(6.0, 11.0, size=(3, 3)),
            rng.uniform(0.0, 2 * np.pi, size=(3, 3)),
        ]
    return DemoMotion(scene, p, float(motion_s), float(a1), float(a2), offset, tilt, tuple(tremor))


def _occlusions(
    rng: np.random.Generator, duration_s: float, fraction: float
) -> list[tuple[float, float]]:
    """Random hand occlusion intervals ``(start, end)`` s, mean length 0.2 s."""
    n = int(rng.poisson(fraction * duration_s / 0.2))
    starts = np.sort(rng.uniform(0.0, duration_s, size=n))
    lengths = rng.uniform(0.1, 0.3, size=n)
    return [(float(s), float(s + ln)) for s, ln in zip(starts, lengths, strict=True)]


def generate_demos(
    out_dir: Path,
    *,
    seed: int,
    fmt: str = "mcap",
    n_demos: int = 4,
    params: DemoParams | None = None,
    progress: Progress | None = None,
    timing: TimingParams | None = None,
    marker: MarkerSpec | None = None,
) -> list[Path]:
    """Write ``n_demos`` synthetic demos of one scenario and their truth files.

    Demo ``i`` is ``demo_seed<seed>_<i:02d>``; it uses the scene of ``seed``
    (as the calibration session of that seed does) and ``[seed, 3, i]`` for its
    own variation. ``timing`` and ``marker`` as in
    :func:`cutpipe.synth.calibration.generate_calibration` (one rig: the same
    clock offsets as its calibration session). Returns the recordings (files
    or bag directories).
    """
    p = params or DemoParams()
    scene_params = SceneParams(scale=p.scale)
    if marker is not None:
        scene_params = replace(scene_params, marker=marker)
    scene = make_scene(seed, scene_params)
    paths = []
    for i in range(n_demos):
        check_synth_target(recording_path(Path(out_dir), f"demo_seed{seed}_{i:02d}", fmt))
    for i in range(n_demos):
        motion = demo_motion(scene, p, seed, i)
        occ_rng = np.random.default_rng([seed, 3, i, 1])
        t0 = DEMO_T0_NS + i * 60 * 10**9
        windows = [_occlusions(occ_rng, motion.duration_s, p.occlusion_fraction) for _ in range(2)]

        def occluded(cam: int, t_ns: NDArray[np.int64], t0: int = t0, w: Any = windows) -> Any:
            t = (t_ns - t0) * 1e-9
            out = np.zeros(len(t), dtype=bool)
            for s, e in w[cam]:
                out |= (t >= s) & (t < e)
            return out

        spec = SessionSpec(
            key=(seed, 3, i),
            t0_ns=t0,
            motion=motion,
            camera_rate_hz=p.camera_rate_hz,
            wrench_rate_hz=p.wrench_rate_hz,
            pose_rate_hz=100.0,
            force_noise_n=p.force_noise_n,
            torque_noise_nm=p.torque_noise_nm,
            render=ImageRenderParams(jpeg_quality=p.jpeg_quality),
            contact_force_world=motion.contact_force_world,
            occluded=occluded,
            timing=timing or TimingParams(),
        )
        name = f"demo_seed{seed}_{i:02d}"
        path = recording_path(Path(out_dir), name, fmt)
        streams, info, arrays = record_session(scene, spec, progress, label=name)
        if p.arm_damping:
            d_ns = t0 + np.arange(0, int(motion.duration_s * 1e9), 10_000_000, dtype=np.int64)
            damp = arm_damping(motion.contact_force_world(((d_ns - t0) * 1e-9).astype(np.float64)))
            items = zip(d_ns.tolist(), (Vector3Payload(row) for row in damp), strict=True)
            streams.append(Stream("/human/arm_damping", VECTOR3, "world", items))
            arrays["damping_t_ns"] = d_ns
            arrays["damping_n_s_m"] = damp
        if p.mocap:
            streams = with_mocap(
                streams, info, motion.pose, t0, motion.duration_s, (seed, 3, i),
                p.mocap_offset_s, p.cameras,
            )  # fmt: skip
        write_recording(path, fmt, streams)
        arrays["traj_phase"] = motion.phase((arrays["traj_t_ns"] - t0) * 1e-9)
        truth = {
            "kind": "demo",
            "seed": seed,
            "index": i,
            "format": fmt,
            "recording": path.name,
            **scene_truth(scene),
            **info,
            "params": {k: getattr(p, k) for k in p.__dataclass_fields__},
            "time_warp": {
                "formula": "phase = u + a1 sin(2 pi u)/(2 pi) + a2 sin(4 pi u)/(4 pi), "
                "u = clip((t - t0_ns*1e-9 - pad_s) / motion_duration_s, 0, 1)",
                "pad_s": p.pad_s,
                "motion_duration_s": motion.motion_s,
                "a1": motion.a1,
                "a2": motion.a2,
                "phase_knots": list(PHASE_KNOTS),
                "phase_segments": ["approach", "press", "slice", "lift"],
            },
            "offset_world_m": motion.offset_world.tolist(),
            "tilt_rotvec_rad": motion.tilt_rotvec.tolist(),
            "occlusions_s": {f"cam{k + 1}": windows[k] for k in range(2)},
        }
        write_truth(path, truth, arrays)
        paths.append(path)
    return paths
