"""``[calibrate]``: the parameters of the calibration stage, validated field by field."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

from cutpipe.core.config import Config, check_params, unknown_key
from cutpipe.core.errors import ConfigError

__all__ = ["CalibrateParams", "calibrate_params"]


@dataclass(frozen=True)
class CalibrateParams:
    """Thresholds and limits of ``cutpipe calibrate`` (the ``[calibrate]`` TOML table).

    Attributes
    ----------
    max_speed_m_s : float or None, m/s
        The flange counts as still below this linear speed; None (default):
        estimated from the session's speed noise (:mod:`cutpipe.calibrate.static`).
    max_angular_speed_deg_s : float or None, deg/s
        ... and below this angular speed; None: estimated likewise.
    speed_window_s : float or None, s
        Span of the differences the speeds are measured over; None: five
        flange sample periods (0.02-0.1 s).
    min_static_s : float or None, s
        Least duration of a static window, after trimming; None: long enough
        for 3 camera frames and 5 flange samples at the session's rates.
    trim_s : float or None, s
        Cut from both ends of every static window; None: the unsettled ends
        seen in the data and 10 % of the window's length at each end.
    min_poses_hand_eye : int
        Least static poses with the marker seen (per camera) for hand-eye.
    min_poses_gravity : int
        Least static poses with wrench samples for the gravity identification.
    min_rotation_spread_deg : float, deg
        Least RMS spread of the static orientations about their second
        principal axis; below it the session is rotation-poor (translations only,
        or rotations about one axis) and hand-eye is refused.
    min_gravity_cone_deg : float, deg
        Least largest angle between two gravity directions in the sensor frame.
    max_condition : float
        Largest condition number of the column-scaled gravity design matrix.
    robust_scale_px : float, px
        ``f_scale`` of the soft-L1 loss of the reprojection refinement.
    max_time_offset_s : float, s
        Bound of the search for each camera's clock offset; 0 turns the
        estimate off (offsets 0).
    marker_size : {"configured", "estimate"}
        The side the transforms are for: ``[marker] size_m`` (default; the side the
        robot's motion gives is estimated, reported and checked against it), or the
        estimate where it is observable (:mod:`cutpipe.calibrate.marker_size`).
    """

    max_speed_m_s: float | None = None
    max_angular_speed_deg_s: float | None = None
    speed_window_s: float | None = None
    min_static_s: float | None = None
    trim_s: float | None = None
    min_poses_hand_eye: int = 6
    min_poses_gravity: int = 6
    min_rotation_spread_deg: float = 5.0
    min_gravity_cone_deg: float = 30.0
    max_condition: float = 50.0
    robust_scale_px: float = 1.0
    max_time_offset_s: float = 0.2
    marker_size: str = "configured"

    def as_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON data (for manifests and hashing)."""
        return asdict(self)


_INTS = ("min_poses_hand_eye", "min_poses_gravity")
#: Values of ``[calibrate] marker_size``.
MARKER_SIZES = ("configured", "estimate")

#: Ranges a type cannot say (see :func:`cutpipe.core.config.check_params`).
BOUNDS = {
    "min_rotation_spread_deg": (0.0, 180.0, "an angle, deg"),
    "min_gravity_cone_deg": (0.0, 180.0, "an angle, deg"),
    "min_poses_hand_eye": (3, 100_000, "static poses"),
    "min_poses_gravity": (3, 100_000, "static poses"),
}
_NONNEG = ("trim_s", "max_time_offset_s", "min_rotation_spread_deg", "min_gravity_cone_deg")


def calibrate_params(config: Config) -> CalibrateParams:
    """Validate ``config``'s ``[calibrate]`` table into :class:`CalibrateParams`.

    Raises
    ------
    ConfigError
        On an unknown key or a value of the wrong type or range, naming
        ``[calibrate] key``.
    """
    raw: Mapping[str, Any] = config.stages.get("calibrate", {})
    where = config.source or "config"
    known = tuple(f.name for f in fields(CalibrateParams))
    values: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in known:
            raise ConfigError(f"{where}: [calibrate] {key}: {unknown_key(key, known)}")
        if key == "marker_size":
            if value not in MARKER_SIZES:
                raise ConfigError(
                    f"{where}: [calibrate] marker_size: expected one of "
                    f"{', '.join(map(repr, MARKER_SIZES))}, got {value!r}"
                )
            values[key] = value
            continue
        if key in _INTS:
            if isinstance(value, bool) or not isinstance(value, int) or value < 3:
                raise ConfigError(
                    f"{where}: [calibrate] {key}: expected an integer >= 3, got {value!r}"
                )
            values[key] = value
            continue
        ok = not isinstance(value, bool) and isinstance(value, int | float)
        if ok and key in _NONNEG:
            ok = value >= 0
        elif ok:
            ok = value > 0
        if not ok:
            kind = "a number >= 0" if key in _NONNEG else "a positive number"
            raise ConfigError(f"{where}: [calibrate] {key}: expected {kind}, got {value!r}")
        values[key] = float(value)
    params = CalibrateParams(**values)
    check_params(params, "calibrate", where, BOUNDS)
    return params
