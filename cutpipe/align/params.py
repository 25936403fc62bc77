"""``[align]``: the parameters of the align stage, validated into a frozen dataclass."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from cutpipe.core.config import Config, check_params, unknown_key
from cutpipe.core.errors import ConfigError

__all__ = ["DTW_FEATURES", "AlignParams", "align_params"]

#: Columns of the demo table that DTW may compare.
DTW_FEATURES = ("x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


@dataclass(frozen=True)
class AlignParams:
    """Parameters of pose fusion, wrench compensation, trimming and DTW.

    Attributes
    ----------
    rate_hz : float
        Rate of the demo table, Hz (the robot's control rate).
    min_visible_share : float
        Smallest share (0..1) of camera frames, both cameras pooled, in which
        the marker must be detected; below it the demo is refused.
    max_gap_s : float
        Longest time without any detection the filter may bridge, s.
    corner_noise_px : float
        Standard deviation of one detected corner coordinate, px; ``0`` estimates
        it per camera from the PnP reprojection residuals of the recording.
    accel_noise : float
        Spectral density of the white-noise acceleration of the hand, m²/s³.
    ang_accel_noise : float
        Spectral density of the white-noise angular acceleration, rad²/s³.
    gate_chi2 : float
        Mahalanobis gate (squared, 6 degrees of freedom) of a detection against
        the prediction; detections beyond it (IPPE flips) are rejected.
    wrench_cutoff_hz : float or None
        Cut-off of the zero-phase Butterworth low-pass of the raw wrench, Hz;
        None (default): 80 Hz, or 0.4 times the F/T rate where that is lower
        (a 100 Hz sensor is filtered at 40 Hz).
    wrench_filter_order : int
        Order of that Butterworth filter (applied forward and backward).
    trim_speed_m_s, trim_force_n : float
        A sample is active when the flange speed or the compensated force
        magnitude exceeds these; idle samples before the first and after the
        last active one are trimmed.
    trim_margin_s : float
        Idle time kept on each side of the active part, s.
    dtw_features : tuple of str
        Demo table columns DTW compares (standardised per group: position,
        orientation, force, torque).
    dtw_lowpass_s : float, s
        Standard deviation of the Gaussian low-pass of the compared features
        (tremor and noise carry no phase); ``0`` compares them raw.
    dtw_tool_point : bool
        Compare the path of the estimated tool point (the point that repeats
        the task, see :mod:`cutpipe.align.toolpoint`) instead of the flange's.
    """

    rate_hz: float = 50.0
    min_visible_share: float = 0.5
    max_gap_s: float = 0.5
    corner_noise_px: float = 0.0
    accel_noise: float = 0.01
    ang_accel_noise: float = 1.0
    gate_chi2: float = 30.0
    wrench_cutoff_hz: float | None = None
    wrench_filter_order: int = 4
    trim_speed_m_s: float = 0.03
    trim_force_n: float = 0.3
    trim_margin_s: float = 0.1
    dtw_features: tuple[str, ...] = ("x", "y", "z")
    dtw_lowpass_s: float = 0.04
    dtw_tool_point: bool = True

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready parameters (for the manifest and the cache key)."""
        d = asdict(self)
        d["dtw_features"] = list(self.dtw_features)
        return d


_SHARES = ("min_visible_share",)

#: Ranges a type cannot say (see :func:`cutpipe.core.config.check_params`).
BOUNDS = {
    "rate_hz": (None, 10_000.0, "a memory bound: samples per second of demo"),
    "wrench_cutoff_hz": (None, 1e6, "Hz"),
    "max_gap_s": (None, 3600.0, "s"),
}
_NONNEG = (
    "corner_noise_px",
    "trim_margin_s",
    "trim_speed_m_s",
    "trim_force_n",
    "dtw_lowpass_s",
)


def _fail(source: str, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{source}: [align] {key}: {msg}")


def params_from_mapping(raw: Mapping[str, Any], source: str = "config") -> AlignParams:
    """Validate a raw ``[align]`` table; unknown keys are refused."""
    known = tuple(f.name for f in fields(AlignParams))
    unknown = sorted(set(raw) - set(known))
    if unknown:
        raise _fail(source, unknown[0], unknown_key(unknown[0], known))
    values: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "dtw_features":
            if (
                not isinstance(value, list)
                or not value
                or any(v not in DTW_FEATURES for v in value)
            ):
                raise _fail(source, key, f"expected a non-empty list of {', '.join(DTW_FEATURES)}")
            values[key] = tuple(value)
            continue
        if key == "dtw_tool_point":
            if not isinstance(value, bool):
                raise _fail(source, key, f"expected true or false, got {value!r}")
            values[key] = value
            continue
        if key == "wrench_filter_order":
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 10:
                raise _fail(source, key, f"expected an integer 1..10, got {value!r}")
            values[key] = value
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(source, key, f"expected a number, got {value!r}")
        v = float(value)
        if key in _SHARES and not 0.0 <= v <= 1.0:
            raise _fail(source, key, f"expected a share between 0 and 1, got {value!r}")
        if key in _NONNEG and v < 0.0:
            raise _fail(source, key, f"expected a number >= 0, got {value!r}")
        if key not in _SHARES and key not in _NONNEG and not v > 0.0:
            raise _fail(source, key, f"expected a positive number, got {value!r}")
        values[key] = v
    params = replace(AlignParams(), **values)
    check_params(params, "align", source, BOUNDS)
    return params


def align_params(config: Config) -> AlignParams:
    """The ``[align]`` table of ``config`` as :class:`AlignParams`."""
    raw = config.stages.get("align", {})
    return params_from_mapping(raw, config.source or "config")
