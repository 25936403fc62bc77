"""Ground-truth files written next to every synthetic recording.

``<stem>.truth.json``
    The scene (``T_world_cam1``, ``T_world_cam2``, ``T_marker_flange``,
    ``T_flange_sensor`` as 4x4 lists, camera intrinsics, ``mass_kg``,
    ``com_sensor_m``, ``force_bias``, ``torque_bias``, the marker), ``seed``,
    ``format``, the recording's start time, and the session-specific part
    (static pose windows for calibration, the time warp for demos).
``<stem>.truth.npz``
    Arrays (load with ``allow_pickle=False``): per image ``image_t_ns``,
    ``image_camera`` (0 for cam1, 1 for cam2), ``image_visible``,
    ``image_occluded``, ``image_T_cam_marker`` (n, 4, 4); the dense true flange
    trajectory at 1 kHz ``traj_t_ns``, ``traj_x`` (n, 3) m, ``traj_quat_wxyz``
    (n, 4); on the same grid ``wrench_flange_true`` (n, 6), the contact wrench
    at E in E (the true compensated wrench; zero without contact),
    ``gravity_wrench_sensor`` (n, 6) at S in S (``m R_sensor_world g`` and
    ``c ×`` that); for calibration sessions with the inertial term
    ``inertial_wrench_sensor`` (n, 6) at S in S (``−m R_sensor_world a``, zero
    in the dwells); for demos ``traj_phase`` (n,), the phase in [0, 1] of the
    scenario template each sample shows.

Both files are byte-identical for the same seed and parameters (the npz is
written with fixed zip timestamps).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.constants import GRAVITY_WORLD
from cutpipe.core.errors import OutputError
from cutpipe.core.npz import npz_bytes
from cutpipe.synth.scene import Scene

__all__ = ["check_synth_target", "scene_truth", "truth_paths", "write_truth"]


def truth_paths(recording: Path) -> tuple[Path, Path]:
    """``(<stem>.truth.json, <stem>.truth.npz)`` beside a recording file or bag directory."""
    stem = recording.name.removesuffix(".mcap").removesuffix(".bag")
    return recording.with_name(f"{stem}.truth.json"), recording.with_name(f"{stem}.truth.npz")


def check_synth_target(recording: Path) -> None:
    """Refuse to replace a recording that synth did not write (no truth file beside it).

    Raises
    ------
    OutputError
        ``recording`` exists but ``<stem>.truth.json`` does not: a user's recording.
    """
    if os.path.lexists(recording) and not truth_paths(recording)[0].is_file():
        raise OutputError(
            f"--out: {recording} exists and is not a recording cutpipe synth wrote "
            "(no truth file beside it); choose another --out folder or --seed"
        )


def _lists(a: NDArray[Any]) -> Any:
    return np.asarray(a, dtype=np.float64).tolist()


def scene_truth(scene: Scene) -> dict[str, Any]:
    """The JSON-ready description of a scene."""
    cams = {}
    for k, cam in enumerate(scene.cameras):
        cams[f"cam{k + 1}"] = {
            "width": cam.width,
            "height": cam.height,
            "K": _lists(cam.K),
            "D": _lists(cam.D),
            "distortion_model": cam.distortion_model,
        }
    return {
        "T_world_cam1": _lists(scene.T_world_cam[0]),
        "T_world_cam2": _lists(scene.T_world_cam[1]),
        "T_marker_flange": _lists(scene.T_marker_flange),
        "T_flange_sensor": _lists(scene.T_flange_sensor),
        "cameras": cams,
        "mass_kg": scene.mass_kg,
        "com_sensor_m": _lists(scene.com_sensor_m),
        "force_bias": _lists(scene.force_bias),
        "torque_bias": _lists(scene.torque_bias),
        "gravity_world": GRAVITY_WORLD.tolist(),
        "p_blade_flange_m": _lists(scene.p_blade_flange),
        "marker": {
            "dictionary": scene.marker.dictionary,
            "id": scene.marker.marker_id,
            "size_m": scene.marker.size_m,
        },
        "tissue": {
            "center_world_m": list(scene.tissue.center_world),
            "size_m": list(scene.tissue.size),
            "z_top_m": scene.tissue.z_top,
        },
    }


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_truth(
    recording: Path, info: Mapping[str, Any], arrays: Mapping[str, NDArray[Any]]
) -> tuple[Path, Path]:
    """Write ``<stem>.truth.json`` and ``<stem>.truth.npz`` beside ``recording``, atomically."""
    json_path, npz_path = truth_paths(recording)
    text = json.dumps(info, indent=2, sort_keys=False) + "\n"
    _atomic_write(npz_path, npz_bytes(arrays))
    _atomic_write(json_path, text.encode())
    return json_path, npz_path
