"""The summary of a simulation artifact that ``cutpipe inspect SIM --json`` prints."""

from __future__ import annotations

from typing import Any

import numpy as np

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.fields import field, optional_field
from cutpipe.sim.names import AXES
from cutpipe.sim.vic_tables import fig12, table1, table2, table3

__all__ = ["RUN_KEYS", "RUN_KEYS_V2", "summarize", "vic_summary"]

#: Per-run figures of the summary (besides controller and offset_m).
RUN_KEYS = (
    "status",
    "success",
    "cut_length_pct",
    "cut_depth_pct",
    "peak_contact_force_n",
    "peak_plate_force_n",
    "joint_limit_hits",
    "pos_err_max_m",
    "pos_err_rms_m",
    "rot_err_max_rad",
    "chatter_per_s",
    "plate_chatter_per_s",
    "stability_index_max",
    "stop_reason",
)

#: Figures of schema version 2 (None in a version-1 simulation).
RUN_KEYS_V2 = (
    "separated",
    "peak_normal_force_n",
    "slice_force_err_pct",
    "knife_work_j",
    "fracture_energy_j",
    "friction_energy_j",
    "board_energy_j",
    "stored_energy_j",
    "energy_residual_pct",
)


def _growth(offsets: list[float], peaks: list[float]) -> float | None:
    """Least-squares slope of the peak force over the offsets >= 0, N/m."""
    pts = [(o, p) for o, p in zip(offsets, peaks, strict=True) if o >= 0.0]
    if len(pts) < 2:
        return None
    o, p = np.array(pts).T
    return float(np.polyfit(o, p, 1)[0])


def block_cut_pct(art: Artifact) -> dict[tuple[str, float], float]:
    """Cut length of every run as a share of the block's length, %, from the kerf table.

    A bin is cut through where its depth reaches that of a through cut, the
    block's height less ``tissue_yield_m`` and ``through_tol_m`` (as in
    :mod:`cutpipe.sim.metrics`); the share is over every bin of the block.
    Empty for an artifact without a kerf table or its parameters.
    """
    p = optional_field(art.manifest, "params.simulate", dict, art.path, {})
    if not art.has_table("kerf") or not {"tissue_size_m", "tissue_yield_m"} <= set(p):
        return {}
    through = (
        float(p["tissue_size_m"][2])
        - float(p["tissue_yield_m"])
        - float(p.get("through_tol_m", 0.0))
    )
    k = art.table("kerf").to_pydict()
    ctrl, off = np.asarray(k["controller"]), np.asarray(k["offset_m"], dtype=np.float64)
    depth = np.asarray(k["depth_m"], dtype=np.float64)
    out = {}
    for c, o in sorted(set(zip(ctrl.tolist(), off.tolist(), strict=True))):
        sel = (ctrl == c) & (off == o)
        out[(str(c), float(o))] = float(100.0 * np.mean(depth[sel] >= through - 1e-12))
    return out


def vic_summary(art: Artifact) -> dict[str, Any] | None:
    """The torque-level runs and the paper's tables (:mod:`cutpipe.sim.vic_tables`); None
    for a simulation without them (any version-1 or -2 one).

    Returns
    -------
    dict
        The report's ``vic`` (rate, time limit, trials, experiments, seconds
        each took), ``runs`` (the ``--controller`` runs, rows of ``vic_runs``),
        ``table1``, ``table2``, ``table3``, ``fig12`` (lists of rows), and
        ``passive`` and ``tank_min_j`` over every trial.
    """
    if not art.has_table("vic_runs"):
        return None
    rows = art.table("vic_runs").to_pylist()
    rep = optional_field(art.manifest, "report.vic", dict, art.path, {})
    timing = art.manifest.get("timing")
    wall = timing.get("vic_wall_s") if isinstance(timing, dict) else None
    return {
        **rep,
        "wall_s": wall if isinstance(wall, dict) else {},
        "runs": [r for r in rows if r["experiment"] == "run"],
        "table1": table1(rows),
        "table2": table2(rows),
        "table3": table3(rows),
        "fig12": fig12(rows),
        "passive": all(r["passive"] for r in rows),
        "tank_min_j": min((r["tank_min_j"] for r in rows), default=None),
    }


def summarize(art: Artifact) -> dict[str, Any]:
    """Scene and per-run figures of a simulation (N, N·m, m, rad, %).

    Returns
    -------
    dict
        ``robot``, ``rate_hz``, ``plate_z0_m``, ``admittance_update``,
        ``plate_stiffness_max_n_m`` (the bound of that update at the tip) and
        ``plate_stiffness_max_explicit_n_m`` (the explicit update's, eq. 1),
        ``controllers``, ``plate_offsets_m``; ``runs`` (one dict per controller
        and offset: :data:`RUN_KEYS`); ``table2`` (controller → axis →
        ``max``/``min``/``mean`` lists over the offsets: the paper's Table 2);
        ``peak_force_n`` (controller → list over the offsets) and
        ``peak_force_growth_n_per_m`` (its slope over the offsets >= 0);
        ``warnings``; ``vic`` (:func:`vic_summary`, None without torque-level runs).
    """
    if art.kind != "simulation":
        raise ArtifactError(f"{art.path}: expected a simulation artifact, got {art.kind}")
    rep = art.report
    if not isinstance(rep, dict) or not isinstance(rep.get("runs"), list):
        raise ArtifactError(
            f"{art.path / 'manifest.json'}: its report has no runs "
            "(a simulation of another program?); rerun cutpipe simulate for them"
        )
    runs = rep["runs"]
    block = block_cut_pct(art)
    ctrls = list(dict.fromkeys(r["controller"] for r in runs))
    offsets = sorted({float(r["offset_m"]) for r in runs})
    by = {(r["controller"], float(r["offset_m"])): r for r in runs}
    table2: dict[str, Any] = {}
    peaks: dict[str, list[float]] = {}
    growth: dict[str, float | None] = {}
    for c in ctrls:
        rows = [by[(c, o)] for o in offsets if (c, o) in by]
        table2[c] = {
            a: {s: [r[f"{a}_{s}"] for r in rows] for s in ("max", "min", "mean")} for a in AXES
        }
        peaks[c] = [r["peak_contact_force_n"] for r in rows]
        growth[c] = _growth([r["offset_m"] for r in rows], peaks[c])
    return {
        "robot": field(art.manifest, "report.robot", str, art.path),
        "rate_hz": field(art.manifest, "report.rate_hz", float, art.path),
        "plate_z0_m": field(art.manifest, "report.plate_z0_m", float, art.path),
        "plate_stiffness_max_n_m": field(
            art.manifest, "report.plate_stiffness_max_n_m", float, art.path
        ),
        "admittance_update": optional_field(
            art.manifest, "report.admittance_update", str, art.path, "explicit"
        ),
        "plate_stiffness_max_explicit_n_m": rep.get(
            "plate_stiffness_max_explicit_n_m", rep["plate_stiffness_max_n_m"]
        ),
        "controllers": ctrls,
        "plate_offsets_m": offsets,
        "runs": [
            {"controller": r["controller"], "offset_m": r["offset_m"]}
            | {k: r[k] for k in RUN_KEYS}
            | {"cut_length_block_pct": block.get((r["controller"], float(r["offset_m"])))}
            | {k: r.get(k) for k in RUN_KEYS_V2}
            for r in runs
        ],
        "table2": table2,
        "peak_force_n": peaks,
        "peak_force_growth_n_per_m": growth,
        "warnings": optional_field(art.manifest, "report.warnings", list, art.path, []),
        "vic": vic_summary(art),
    }
