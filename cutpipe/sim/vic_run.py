"""The torque-level runs of ``cutpipe simulate``: the five variable-impedance controllers and
the paper's experiments (:mod:`cutpipe.sim.vic_experiments`), as two tables of the artifact.

``--controller fixed-impedance`` (or any of the five) runs one trial per plate
offset, the tissue's surface moved with the plate, at ``[simulate]
toughness_n_m``; ``--experiments`` adds the trials of Tables I–III and Fig. 12.
Every run becomes a row of ``vic_runs`` (the cut, the forces, the passivity
figures) and its trace rows of ``vic_traces``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.artifacts import Artifact
from cutpipe.core.kinds import KINDS
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import SimParams
from cutpipe.sim.registry import TORQUE_LEVEL, runner
from cutpipe.sim.torque_loop import LoopParams, TorqueRun
from cutpipe.sim.vic_experiments import Planned, plan, run_plan, trial_row
from cutpipe.sim.vic_setup import Trial, VicSim, run_trial, vic_sim

__all__ = ["TRACE_HZ", "VicContext", "refuse_without_vic", "run_vic", "simulate_vic", "vic_plan"]

#: The rate the trials are traced at (a Fig. 12 trial: every step), Hz.
TRACE_HZ = 50.0


@dataclass(frozen=True, eq=False)
class VicContext:
    """What a torque-level runner gets: the shared set-up, one trial, the loop's parameters."""

    sim: VicSim
    trial: Trial
    loop: LoopParams


def run_vic(ctx: VicContext) -> TorqueRun:
    """The runner of the five controllers of :data:`cutpipe.sim.registry.TORQUE_LEVEL`."""
    return run_trial(ctx.sim, ctx.trial, ctx.loop)


def vic_plan(params: SimParams) -> list[Planned]:
    """The ``--controller`` runs (one per plate offset) and then the experiments' trials."""
    g = params.toughness_n_m
    runs = [
        Planned("run", g, off, 1, Trial(c, g, off))
        for c in params.controllers
        if c in TORQUE_LEVEL
        for off in params.plate_offsets_m
    ]
    return runs + plan(params.vic)


def refuse_without_vic(skill: Artifact, params: SimParams) -> None:
    """Refuse torque-level controllers or experiments on a skill without ``vic.npz``."""
    if not vic_plan(params):
        return
    if (skill.path / "vic.npz").is_file():
        return
    asked = [c for c in params.controllers if c in TORQUE_LEVEL]
    what = f"--controller {','.join(asked)}" if asked else "--experiments"
    raise SimulationError(
        f"{skill.path}: {what} needs a variable-impedance skill (vic.npz), this one has none: "
        "refit it with [vic] enabled = true from demos with contact"
    )


def _trace(pl: Planned, r: TorqueRun) -> dict[str, Any]:
    n = len(r.t)
    cols: dict[str, Any] = {
        "experiment": [pl.experiment] * n,
        "controller": [pl.trial.controller] * n,
        "hardness_n_m": np.full(n, pl.hardness_n_m),
        "offset_m": np.full(n, pl.offset_m),
        "trial": np.full(n, pl.index, dtype=np.int32),
        "t": r.t,
    }
    x = r.x.reshape(n, 3)
    f = r.force_world.reshape(n, 3)
    cols.update({a: x[:, i] for i, a in enumerate("xyz")})
    cols.update({f"f{a}": f[:, i] for i, a in enumerate("xyz")})
    cols.update(tank_j=r.tank_j, lambda1_n_s_m=r.lambda1, mode=r.mode)
    return cols


def simulate_vic(
    skill: Artifact,
    params: SimParams,
    on_trial: Callable[[Planned], None] | None = None,
) -> tuple[dict[str, pa.Table], dict[str, Any]]:
    """Run the torque-level trials; ({} , {}) when none is asked for.

    Returns
    -------
    tables : ``vic_runs`` (one row per trial, :func:`cutpipe.sim.vic_experiments.trial_row`)
        and ``vic_traces``
    report : ``vic``: the loop's rate and time limit, trials per cell, the
        experiments, the seconds each took, and whether every run was passive

    Raises
    ------
    SimulationError
        The skill has no ``vic.npz``; the tissue is too shallow.
    """
    trials = vic_plan(params)
    if not trials:
        return {}, {}
    refuse_without_vic(skill, params)
    sim = vic_sim(skill, params)
    p = params.vic
    wall: dict[str, float] = {}
    wall_s: list[float] = []

    def run(trial: Trial, every: int) -> TorqueRun:
        loop = LoopParams(
            rate_hz=p.rate_hz, control_hz=p.control_hz, t_max_s=p.t_max_s, trace_every=every
        )
        t0 = time.perf_counter()
        out: Any = runner(trial.controller)(VicContext(sim, trial, loop))  # type: ignore[arg-type]
        wall_s.append(time.perf_counter() - t0)
        return out  # type: ignore[no-any-return]

    every = max(1, round(p.rate_hz / TRACE_HZ))
    results = run_plan(
        trials, run, (lambda pl, _r: on_trial(pl)) if on_trial else None, trace_every=every
    )
    for (pl, _r), w in zip(results, wall_s, strict=True):
        wall[pl.experiment] = wall.get(pl.experiment, 0.0) + w
    spec = KINDS["simulation"]
    rows = [trial_row(pl, r) for pl, r in results]
    runs = pa.Table.from_pylist(rows, schema=spec.table("vic_runs").arrow_schema())
    parts = [_trace(pl, r) for pl, r in results]
    traces = pa.table(
        {k: np.concatenate([np.asarray(q[k]) for q in parts]) for k in parts[0]},
        schema=spec.table("vic_traces").arrow_schema(),
    )
    report = {
        "vic": {
            "rate_hz": p.rate_hz,
            "control_hz": p.control_hz,
            "t_max_s": p.t_max_s,
            "trials": p.trials,
            "hardness_n_m": list(p.hardness_n_m),
            "experiments": list(p.experiments),
            "passive": all(r["passive"] for r in rows),
            "tank_min_j": min(r["tank_min_j"] for r in rows),
        }
    }
    report["timing"] = {"vic_wall_s": wall}  # the stage moves it out of the hashed report
    return {"vic_runs": runs, "vic_traces": traces}, report
