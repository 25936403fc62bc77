"""``cutpipe simulate``: a skill on a simulated arm (pinocchio) cutting a simulated tissue.

docs/method.md §6: the DMP at 50 Hz, inverse velocity with the inertia-weighted
pseudo-inverse and drift compensation, joint admittance (IVAC) or position
control, against a block on a rigid plate whose height is offset per run.
"""

from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import SimParams, parse_offsets, sim_params
from cutpipe.sim.run import run_simulate
from cutpipe.sim.stage import simulate
from cutpipe.sim.summary import summarize

__all__ = [
    "SimParams",
    "SimulationError",
    "parse_offsets",
    "run_simulate",
    "sim_params",
    "simulate",
    "summarize",
]
