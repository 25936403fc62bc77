"""The summary of a calibration artifact that ``cutpipe inspect CAL --json`` prints."""

from __future__ import annotations

from typing import Any

import numpy as np

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.fields import optional_field

__all__ = ["SUMMARY_KEYS", "summarize"]

#: The keys of the summary, exactly as the issue names them.
SUMMARY_KEYS = (
    "T_world_cam1",
    "T_world_cam2",
    "T_marker_flange",
    "T_flange_sensor",
    "force_bias",
    "torque_bias",
    "mass_kg",
    "com_sensor_m",
    "time_offset_s_cam1",
    "time_offset_s_cam2",
    "marker_size",
    "residuals",
)
#: The keys that are arrays of the calibration.
_ARRAY_KEYS = SUMMARY_KEYS[:-2]


def summarize(art: Artifact) -> dict[str, Any]:
    """The transforms, sensor bias, tool load and residuals of a calibration artifact.

    Parameters
    ----------
    art : Artifact
        Of kind ``calibration``.

    Returns
    -------
    dict
        Exactly :data:`SUMMARY_KEYS`: transforms as 4x4 nested lists (m), biases
        as 3-lists (N, N·m, in S), ``mass_kg`` a float, ``com_sensor_m`` a 3-list
        (m, in S), ``time_offset_s_camK`` floats (s; 0 for a calibration written
        before offsets were estimated), ``marker_size`` the side the transforms are for and
        the one the robot's motion gives (``used_m``, ``est_m``, ``se_m`` m, ``observability``,
        ``observable``, ``text``), ``residuals`` an object of named figures; ``None`` for what
        the session could not calibrate (the report says why).
    """
    if art.kind != "calibration":
        raise ArtifactError(f"{art.path}: expected a calibration artifact, got {art.kind}")
    arrays = art.arrays("calibration")
    out: dict[str, Any] = {}
    for key in _ARRAY_KEYS:
        a = arrays.get(key)
        out[key] = None if a is None else (float(a) if a.ndim == 0 else np.asarray(a).tolist())
    for k in (1, 2):
        key = f"time_offset_s_cam{k}"
        if out[key] is None and f"T_world_cam{k}" in arrays:
            out[key] = 0.0
    size = optional_field(art.manifest, "report.marker_size", object, art.path, None)
    out["marker_size"] = dict(size) if isinstance(size, dict) else None
    out["residuals"] = dict(optional_field(art.manifest, "report.residuals", dict, art.path, {}))
    return out
