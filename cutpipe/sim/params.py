"""``[simulate]``: the parameters of the simulate stage, validated field by field.

::

    [simulate]
    robot = "ur5e"
    mu = 0.5                       # knife-tissue friction (Mu et al.: onion 0.477, potato 0.7)
    toughness_n_m = 100.0          # fracture toughness, J/m^2 = N/m of edge
    tissue_yield_m = 0.004         # indentation at fracture (the press phase)
    tissue_size_m = [0.10, 0.05, 0.04]   # length along the cut, width, height
    plate_stiffness_n_m = 1.0e5        # a plastic board
    plate_damping_n_s_m = 0.0
    admittance_update = "implicit"     # or "explicit" (stable only below ~4000 N/m)
    plate_shear_stiffness_n_m = 200.0   # the plate friction's pre-slip spring
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from cutpipe.core.config import Config, check_params, unknown_key
from cutpipe.core.errors import ConfigError
from cutpipe.robots import ROBOTS
from cutpipe.sim.edge import curve_problem
from cutpipe.sim.presets import MATERIALS, PressPushSlice
from cutpipe.sim.registry import parse_controllers
from cutpipe.sim.tissue import contour_problem
from cutpipe.sim.vic_params import VicSimParams, parse_experiments, vic_sim_params

__all__ = [
    "CONTROLLERS",
    "MATERIALS",
    "PressPushSlice",
    "RATE_HZ",
    "UPDATES",
    "SimParams",
    "parse_controllers",
    "parse_offsets",
    "sim_params",
]

#: The control rate of the paper's robot (docs/method.md §6), Hz.
RATE_HZ = 50.0

#: The controllers run by default (all of :mod:`cutpipe.sim.registry` lists more).
CONTROLLERS = ("ivac", "position", "press-push-slice")

#: The admittance's integrations (:mod:`cutpipe.sim.stability`).
UPDATES = ("implicit", "explicit")

Vec3 = tuple[float, float, float]
Profile = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class SimParams:
    """Parameters of ``cutpipe simulate`` (the ``[simulate]`` TOML table and the options).

    Attributes
    ----------
    robot : str
        A shipped robot model (:data:`cutpipe.robots.ROBOTS`).
    controllers : tuple of str
        Names of :mod:`cutpipe.sim.registry`: ``ivac``, ``position`` (the same
        reference without admittance), ``press-push-slice`` (:mod:`cutpipe.sim.pps`).
    plate_offsets_m : tuple of float, m
        Plate heights relative to the nominal plate (the skill's deepest edge point).
    base_xyz_m : (x, y, z) or None, m
        Robot base position in W; None: at the origin of W (the demos' robot
        base), or shifted towards the workspace when that is out of reach.
    mu : float
        Knife-tissue friction coefficient.
    toughness_n_m : float, N/m (J/m²)
        Fracture toughness: force per metre of edge advancing into uncut tissue.
    tissue_yield_m : float, m
        δ_y: how far the edge presses the tissue (elastically) before it
        fractures, and the pre-slip travel along the edge before it slides;
        the tissue's stiffness is G / δ_y per metre of edge in contact.
    tissue_size_m : (length, width, height), m
        The block along the cutting direction, across it, and its height.
    plate_stiffness_n_m, plate_damping_n_s_m : float
        The board as a spring-damper on the edge's tip (default 1e5 N/m, a
        plastic board). The implicit update holds any stiffness up to its
        conditioning bound (:mod:`cutpipe.sim.stability`, eq. 2); the explicit
        one only while ``Δt (k + K) m + 2 c m < 2`` (eq. 1, a few thousand
        N/m). Above the bound of the chosen update the stage refuses, naming it.
    admittance_update : str
        ``implicit`` (backward Euler, the default) or ``explicit`` (the force
        at the step's start).
    plate_mu : float
        Friction of the edge sliding on the plate.
    plate_shear_stiffness_n_m : float, N/m
        The plate friction's pre-slip spring (in series with the slider of
        strength ``plate_mu F_n``): soft enough for the 50 Hz admittance, at
        the price of a pre-slip travel ``plate_mu F_n / k_t`` (see
        :mod:`cutpipe.sim.plate`).
    knife_edge_m : ((x, y, z), (x, y, z)), m in E
        The edge as a segment in the flange frame (default: the sample set-up's
        blade along x_E, edge 0.10 m below the flange, through the contact point
        (0.08, 0, 0.10) of :mod:`cutpipe.synth.scene`, 0.12 m long).
    drift_gain : float, 1/s
        Gain of the drift compensation ``J#_M k log6(X_r⁻¹ X_d)``.
    force_limit_n : float, N
        Protective stop: a run ends when the contact force exceeds it.
    max_deviation_m : float, m
        Divergence: admittance deviation |X_m − X_r| beyond this stops with an error.
    through_tol_m : float, m
        A kerf bin counts as cut through where the edge came within this of
        the plate (its ligament under the crack front at most
        ``tissue_yield_m + through_tol_m``, see :mod:`cutpipe.sim.contact`).
    kerf_bin_m : float, m
        Resolution of the kerf profile along the cut.
    material : str
        A friction preset (:data:`MATERIALS`: foam 0.5, onion 0.477, potato
        0.7, the paper's measurements); sets ``mu`` unless ``mu`` is given.
    edge_profile_m, spine_profile_m : ((s, h), ...) or None, m
        Points of the blade's edge and spine in the knife frame
        (:mod:`cutpipe.sim.edge`); None: a straight edge along
        ``knife_edge_m`` and a straight spine 30 mm above it.
    edge_degree, spine_degree : int
        Degrees of their polynomial fits.
    tissue_contour_m : ((u, z), ...) or None, m
        The block's closed cross-section (:mod:`cutpipe.sim.tissue`); None:
        the box ``tissue_size_m``.
    pps : PressPushSlice
        The press-push-slice controller's gains (``[simulate.pps]``).
    vic : VicSimParams
        The torque-level runs of the variable-impedance controllers and the
        paper's experiments (``[simulate.vic]``, :mod:`cutpipe.sim.vic_params`).
    """

    robot: str = "ur5e"
    controllers: tuple[str, ...] = CONTROLLERS
    plate_offsets_m: tuple[float, ...] = (-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03)
    base_xyz_m: Vec3 | None = None
    mu: float = 0.5
    toughness_n_m: float = 100.0
    tissue_yield_m: float = 0.004
    tissue_size_m: Vec3 = (0.10, 0.05, 0.04)
    plate_stiffness_n_m: float = 1.0e5
    plate_damping_n_s_m: float = 0.0
    admittance_update: str = "implicit"
    plate_mu: float = 0.3
    plate_shear_stiffness_n_m: float = 200.0
    knife_edge_m: tuple[Vec3, Vec3] = ((0.02, 0.0, 0.10), (0.14, 0.0, 0.10))
    drift_gain: float = 10.0
    force_limit_n: float = 300.0
    max_deviation_m: float = 0.10
    through_tol_m: float = 0.002
    kerf_bin_m: float = 1e-4
    material: str = "foam"
    edge_profile_m: Profile | None = None
    edge_degree: int = 1
    spine_profile_m: Profile | None = None
    spine_degree: int = 1
    tissue_contour_m: Profile | None = None
    pps: PressPushSlice = PressPushSlice()
    vic: VicSimParams = VicSimParams()

    def as_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON data (for manifests and hashing)."""
        plain: dict[str, Any] = _lists(asdict(self))
        return plain


def _lists(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _lists(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_lists(v) for v in obj]
    return obj


#: Ranges a type cannot say (see :func:`cutpipe.core.config.check_params`).
BOUNDS = {
    "kerf_bin_m": (1e-6, 0.01, "a memory bound: kerf bins along the block"),
    "tissue_size_m": (None, 10.0, "m"),
    "mu": (None, 100.0, "a friction coefficient"),
    "plate_mu": (None, 100.0, "a friction coefficient"),
}

_KEYS = tuple(
    f.name
    for f in fields(SimParams)
    if f.name not in ("controllers", "plate_offsets_m", "pps", "vic")
)
_PPS_KEYS = tuple(f.name for f in fields(PressPushSlice))


def _fail(where: str, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{where}: [simulate] {key}: {msg}")


def _num(where: str, key: str, v: Any, minimum: float | None = 0.0) -> float:
    ok = not isinstance(v, bool) and isinstance(v, int | float) and np.isfinite(v)
    if not ok or (minimum is not None and not v > minimum):
        want = "a positive number" if minimum == 0.0 else "a finite number"
        raise _fail(where, key, f"expected {want}, got {v!r}")
    return float(v)


def _vec(where: str, key: str, v: Any, positive: bool) -> Vec3:
    if not isinstance(v, list) or len(v) != 3:
        raise _fail(where, key, f"expected 3 numbers, got {v!r}")
    x = [_num(where, key, e, 0.0 if positive else None) for e in v]
    return (x[0], x[1], x[2])


def _value(where: str, key: str, v: Any) -> Any:
    if key == "robot":
        if v not in ROBOTS:
            raise _fail(where, key, f"unknown robot {v!r}; shipped: {', '.join(ROBOTS)}")
        return v
    if key == "base_xyz_m":
        return None if v == "auto" else _vec(where, key, v, positive=False)
    if key == "admittance_update":
        if v not in UPDATES:
            raise _fail(where, key, f"expected one of {', '.join(UPDATES)}, got {v!r}")
        return v
    if key == "tissue_size_m":
        return _vec(where, key, v, positive=True)
    if key == "material":
        if v not in MATERIALS:
            raise _fail(where, key, f"expected one of {', '.join(MATERIALS)}, got {v!r}")
        return v
    if key in ("edge_degree", "spine_degree"):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 9:
            raise _fail(where, key, f"expected an integer degree 1..9, got {v!r}")
        return v
    if key in ("edge_profile_m", "spine_profile_m", "tissue_contour_m"):
        if not isinstance(v, list) or not all(isinstance(q, list) and len(q) == 2 for q in v):
            raise _fail(where, key, f"expected a list of [a, b] points in m, got {v!r}")
        return tuple((_num(where, key, q[0], None), _num(where, key, q[1], None)) for q in v)
    if key == "knife_edge_m":
        if not isinstance(v, list) or len(v) != 2:
            raise _fail(where, key, f"expected two points [[x, y, z], [x, y, z]], got {v!r}")
        a, b = (_vec(where, key, p, positive=False) for p in v)
        if np.linalg.norm(np.subtract(a, b)) < 1e-3:
            raise _fail(where, key, "the edge's end points are less than 1 mm apart")
        return (a, b)
    return _num(where, key, v, 0.0)


def _check_geometry(params: SimParams, where: str) -> None:
    """Refuse an edge or spine that cannot be fitted, a contour that is not closed."""
    for key, deg, mono in (
        ("edge_profile_m", params.edge_degree, True),
        ("spine_profile_m", params.spine_degree, False),
    ):
        pts = getattr(params, key)
        if pts is not None:
            why = curve_problem(np.array(pts), deg, mono)
            if why:
                raise _fail(where, key, why)
    if params.tissue_contour_m is not None:
        why = contour_problem(np.array(params.tissue_contour_m))
        if why:
            raise _fail(where, "tissue_contour_m", why)


def parse_offsets(text: str) -> tuple[float, ...]:
    """``start:stop:step`` (stop included) or a single value, metres.

    Raises
    ------
    ConfigError
        On a malformed range, naming ``--plate-offset``.
    """
    bad = ConfigError(
        f"--plate-offset: expected start:stop:step in m (e.g. -0.03:0.03:0.01), got {text!r}"
    )
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        raise bad from None
    if len(parts) == 1:
        parts = [parts[0], parts[0], 1.0]
    if len(parts) != 3 or not all(np.isfinite(parts)) or parts[2] <= 0 or parts[1] < parts[0]:
        raise bad
    n = int(np.floor((parts[1] - parts[0]) / parts[2] + 1e-9)) + 1
    if n > 1000:
        raise ConfigError(f"--plate-offset: {n} offsets is too many (at most 1000)")
    return tuple(round(parts[0] + i * parts[2], 9) for i in range(n))


def sim_params(
    config: Config,
    robot: str | None = None,
    offsets: str | None = None,
    controller: str | None = None,
    experiments: str | None = None,
    trials: int | None = None,
) -> SimParams:
    """Validate ``config``'s ``[simulate]`` table, then apply the command-line options.

    Raises
    ------
    ConfigError
        On an unknown key or a wrong value, naming ``[simulate] key`` or the option.
    """
    raw: Mapping[str, Any] = config.stages.get("simulate", {})
    where = config.source or "config"
    values: dict[str, Any] = {}
    for key, v in raw.items():
        if key in ("pps", "vic"):
            continue
        if key not in _KEYS:
            raise _fail(where, key, unknown_key(key, (*_KEYS, "pps", "vic")))
        values[key] = _value(where, key, v)
    pps_raw = raw.get("pps", {})
    if not isinstance(pps_raw, Mapping):
        raise _fail(where, "pps", "expected a table [simulate.pps]")
    pps: dict[str, Any] = {}
    for key, v in pps_raw.items():
        if key not in _PPS_KEYS:
            raise _fail(where, f"pps.{key}", unknown_key(key, _PPS_KEYS))
        pps[key] = _num(where, f"pps.{key}", v, 0.0)
    if "material" in values and "mu" not in values:
        values["mu"] = MATERIALS[values["material"]]
    vic = vic_sim_params(raw.get("vic", {}), where)
    params = SimParams(**values, pps=PressPushSlice(**pps), vic=vic)
    check_params(params, "simulate", where, BOUNDS)
    _check_geometry(params, where)
    if robot is not None:
        if robot not in ROBOTS:
            raise ConfigError(f"--robot: unknown robot {robot!r}; shipped: {', '.join(ROBOTS)}")
        params = replace(params, robot=robot)
    if offsets is not None:
        params = replace(params, plate_offsets_m=parse_offsets(offsets))
    if controller is not None:
        params = replace(params, controllers=parse_controllers(controller))
    if experiments is not None:
        chosen = parse_experiments(experiments.split(","), "--experiments")
        params = replace(params, vic=replace(params.vic, experiments=chosen))
    if trials is not None:
        if trials < 1:
            raise ConfigError(f"--trials: expected at least 1 trial, got {trials}")
        params = replace(params, vic=replace(params.vic, trials=trials))
    return params
