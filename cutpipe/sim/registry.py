"""The controllers of ``cutpipe simulate --controller``: a name → runner registry.

A runner takes a :class:`RunContext` (the robot placed for the skill, its
reference, the start angles, a fresh contact model, the skill's admittance,
the parameters) and returns a :class:`cutpipe.sim.trace.RunTrace`. Runners are
named by ``"module:function"`` and imported when first run, so that the
command line lists and validates controllers without importing pinocchio.
A new controller is one :func:`register` line (or an entry of :data:`RUNNERS`)
next to its module.

The five variable-impedance controllers of Wu & Billard (:data:`TORQUE_LEVEL`)
run on the torque-level loop instead: their runner takes a
:class:`cutpipe.sim.vic_run.VicContext` and returns a
:class:`cutpipe.sim.torque_loop.TorqueRun`, and the stage writes them into the
``vic_runs`` and ``vic_traces`` tables.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.errors import ConfigError

if TYPE_CHECKING:
    from cutpipe.sim.contact import ContactModel
    from cutpipe.sim.controller import Admittance
    from cutpipe.sim.params import SimParams
    from cutpipe.sim.robot import Robot
    from cutpipe.sim.setup import Reference
    from cutpipe.sim.trace import RunTrace

__all__ = [
    "RUNNERS",
    "TORQUE_LEVEL",
    "RunContext",
    "names",
    "parse_controllers",
    "register",
    "runner",
]

#: name → "module:function" of its runner.
RUNNERS: dict[str, str] = {
    "ivac": "cutpipe.sim.controller:run_ivac",
    "position": "cutpipe.sim.controller:run_position",
    "press-push-slice": "cutpipe.sim.pps:run_pps",
}

#: The paper's five experiments (Table I, :data:`cutpipe.sim.vic_controller.VIC_CONTROLLERS`),
#: one torque-level runner for all.
TORQUE_LEVEL = ("fixed-impedance", "position-vi", "ffbvi", "ffbvi+dsmod", "ffbvi+dsmod+va")
RUNNERS.update({name: "cutpipe.sim.vic_run:run_vic" for name in TORQUE_LEVEL})


@dataclass(frozen=True, eq=False)
class RunContext:
    """What a runner gets: one controller at one plate offset."""

    robot: Robot
    ref: Reference
    q0: NDArray[np.float64]
    contact: ContactModel
    adm: Admittance
    params: SimParams
    label: str


def register(name: str, target: str) -> None:
    """Add (or replace) the controller ``name``, run by ``target`` = "module:function"."""
    RUNNERS[name] = target


def names() -> tuple[str, ...]:
    """The registered controllers."""
    return tuple(RUNNERS)


def runner(name: str) -> Callable[[RunContext], RunTrace]:
    """The runner of ``name`` (imported now); a :data:`TORQUE_LEVEL` one takes a ``VicContext``."""
    module, func = RUNNERS[name].split(":")
    out: Any = getattr(importlib.import_module(module), func)
    return out  # type: ignore[no-any-return]


def parse_controllers(text: str) -> tuple[str, ...]:
    """``--controller``: a registered name, a comma-separated list, ``both`` or ``all``.

    Raises
    ------
    ConfigError
        On an unknown name, listing the registered ones.
    """
    known = names()
    if text == "both":
        return ("ivac", "position")
    if text == "all":
        return known
    chosen = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in chosen if c not in known]
    if bad or not chosen:
        raise ConfigError(
            f"--controller: unknown controller {', '.join(bad) or repr(text)}; expected one of "
            f"{', '.join(known)}, a comma-separated list, both (ivac,position) or all"
        )
    return chosen
