"""The TOML configuration of docs/contract.md, validated field by field.

A file names only what differs from the defaults. Unknown keys in a known
table are refused (a misspelt key must not be silently ignored); tables of
stages this version does not have yet are kept as they are for those stages.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from cutpipe.core.camera import MarkerSpec
from cutpipe.core.errors import ConfigError, library_reason

__all__ = [
    "MAX_SAMPLES",
    "ROLES",
    "Config",
    "IngestParams",
    "TopicMap",
    "check_params",
    "load_config",
    "unknown_key",
]

#: The memory bound of the arrays a config value implies (samples x basis
#: functions, bins): 2e7 float64, 160 MB; a stage that would allocate more
#: refuses the value, naming the key, instead.
MAX_SAMPLES = 20_000_000

Bounds = Mapping[str, tuple[float | None, float | None, str]]

#: Ranges of keys that size work or memory, or must stay within the contract, beyond
#: what each stage's own ``BOUNDS`` says (the tighter end of both applies).
CONTRACT_BOUNDS: Mapping[str, Bounds] = {
    "align": {"rate_hz": (1.0, None, "the pose grid of a demo: at least 1 Hz")},
    "simulate": {
        "plate_stiffness_n_m": (None, 1e12, "the implicit admittance update's stable range"),
        "plate_shear_stiffness_n_m": (None, 1e12, "the implicit admittance update's range"),
    },
    "fit": {
        "stiffness": (None, 1e6, "a DMP gain; the rollout's Euler step diverges beyond"),
        "damping": (None, 1e6, "a DMP gain; the rollout's Euler step diverges beyond"),
    },
}
#: ``[ingest] workers`` at most this many per core of the machine.
WORKERS_PER_CORE = 4

#: Roles of a recording whose topic ingest looks for (docs/contract.md, Recordings).
ROLES: tuple[str, ...] = (
    "wrench",
    "flange_pose",
    "joint_states",
    "cam1",
    "cam2",
    "arm_damping",
    "tool_pose",
)

#: Stage tables that later stages read; kept verbatim until then.
STAGE_TABLES = ("calibrate", "align", "fit", "vic", "simulate", "view", "report", "run")


@dataclass(frozen=True)
class TopicMap:
    """Topic names by role; defaults as in docs/contract.md."""

    cam1_image: str = "/cam1/image_raw/compressed"
    cam1_info: str = "/cam1/camera_info"
    cam2_image: str = "/cam2/image_raw/compressed"
    cam2_info: str = "/cam2/camera_info"
    wrench: str = "/ft_sensor/wrench"
    flange_pose: str = "/robot/flange_pose"
    joint_states: str = "/joint_states"
    arm_damping: str = "/human/arm_damping"
    tool_pose: str = "/mocap/knife/pose"

    def image(self, camera: str) -> str:
        return str(getattr(self, f"{camera}_image"))

    def info(self, camera: str) -> str:
        return str(getattr(self, f"{camera}_info"))


@dataclass(frozen=True)
class IngestParams:
    """``[ingest]``: which roles must be present, and detection parallelism.

    ``require`` lists roles (``wrench``, ``flange_pose``, ``joint_states``,
    ``cam1``, ``cam2``) whose absence is fatal; by default a recording only
    needs one of them. ``workers`` = 0 chooses: a pool of up to every core, started only
    when the measured cost per image says it finishes sooner than inline.
    ``force_range_n`` and ``torque_range_nm``: the F/T sensor's range; a sample
    beyond it is implausible, dropped and counted (:mod:`cutpipe.ingest.plausible`).
    """

    require: tuple[str, ...] = ()
    workers: int = 0
    force_range_n: float = 2000.0
    torque_range_nm: float = 200.0


@dataclass(frozen=True)
class Config:
    """The whole configuration; ``source`` is the file it came from (or ``""``)."""

    marker: MarkerSpec = field(default_factory=MarkerSpec)
    T_flange_sensor: tuple[tuple[float, ...], ...] | None = None
    sensor_frame: str | None = None
    topics: TopicMap = field(default_factory=TopicMap)
    ingest: IngestParams = field(default_factory=IngestParams)
    stages: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    source: str = ""

    def flange_sensor(self) -> np.ndarray:
        """T_flange_sensor as a 4x4 array; refuses when the config does not give it."""
        if self.T_flange_sensor is None:
            raise ConfigError(
                f"{self.source or 'config'}: [tool] T_flange_sensor is required for F/T "
                "processing (a 4x4 matrix, metres)"
            )
        return np.array(self.T_flange_sensor, dtype=np.float64)

    def params_of(self, *parts: str) -> dict[str, Any]:
        """The named parts of the config as plain JSON data (for manifests and hashing)."""
        out: dict[str, Any] = {}
        for p in parts:
            value = getattr(self, p)
            out[p] = asdict(value) if hasattr(value, "__dataclass_fields__") else value
        plain: dict[str, Any] = _jsonable(out)
        return plain


def _numbers(value: Any) -> Iterator[float]:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, int | float):
        yield float(value)
    elif isinstance(value, tuple | list):
        for v in value:
            yield from _numbers(v)


def check_params(params: Any, table: str, where: str, bounds: Bounds | None = None) -> None:
    """Check every number of a stage's params dataclass: finite, and within ``bounds``.

    Runs over the dataclass's fields, so a key added to a stage's params later is
    checked for finiteness without more code; ``bounds`` maps a field to
    ``(lowest, highest, why)`` (either end ``None``) for ranges a type cannot say,
    such as the memory bound of a sample count.

    Raises
    ------
    ConfigError
        ``<where>: [table] key: ...``, naming the value and what is allowed.
    """
    for f in fields(params):
        for x in _numbers(getattr(params, f.name)):
            if not math.isfinite(x):
                raise ConfigError(f"{where}: [{table}] {f.name}: expected a finite number, got {x}")
            lo, hi, why = _bound(table, f.name, bounds)
            if (lo is not None and x < lo) or (hi is not None and x > hi):
                span = (
                    f"{lo:g}..{hi:g}"
                    if lo is not None and hi is not None
                    else (f">= {lo:g}" if lo is not None else f"<= {hi:g}")
                )
                reason = f" ({why})" if why else ""
                raise ConfigError(
                    f"{where}: [{table}] {f.name}: expected {span}{reason}, got {x:g}"
                )


def _bound(table: str, key: str, bounds: Bounds | None) -> tuple[float | None, float | None, str]:
    """The tighter of the stage's own bound of ``key`` and :data:`CONTRACT_BOUNDS`'s."""
    lo1, hi1, why1 = (bounds or {}).get(key, (None, None, ""))
    lo2, hi2, why2 = CONTRACT_BOUNDS.get(table, {}).get(key, (None, None, ""))
    lows = [v for v in (lo1, lo2) if v is not None]
    highs = [v for v in (hi1, hi2) if v is not None]
    why = "; ".join(w for w in (why1, why2) if w)
    return (max(lows) if lows else None, min(highs) if highs else None, why)


def unknown_key(key: str, known: Iterable[str]) -> str:
    """``unknown key; did you mean 'x'?``, or the known keys when none is close."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    if close:
        return f"unknown key; did you mean {close[0]!r}?"
    listed = ", ".join(known)
    return "unknown key; known keys: " + (listed if len(listed) <= 90 else listed[:87] + "...")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    return obj


