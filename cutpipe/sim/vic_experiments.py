"""The paper's experiments with the variable-impedance controllers (Tables I–III, Fig. 12).

Shared by ``cutpipe simulate --experiments`` (:mod:`cutpipe.sim.vic_run`) and
``bench/bench_vic.py``. Three steps, each usable alone:

1. :func:`plan` lists the trials (:class:`Planned`): Table I, the five
   controllers × two hardnesses × ``trials`` randomised trials (toughness
   G ± 10 %, surface ± 1 mm); Table III, the surface 25 mm above, at and 25 mm
   below the expected height with (``ffbvi+dsmod+va``) and without VA
   (``ffbvi+dsmod``); Fig. 12, a 25 N push up for 0.3 s mid-approach and
   mid-cut. Table II is Table I's trials of ``ffbvi`` and the full method
   (the paper's Exp. 3 and 5);
2. :func:`run_plan` runs them with any ``run(trial, trace_every) → TorqueRun``;
3. :func:`trial_row` turns a run into one row of the ``vic_runs`` table;
   :mod:`cutpipe.sim.vic_tables` makes the paper's tables from such rows.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cutpipe.sim.torque_loop import MODES, Push, TorqueRun
from cutpipe.sim.vic_controller import VIC_CONTROLLERS
from cutpipe.sim.vic_params import VicSimParams
from cutpipe.sim.vic_setup import Trial
from cutpipe.sim.vic_tables import TABLE3_CONTROLLERS, TABLE3_OFFSETS_M

__all__ = ["FIG12_MID_CUT", "FIG12_PUSHES", "Planned", "plan", "run_plan", "trial_row"]

#: Fig. 12: a push of 25 N up for 0.3 s, at the first step in the given mode from the given
#: time of the run (s) and once the given share of the skill's own cut phase
#: (``VicSim.cut_s``, its demos' mean cut) has passed in that mode: in the approach from
#: 0.5 s, in the cut as it begins (from 0.3 s) and mid-cut, FIG12_MID_CUT of the skill's cut
#: after the cut began.
FIG12_MID_CUT = 0.3
FIG12_PUSHES = (("approach", 0.5, 0.0), ("cut", 0.3, 0.0), ("cut", 0.0, FIG12_MID_CUT))
PUSH_N, PUSH_S = 25.0, 0.3


@dataclass(frozen=True)
class Planned:
    """One trial of an experiment: which cell it belongs to and what it runs.

    ``experiment`` is ``run`` (a ``--controller`` run), ``table1``, ``table3``
    or ``fig12``; ``hardness_n_m`` and ``offset_m`` are the cell's nominal
    values (the trial's own are in ``trial``); ``index`` counts from 1.
    """

    experiment: str
    hardness_n_m: float
    offset_m: float
    index: int
    trial: Trial


def _randomised(
    exp: str, ctrl: str, g: float, off: float, n: int, rng: np.random.Generator
) -> list[Planned]:
    out = []
    for i in range(n):
        g_i, off_i = g * rng.uniform(0.9, 1.1), off + rng.uniform(-1e-3, 1e-3)
        out.append(Planned(exp, g, off, i + 1, Trial(ctrl, g_i, off_i)))
    return out


def plan(p: VicSimParams) -> list[Planned]:
    """The trials of the chosen experiments, in order (reproducible from ``p.seed``)."""
    out: list[Planned] = []
    if "vic-table1" in p.experiments:
        rng = np.random.default_rng(p.seed)
        for ctrl in VIC_CONTROLLERS:
            for g in p.hardness_n_m:
                out += _randomised("table1", ctrl, g, 0.0, p.trials, rng)
    if "vic-table3" in p.experiments:
        rng = np.random.default_rng(p.seed + 1)
        g = p.hardness_n_m[0]
        for ctrl in TABLE3_CONTROLLERS:
            for off in TABLE3_OFFSETS_M:
                out += _randomised("table3", ctrl, g, off, p.trials, rng)
    if "vic-fig12" in p.experiments:
        up = np.array([0.0, 0.0, PUSH_N])
        for i, (mode, t, share) in enumerate(FIG12_PUSHES):
            push = Push(mode, t, PUSH_S, up)
            trial = Trial("ffbvi+dsmod+va", p.hardness_n_m[0], push=push, push_cut_fraction=share)
            out.append(Planned("fig12", p.hardness_n_m[0], 0.0, i + 1, trial))
    return out


RunFn = Callable[[Trial, int], TorqueRun]


def run_plan(
    trials: Sequence[Planned],
    run: RunFn,
    on_trial: Callable[[Planned, TorqueRun], None] | None = None,
    trace_every: int = 10,
) -> list[tuple[Planned, TorqueRun]]:
    """Run every trial, tracing every ``trace_every``-th step; a Fig. 12 trial keeps every step."""
    out = []
    for pl in trials:
        r = run(pl.trial, 1 if pl.experiment == "fig12" else trace_every)
        out.append((pl, r))
        if on_trial is not None:
            on_trial(pl, r)
    return out


def _push_start(pl: Planned, r: TorqueRun) -> float | None:
    """When the push began, s (as the loop decides it: the first step in its mode from ``t_s``
    and ``in_mode_s`` after the knife first entered that mode; ``run_trial`` records it)."""
    push = pl.trial.push
    if push is None:
        return None
    in_mode = r.mode == MODES.index(push.mode)
    if not in_mode.any():
        return None
    entered = float(r.t[np.argmax(in_mode)])
    after = float(r.figures.get("push_in_mode_s", push.in_mode_s))
    hit = np.flatnonzero((r.t >= push.t_s) & in_mode & (r.t - entered >= after - 1e-12))
    return float(r.t[hit[0]]) if hit.size else None


def _return_end(r: TorqueRun) -> float | None:
    """When the first return to a point of disturbance ended (return → cut), s; None if none."""
    ret, cut = MODES.index("return"), MODES.index("cut")
    k = np.flatnonzero((r.mode[:-1] == ret) & (r.mode[1:] == cut))
    return float(r.t[k[0] + 1]) if k.size else None


def trial_row(pl: Planned, r: TorqueRun) -> dict[str, Any]:
    """One row of the ``vic_runs`` table (N, J, m, mm, %, s; None where there is nothing to say:
    no push, no disturbance, no return)."""
    f = r.figures
    tr = pl.trial
    errs = f["return_error_mm"]
    dist = f.get("disturbance_points_m") or [[None] * 3]
    return {
        "experiment": pl.experiment,
        "controller": tr.controller,
        "hardness_n_m": pl.hardness_n_m,
        "offset_m": pl.offset_m,
        "trial": pl.index,
        "toughness_n_m": tr.toughness_n_m,
        "surface_offset_m": tr.surface_offset_m,
        "push_mode": tr.push.mode if tr.push else "",
        "push_start_s": _push_start(pl, r),
        "push_duration_s": tr.push.duration_s if tr.push else 0.0,
        "push_force_n": float(np.linalg.norm(tr.push.force_world)) if tr.push else 0.0,
        "success": bool(f["success"]),
        "stop_reason": str(f["stop_reason"]),
        "cut_length_pct": float(f["cut_length_pct"]),
        "cut_depth_pct": float(f["cut_depth_pct"]),
        "peak_approach_force_n": float(f["peak_approach_force_n"]),
        "cut_force_peak_n": float(f["cut_force_peak_n"]),
        "cut_force_mean_n": float(f["cut_force_mean_n"]),
        "cut_force_std_n": float(f["cut_force_std_n"]),
        "tank_min_j": float(f["tank_min_j"]),
        "tank_max_j": float(f["tank_max_j"]),
        "tank_s0_j": float(f["tank_s0_j"]),
        "tank_limit_j": float(f["tank_limit_j"]),
        "energy_injected_max_j": float(f["energy_injected_max_j"]),
        "passive": bool(f["passive"]),
        "disturbances": int(f["disturbances"]),
        "return_error_max_mm": float(max(errs)) if errs else None,
        "return_end_s": _return_end(r),
        **{f"disturbance_{a}_m": dist[0][i] for i, a in enumerate("xyz")},
        "sim_time_s": float(f["sim_time_s"]),
        "steps": int(f["steps"]),
    }
