"""The ``simulate`` stage: a ``skill`` artifact in, a ``simulation`` artifact out.

Pure apart from reading its input artifact. One run per controller and plate
offset, each from the same start (IK of the skill's start pose) on a fresh block.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pyarrow as pa

from cutpipe.core.artifacts import Artifact, ArtifactData
from cutpipe.core.kinds import KINDS
from cutpipe.sim.contact import ContactModel
from cutpipe.sim.controller import Admittance
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.metrics import AXES, run_figures
from cutpipe.sim.params import RATE_HZ, SimParams
from cutpipe.sim.registry import TORQUE_LEVEL, RunContext, names, runner
from cutpipe.sim.setup import (
    Reference,
    blade_of,
    nominal_box,
    place_robot,
    reference_from_skill,
)
from cutpipe.sim.stability import board_bound
from cutpipe.sim.tissue import TissueBox
from cutpipe.sim.trace import RunTrace

__all__ = ["n_runs", "simulate"]


def n_runs(params: SimParams) -> int:
    """How many runs and trials :func:`simulate` makes (its progress total)."""
    from cutpipe.sim.vic_run import vic_plan

    dmp = [c for c in params.controllers if c not in TORQUE_LEVEL]
    return len(dmp) * len(params.plate_offsets_m) + len(vic_plan(params))


def _contact(params: SimParams, box0: TissueBox, offset: float) -> ContactModel:
    return ContactModel(
        np.array(params.knife_edge_m),
        box0.moved(offset),
        params.toughness_n_m,
        params.mu,
        params.plate_stiffness_n_m,
        params.plate_damping_n_s_m,
        params.plate_mu,
        params.kerf_bin_m,
        params.tissue_yield_m,
        params.plate_shear_stiffness_n_m,
        blade_of(params),
    )


def _expected_cut(ref: Reference, params: SimParams, box0: TissueBox) -> np.ndarray:
    """Kerf bins the reference itself cuts through at offset 0, with half the tolerance.

    The run is judged with the whole ``through_tol_m``: half of it is left to
    the tracking error, so that a bin at the border of the expected cut does
    not fail a run on a few micrometres.
    """
    cm = _contact(params, box0, 0.0)
    for k in range(len(ref.t)):
        cm.step(ref.R_world_flange[k], ref.p_world[k], ref.dt)
    return cm.through_cut(0.5 * params.through_tol_m)


def _plate_limits(ref: Reference, params: SimParams, adm: Admittance) -> tuple[float, float]:
    """Board stiffness bound of the chosen update and the explicit update's, N/m.

    At the reference's deepest pose (where it meets the plate at offset 0), the
    board's spring at the edge's tip alone (:func:`cutpipe.sim.stability.board_bound`).
    """
    edges = np.einsum("nij,kj->nki", ref.R_world_flange, blade_of(params).points)
    edges = edges + ref.p_world[:, None]
    k, i = np.unravel_index(int(np.argmin(edges[..., 2])), edges.shape[:2])
    X, tip = ref.pose(int(k)), edges[k, i]
    dt = 1.0 / RATE_HZ
    c = params.plate_damping_n_s_m
    explicit = board_bound(adm.K, adm.D, X, tip, c, dt, implicit=False)
    chosen = board_bound(adm.K, adm.D, X, tip, c, dt, params.admittance_update == "implicit")
    return chosen, explicit


def _check_start(ref: Reference, params: SimParams, box0: TissueBox, where: str) -> None:
    edge = blade_of(params).points @ ref.R_world_flange[0].T + ref.p_world[0]
    z_edge = float(edge[:, 2].min())
    for off in params.plate_offsets_m:
        z_plate = box0.z_plate + off
        if z_plate >= z_edge:
            raise SimulationError(
                f"{where}: plate offset {off:+.3f} m puts the plate at z={z_plate:.3f} m, above "
                f"the knife's edge at the skill's start pose (z={z_edge:.3f} m)"
            )
        if box0.moved(off).z_top >= z_edge:
            raise SimulationError(
                f"{where}: plate offset {off:+.3f} m puts the tissue top at "
                f"z={box0.moved(off).z_top:.3f} m, above the knife's edge at the skill's start "
                f"pose (z={z_edge:.3f} m): the knife would start inside the tissue"
            )


def _columns(ctrl: str, off: float, tr: RunTrace) -> dict[str, Any]:
    n = len(tr.q_m)
    cols: dict[str, Any] = {
        "controller": [ctrl] * n,
        "offset_m": np.full(n, off),
        "k": np.arange(n, dtype=np.int32),
        "t": tr.t,
        "phase": tr.phase,
    }
    cols.update({a: tr.p_m[:, i] for i, a in enumerate("xyz")})
    cols.update({a: tr.quat_m[:, i] for i, a in enumerate(("qw", "qx", "qy", "qz"))})
    cols.update({f"{a}_d": tr.p_d[:, i] for i, a in enumerate("xyz")})
    cols.update(pos_err_m=tr.pos_err_m, rot_err_rad=tr.rot_err_rad)
    cols.update({a: tr.wrench[:, i] for i, a in enumerate(AXES)})
    cols.update({f"ff_{a}": tr.wrench_ff[:, i] for i, a in enumerate(AXES)})
    cols.update({f"contact_f{a}": tr.force_world[:, i] for i, a in enumerate("xyz")})
    parts = (("fracture", tr.f_fracture), ("friction", tr.f_friction), ("board", tr.f_board))
    for name, f in parts:
        cols.update({f"{name}_f{a}": f[:, i] for i, a in enumerate("xyz")})
    cols.update(plate_fn=tr.plate_fn, edge_in_tissue_m=tr.length_m, limit_hit=tr.limit_hit)
    cols.update(slice_ratio=tr.slice_ratio)
    cols.update({f"q{i + 1}": tr.q_m[:, i] for i in range(tr.q_m.shape[1])})
    return cols


def _concat(parts: list[dict[str, Any]], name: str) -> pa.Table:
    if not parts:  # only torque-level controllers ran
        return KINDS["simulation"].table(name).arrow_schema().empty_table()
    keys = parts[0].keys()
    return pa.table({k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys})


def simulate(
    skill: Artifact,
    params: SimParams,
    on_run: Callable[[str, float], None] | None = None,
) -> ArtifactData:
    """Execute a skill on the simulated arm for every controller and plate offset.

    Parameters
    ----------
    skill : Artifact
        Of kind ``skill``.
    params : SimParams
    on_run : callable, optional
        Called with (controller, offset) after each run and each torque-level
        trial (progress: :func:`n_runs` calls in all).

    Returns
    -------
    ArtifactData
        Kind ``simulation``: tables ``runs``, ``traces``, ``kerf``; the report
        holds the scene (robot, base, start angles, plate, block, edge), the
        stability bound of the plate and every run's figures. With a
        torque-level controller or an experiment (:mod:`cutpipe.sim.vic_run`)
        also ``vic_runs`` and ``vic_traces``, and the report's ``vic``.

    Raises
    ------
    SimulationError
        An unreachable workspace, a plate above the start, a diverging run, a
        torque-level controller asked of a skill without ``vic.npz``.
    """
    from cutpipe.sim.vic_run import refuse_without_vic, simulate_vic  # the torque loop

    where = str(skill.path)
    warnings: list[str] = []
    if not (skill.path / "vic.npz").is_file() and set(params.controllers) == set(names()):
        # ``--controller all`` on a DMP-only skill: every controller it can run
        params = replace(
            params, controllers=tuple(c for c in params.controllers if c not in TORQUE_LEVEL)
        )
        warnings.append(
            "the skill has no variable-impedance part (vic.npz): the torque-level "
            f"controllers ({', '.join(TORQUE_LEVEL)}) were not run"
        )
    refuse_without_vic(skill, params)
    ref = reference_from_skill(skill)
    box0 = nominal_box(ref, params)
    _check_start(ref, params, box0, where)
    robot, q0 = place_robot(ref, params, where)
    a = skill.arrays("skill")
    adm = Admittance.from_skill(a["admittance_M"], a["admittance_K"], a["admittance_Gamma"])
    expected = _expected_cut(ref, params, box0)
    k_max, k_explicit = _plate_limits(ref, params, adm)
    if "ivac" in params.controllers and params.plate_stiffness_n_m >= k_max:
        raise SimulationError(
            f"{where}: [simulate] plate_stiffness_n_m = {params.plate_stiffness_n_m:.6g} N/m is "
            f"above the {k_max:.6g} N/m the {params.admittance_update} admittance update holds "
            "against the board at the skill's deepest pose (docs/simulation.md, "
            f"{'eq. 2' if params.admittance_update == 'implicit' else 'eq. 1'}): lower it"
            + (
                ""
                if params.admittance_update == "implicit"
                else ' or set admittance_update = "implicit"'
            )
        )
    runs, traces, kerfs = [], [], []
    for ctrl in [c for c in params.controllers if c not in TORQUE_LEVEL]:
        run = runner(ctrl)
        for off in params.plate_offsets_m:
            cm = _contact(params, box0, off)
            label = f"{where}: {ctrl} controller, plate offset {off:+.3f} m"
            tr = run(RunContext(robot, ref, q0, cm, adm, params, label))
            want = cm.has if ctrl == "press-push-slice" else expected
            fig = run_figures(tr, cm, want, params.through_tol_m, ref.dt, params.pps.force_n)
            runs.append({"controller": ctrl, "offset_m": off, **fig})
            traces.append(_columns(ctrl, off, tr))
            kerfs.append(
                {
                    "controller": [ctrl] * cm.n_bins,
                    "offset_m": np.full(cm.n_bins, off),
                    "u_m": cm.u_centres,
                    "depth_m": cm.z_top - cm.z_cut,
                }
            )
            if on_run is not None:
                on_run(ctrl, off)
    tick = None if on_run is None else lambda pl: on_run(pl.trial.controller, pl.offset_m)
    vic_tables, vic_report = simulate_vic(skill, params, tick)
    timing = vic_report.pop("timing", {})
    runs_table = (
        pa.table({k: [r[k] for r in runs] for k in runs[0]})
        if runs
        else KINDS["simulation"].table("runs").arrow_schema().empty_table()
    )
    report: dict[str, Any] = {
        "robot": robot.name,
        "rate_hz": RATE_HZ,
        "n_steps": len(ref.t),
        "base_xyz_m": robot.T_world_base.translation.tolist(),
        "q0_rad": q0.tolist(),
        "plate_z0_m": box0.z_plate,
        "tissue": {
            "centre_xy_m": box0.centre_xy.tolist(),
            "u_axis": box0.u_axis.tolist(),
            "size_m": list(box0.size),
        },
        "knife_edge_m": [list(p) for p in params.knife_edge_m],
        "expected_cut_length_m": float(expected.sum()) * params.kerf_bin_m,
        "plate_stiffness_n_m": params.plate_stiffness_n_m,
        "admittance_update": params.admittance_update,
        "plate_stiffness_max_n_m": k_max,
        "plate_stiffness_max_explicit_n_m": k_explicit,
        "admittance": {"K": adm.K.tolist(), "D": adm.D.tolist()},
        "runs": runs,
        "warnings": warnings,
        **vic_report,
    }
    tables = {
        "runs": runs_table,
        "traces": _concat(traces, "traces"),
        "kerf": _concat(kerfs, "kerf"),
        **vic_tables,
    }
    return ArtifactData("simulation", tables, {}, report, timing)
