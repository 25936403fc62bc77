"""``[simulate.vic]``: the torque-level runs of the variable-impedance controllers.

::

    [simulate.vic]
    experiments = ["vic-table1", "vic-table3", "vic-fig12"]   # or [] (the default), or ["vic"]
    trials = 6                  # randomised trials per cell of Tables I and III
    rate_hz = 200.0             # the torque loop's rate (the arm, the contact, the tank)
    control_hz = 200.0          # the controller (DS, GMRs, GPR); below rate_hz, held between
    t_max_s = 25.0              # a run that is not done by then fails
    hardness_n_m = [100.0, 200.0]   # Table I's two tissues (toughness G, N/m)
    seed = 0

The experiments are the paper's (docs/variable-impedance.md §7) and opt-in:
they run 5 × 2 × ``trials`` + 2 × 3 × ``trials`` + 3 torque-level trials.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cutpipe.core.config import unknown_key
from cutpipe.core.errors import ConfigError

__all__ = ["EXPERIMENTS", "VicSimParams", "parse_experiments", "vic_sim_params"]

#: The paper's experiments, in the order they run. Table II is made of Table I's trials.
EXPERIMENTS = ("vic-table1", "vic-table2", "vic-table3", "vic-fig12")


@dataclass(frozen=True)
class VicSimParams:
    """Parameters of the torque-level runs (``[simulate.vic]``).

    Attributes
    ----------
    experiments : tuple of str
        Of :data:`EXPERIMENTS`; empty: none (the default: they take minutes).
    trials : int
        Randomised trials per controller and hardness (Table I) and per
        surface height (Table III); the paper ran 6.
    rate_hz : float, Hz
        The torque loop's rate (:class:`cutpipe.sim.torque_loop.LoopParams`; its
        stability bound is derived in docs/torque-loop.md).
    control_hz : float, Hz
        The controller's slow part (the DS, the GMRs, the GPR), at most ``rate_hz``.
    t_max_s : float, s
        A run not done by then stops and fails.
    hardness_n_m : (float, float), N/m
        The two tissues of Table I, as the toughness G; Tables III and Fig. 12
        use the first.
    seed : int
        Of the trials' randomisation (G ± 10 %, surface ± 1 mm).
    """

    experiments: tuple[str, ...] = ()
    trials: int = 6
    rate_hz: float = 200.0
    control_hz: float = 200.0
    t_max_s: float = 25.0
    hardness_n_m: tuple[float, float] = (100.0, 200.0)
    seed: int = 0


_KEYS = tuple(f.name for f in fields(VicSimParams))


def _fail(where: str, key: str, msg: str) -> ConfigError:
    return ConfigError(f"{where}: [simulate.vic] {key}: {msg}")


def parse_experiments(names: list[str] | tuple[str, ...], what: str) -> tuple[str, ...]:
    """Expand ``vic`` (every experiment), drop ``none``, check the names; ``what`` names the key.

    ``vic-table2`` needs Table I's trials: asking for it runs them.

    Raises
    ------
    ConfigError
        On an unknown name, listing the known ones.
    """
    out: list[str] = []
    for n in names:
        n = n.strip()
        if n in ("", "none"):
            continue
        chosen = EXPERIMENTS if n == "vic" else (n,)
        for c in chosen:
            if c not in EXPERIMENTS:
                raise ConfigError(
                    f"{what}: unknown experiment {c!r}; expected vic (all), none or "
                    f"{', '.join(EXPERIMENTS)}"
                )
            if c not in out:
                out.append(c)
    if "vic-table2" in out and "vic-table1" not in out:
        out.insert(0, "vic-table1")
    return tuple(e for e in EXPERIMENTS if e in out)


def _number(where: str, key: str, v: Any, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
        raise _fail(where, key, f"expected a number, got {v!r}")
    if not lo <= v <= hi:
        raise _fail(where, key, f"expected {lo:g}..{hi:g}, got {v!r}")
    return float(v)


def vic_sim_params(raw: Any, where: str) -> VicSimParams:
    """Validate the ``[simulate.vic]`` table.

    Raises
    ------
    ConfigError
        On an unknown key or a wrong value, naming ``[simulate.vic] key``.
    """
    if not isinstance(raw, Mapping):
        raise _fail(where, "", "expected a table [simulate.vic]")
    out: dict[str, Any] = {}
    for key, v in raw.items():
        if key not in _KEYS:
            raise _fail(where, key, unknown_key(key, _KEYS))
        if key == "experiments":
            if not isinstance(v, list) or not all(isinstance(e, str) for e in v):
                raise _fail(where, key, f"expected a list of names, got {v!r}")
            out[key] = parse_experiments(v, f"{where}: [simulate.vic] experiments")
        elif key in ("trials", "seed"):
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 10_000:
                raise _fail(where, key, f"expected an integer 0..10000, got {v!r}")
            if key == "trials" and v < 1:
                raise _fail(where, key, f"expected at least 1 trial, got {v!r}")
            out[key] = v
        elif key == "hardness_n_m":
            if not isinstance(v, list) or len(v) != 2:
                raise _fail(where, key, f"expected two toughnesses [G1, G2] in N/m, got {v!r}")
            a, b = (_number(where, key, g, 1e-3, 1e6) for g in v)
            out[key] = (a, b)
        elif key == "rate_hz":
            out[key] = _number(where, key, v, 100.0, 20_000.0)
        elif key == "control_hz":
            out[key] = _number(where, key, v, 1.0, 20_000.0)
        else:
            out[key] = _number(where, key, v, 0.01, 3600.0)
    res = VicSimParams(**out)
    if res.control_hz > res.rate_hz:
        raise _fail(
            where, "control_hz", f"{res.control_hz:g} Hz is above rate_hz {res.rate_hz:g} Hz"
        )
    return res
