"""The paper's tables from rows of the ``vic_runs`` table (pure: no simulation imported).

Rows are dicts as :func:`cutpipe.sim.vic_experiments.trial_row` makes them (or
``Artifact.table("vic_runs").to_pylist()``). Table I aggregates each controller
and hardness, Table II lists Table I's trials of ``ffbvi`` and the full method,
Table III each controller and surface height, Fig. 12 each push.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "TABLE2_CONTROLLERS",
    "TABLE3_CONTROLLERS",
    "TABLE3_OFFSETS_M",
    "fig12",
    "table1",
    "table2",
    "table3",
]

#: Table II: the paper's Exp. 3 and Exp. 5 of Table I.
TABLE2_CONTROLLERS = ("ffbvi", "ffbvi+dsmod+va")
#: Table III: with and without VA.
TABLE3_CONTROLLERS = ("ffbvi+dsmod+va", "ffbvi+dsmod")
#: Table III's surfaces: at, 25 mm above and 25 mm below the expected height (m).
TABLE3_OFFSETS_M = (0.0, 0.025, -0.025)


def _rows(rows: Sequence[dict[str, Any]], exp: str) -> list[dict[str, Any]]:
    return [r for r in rows if r["experiment"] == exp]


def table1(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table I: per controller and hardness, mean depth and length %, peak force, success %.

    The peak contact force is the largest vertical force of phase 1, the approach and the
    penetration (the paper's "maximum force during penetration",
    :func:`cutpipe.sim.torque_loop.run_torque_loop`); ``passive`` and ``tank_min_j``
    cover every trial of the cell.
    """
    t1 = _rows(rows, "table1")
    out = []
    for ctrl in dict.fromkeys(r["controller"] for r in t1):
        for g in dict.fromkeys(r["hardness_n_m"] for r in t1 if r["controller"] == ctrl):
            cell = [r for r in t1 if r["controller"] == ctrl and r["hardness_n_m"] == g]
            out.append(
                {
                    "controller": ctrl,
                    "hardness_n_m": g,
                    "trials": len(cell),
                    "cut_depth_pct": float(np.mean([r["cut_depth_pct"] for r in cell])),
                    "cut_length_pct": float(np.mean([r["cut_length_pct"] for r in cell])),
                    "peak_contact_force_n": max(r["peak_approach_force_n"] for r in cell),
                    "success_pct": 100.0 * float(np.mean([r["success"] for r in cell])),
                    "passive": all(r["passive"] for r in cell),
                    "tank_min_j": min(r["tank_min_j"] for r in cell),
                }
            )
    return out


def table2(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table II: per trial of ``ffbvi`` and the full method, the normal force in the cut (N)."""
    keys: tuple[str, ...] = ("controller", "hardness_n_m", "trial", "cut_force_peak_n")
    keys += ("cut_force_mean_n",)
    keys += ("cut_force_std_n", "cut_length_pct", "cut_depth_pct", "success")
    t1 = [r for r in _rows(rows, "table1") if r["controller"] in TABLE2_CONTROLLERS]
    return [{k: r[k] for k in keys} for r in t1]


def table3(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table III: per controller and surface offset, each trial's peak penetration force or a fail.

    ``peak_n`` holds None for a failed trial; ``ratio`` is the largest successful
    peak over that at the expected height (None when either has none).
    """
    t3 = _rows(rows, "table3")
    out = []
    for ctrl in dict.fromkeys(r["controller"] for r in t3):
        at0: float | None = None
        for off in dict.fromkeys(r["offset_m"] for r in t3 if r["controller"] == ctrl):
            cell = [r for r in t3 if r["controller"] == ctrl and r["offset_m"] == off]
            peaks = [r["peak_approach_force_n"] if r["success"] else None for r in cell]
            ok = [p for p in peaks if p is not None]
            top = max(ok) if ok else None
            if off == 0.0:
                at0 = top
            out.append(
                {
                    "controller": ctrl,
                    "offset_m": off,
                    "peak_n": peaks,
                    "peak_max_n": top,
                    "success_pct": 100.0 * len(ok) / max(len(cell), 1),
                    "ratio": top / at0 if top is not None and at0 else None,
                }
            )
    return out


def fig12(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Fig. 12: per push, when it began, the return error (mm) and whether the cut completed."""
    keys: tuple[str, ...] = ("push_mode", "push_start_s", "push_duration_s", "push_force_n")
    keys += ("disturbances",)
    keys += ("return_error_max_mm", "return_end_s", "success", "stop_reason", "trial")
    return [{k: r[k] for k in keys} for r in _rows(rows, "fig12")]