class _Checker:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, table: str, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.source}: [{table}] {key}: {msg}")

    def table(self, doc: Mapping[str, Any], name: str, known: tuple[str, ...]) -> dict[str, Any]:
        raw = doc.get(name, {})
        if not isinstance(raw, dict):
            raise ConfigError(f"{self.source}: [{name}] must be a table")
        unknown = sorted(set(raw) - set(known))
        if unknown:
            raise self.fail(name, unknown[0], unknown_key(unknown[0], known))
        return raw

    def string(self, table: str, key: str, value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(table, key, f"expected a non-empty string, got {value!r}")
        return value

    def integer(self, table: str, key: str, value: Any, minimum: int = 0) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(table, key, f"expected an integer >= {minimum}, got {value!r}")
        return value

    def positive(self, table: str, key: str, value: Any) -> float:
        ok = not isinstance(value, bool) and isinstance(value, int | float)
        if not ok or not value > 0 or not math.isfinite(value):
            raise self.fail(table, key, f"expected a finite positive number, got {value!r}")
        return float(value)


def _marker(c: _Checker, doc: Mapping[str, Any]) -> MarkerSpec:
    raw = c.table(doc, "marker", ("dictionary", "id", "size_m"))
    spec = MarkerSpec()
    if "dictionary" in raw:
        name = c.string("marker", "dictionary", raw["dictionary"])
        import cv2

        if not name.startswith("DICT_") or not hasattr(cv2.aruco, name):
            raise c.fail(
                "marker", "dictionary", f"{name!r} is not a cv2.aruco predefined dictionary"
            )
        spec = replace(spec, dictionary=name)
    if "id" in raw:
        spec = replace(spec, marker_id=c.integer("marker", "id", raw["id"]))
        n = _dictionary_size(spec.dictionary)
        if spec.marker_id >= n:
            raise c.fail(
                "marker",
                "id",
                f"expected 0..{n - 1} (the ids of {spec.dictionary}), got {spec.marker_id}",
            )
    if "size_m" in raw:
        spec = replace(spec, size_m=c.positive("marker", "size_m", raw["size_m"]))
        if spec.size_m > 10.0:
            raise c.fail("marker", "size_m", f"expected at most 10 m, got {spec.size_m:g}")
    return spec


def _dictionary_size(name: str) -> int:
    """How many markers the cv2.aruco predefined dictionary ``name`` holds."""
    import cv2

    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    return int(d.bytesList.shape[0])


def _sensor_frame(c: _Checker, doc: Mapping[str, Any]) -> str | None:
    raw = doc.get("tool", {})
    if isinstance(raw, dict) and "sensor_frame" in raw:
        return c.string("tool", "sensor_frame", raw["sensor_frame"])
    return None


def _tool(c: _Checker, doc: Mapping[str, Any]) -> tuple[tuple[float, ...], ...] | None:
    raw = c.table(doc, "tool", ("T_flange_sensor", "sensor_frame"))
    if "T_flange_sensor" not in raw:
        return None
    value = raw["T_flange_sensor"]
    try:
        T = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise c.fail("tool", "T_flange_sensor", "expected a 4x4 matrix of numbers") from None
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise c.fail("tool", "T_flange_sensor", f"expected a 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if (
        not np.allclose(T[3], [0, 0, 0, 1])
        or not np.allclose(R @ R.T, np.eye(3), atol=1e-6)
        or (np.linalg.det(R) < 0)
    ):
        raise c.fail(
            "tool",
            "T_flange_sensor",
            "not a rigid transform (rotation must be orthonormal, det +1, last row 0 0 0 1)",
        )
    return tuple(tuple(float(x) for x in row) for row in T)


def _topics(c: _Checker, doc: Mapping[str, Any]) -> TopicMap:
    names = tuple(f.name for f in fields(TopicMap))
    raw = c.table(doc, "topics", names)
    values = {k: c.string("topics", k, v) for k, v in raw.items()}
    for k, v in values.items():
        if k == "flange_pose" and v.startswith("tf:"):  # a frame chain on /tf, /tf_static
            if not re.fullmatch(r"tf:[^\s>]+->[^\s>]+", v):
                raise c.fail("topics", k, f"expected a topic or tf:<base>-><tool>, got {v!r}")
            continue
        if not v.startswith("/"):
            raise c.fail("topics", k, f"topic names start with '/', got {v!r}")
    return TopicMap(**values)


def _ingest(c: _Checker, doc: Mapping[str, Any]) -> IngestParams:
    raw = c.table(doc, "ingest", ("require", "workers", "force_range_n", "torque_range_nm"))
    params = IngestParams()
    if "require" in raw:
        req = raw["require"]
        if not isinstance(req, list) or any(r not in ROLES for r in req):
            raise c.fail("ingest", "require", f"expected a list of roles from {ROLES}, got {req!r}")
        params = replace(params, require=tuple(req))
    if "workers" in raw:
        workers = c.integer("ingest", "workers", raw["workers"])
        most = (os.cpu_count() or 1) * WORKERS_PER_CORE
        if workers > most:
            raise c.fail(
                "ingest",
                "workers",
                f"expected 0..{most} (this machine's cores x "
                f"{WORKERS_PER_CORE}; 0 = every core), got {workers}",
            )
        params = replace(params, workers=workers)
    if "force_range_n" in raw:
        f = c.positive("ingest", "force_range_n", raw["force_range_n"])
        params = replace(params, force_range_n=f)
    if "torque_range_nm" in raw:
        t = c.positive("ingest", "torque_range_nm", raw["torque_range_nm"])
        params = replace(params, torque_range_nm=t)
    return params


def config_from_dict(doc: Mapping[str, Any], source: str = "config") -> Config:
    """Validate a parsed TOML document."""
    c = _Checker(source)
    known = ("marker", "tool", "topics", "ingest", *STAGE_TABLES)
    unknown = sorted(set(doc) - set(known))
    if unknown:
        raise ConfigError(f"{source}: unknown table [{unknown[0]}]; known: {', '.join(known)}")
    for name, value in doc.items():
        if not isinstance(value, dict):
            raise ConfigError(
                f"{source}: [{name}] must be a table of keys, got {value!r} "
                f"(write [{name}] on its own line, then key = value lines)"
            )
    stages = {name: dict(doc[name]) for name in STAGE_TABLES if name in doc}
    return Config(
        marker=_marker(c, doc),
        T_flange_sensor=_tool(c, doc),
        sensor_frame=_sensor_frame(c, doc),
        topics=_topics(c, doc),
        ingest=_ingest(c, doc),
        stages=stages,
        source=source,
    )


def load_config(path: Path | None) -> Config:
    """Read and validate ``path``; ``None`` gives the defaults."""
    if path is None:
        return Config()
    try:
        with Path(path).open("rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: config file not found") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML ({library_reason(err)})") from err
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a cutpipe config") from None
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start}); "
            "save the config as UTF-8"
        ) from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read config ({err.strerror})") from err
    return config_from_dict(doc, str(path))
