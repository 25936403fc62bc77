"""``cutpipe simulate``: a skill on a simulated arm (pinocchio) cutting a simulated tissue.

docs/method.md §6: the DMP at 50 Hz, inverse velocity with the inertia-weighted
pseudo-inverse and drift compensation, joint admittance (IVAC) or position
control, against a block on a rigid plate whose height is offset per run.
"""

from __future__ import annotations

from typing import Any

from cutpipe.core.lazy import lazy_attribute

#: Where each name lives; imported on first use (PEP 562), so that a light
#: module of the package does not load the whole stage.
_HOMES = {
    "SimulationError": "cutpipe.sim.errors",
    "SimParams": "cutpipe.sim.params",
    "parse_offsets": "cutpipe.sim.params",
    "sim_params": "cutpipe.sim.params",
    "run_simulate": "cutpipe.sim.run",
    "simulate": "cutpipe.sim.stage",
    "summarize": "cutpipe.sim.summary",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    return lazy_attribute(__name__, _HOMES, name)
