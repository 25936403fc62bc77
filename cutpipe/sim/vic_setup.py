"""Set up the variable-impedance experiments: the arm, the tissue, the expected cut, a trial."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.core.fields import entries
from cutpipe.sim.contact import ContactModel, TissueBox
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import SimParams
from cutpipe.sim.robot import Robot
from cutpipe.sim.setup import Reference, nominal_box, place_robot, reference_from_skill
from cutpipe.sim.torque_loop import LoopParams, Push, TorqueRun, run_torque_loop
from cutpipe.sim.vic_controller import VicController

__all__ = [
    "CUT_S_DEFAULT",
    "Trial",
    "VicSim",
    "cut_through",
    "run_trial",
    "short_cut_reason",
    "skill_cut_s",
    "vic_sim",
]

Array = NDArray[np.float64]

#: The cut phase of a skill whose report gives none, s.
CUT_S_DEFAULT = 3.0


@dataclass(frozen=True)
class Trial:
    """One run: controller, tissue toughness G (its hardness, N/m), surface offset (m), push.

    ``push_cut_fraction`` > 0 delays the push until that share of the skill's own cut
    phase (:attr:`VicSim.cut_s`) has passed in its mode (added to ``push.in_mode_s``).
    """

    controller: str
    toughness_n_m: float
    surface_offset_m: float = 0.0
    push: Push | None = None
    tank: bool = True
    push_cut_fraction: float = 0.0


@dataclass(frozen=True, eq=False)
class VicSim:
    """What every trial shares: the skill's VIC arrays, arm, start, orientation, tissue."""

    vic: dict[str, Array]
    robot: Robot
    q0: Array
    R_d: Array
    box0: TissueBox
    expected: NDArray[np.bool_]
    params: SimParams
    cut_s: float = CUT_S_DEFAULT


def skill_cut_s(skill: Artifact, ref: Reference) -> float:
    """The skill's own cut phase, s: the mean phase-2 length of its demos (the fit report's
    ``vic.phases``, samples on the common axis, as long as the reference), or
    :data:`CUT_S_DEFAULT` when the report has no phases."""
    phases = entries(skill.manifest, "report.vic.phases", skill.path)
    if not phases:
        return CUT_S_DEFAULT
    dt = [(ref.t[-1] - ref.t[0]) / max(int(p["n"]) - 1, 1) for p in phases.values()]
    n = [int(p["cut_end"]) - int(p["cut_start"]) for p in phases.values()]
    return float(np.mean(np.multiply(n, dt)))


def cut_through(cm: ContactModel, tol: float) -> NDArray[np.bool_]:
    """Per kerf bin: cut through, as the trials and the expected cut both count it.

    The contact model's ``through_cut`` (the ligament at most ``δ_y + tol``) and the crack
    has entered the bin. The trials' tissue is as thick as the demos' contact was deep: on
    the sample skill 5.9 mm, on demos 10 mm deep 3.3 mm, thinner than ``δ_y + tol`` (6 mm),
    where ``through_cut`` holds for every bin before any cut (the expected cut was then
    the whole block, 43 % of which the skill's own reference never reaches).
    """
    out: NDArray[np.bool_] = cm.through_cut(tol) & (cm.z_cut < cm.z_top)
    return out


def _contact(p: SimParams, box0: TissueBox, offset: float, toughness: float) -> ContactModel:
    box = TissueBox(box0.centre_xy, box0.u_axis, box0.size, box0.z_plate + offset)
    return ContactModel(
        np.array(p.knife_edge_m), box, toughness, p.mu, p.plate_stiffness_n_m,
        p.plate_damping_n_s_m, p.plate_mu, p.kerf_bin_m, p.tissue_yield_m,
        p.plate_shear_stiffness_n_m,
    )  # fmt: skip


def vic_sim(skill: Artifact, params: SimParams) -> VicSim:
    """The shared setup of a skill with a ``vic.npz``.

    Raises
    ------
    SimulationError
        The skill has no variable-impedance part.
    """
    if not (skill.path / "vic.npz").is_file():
        raise SimulationError(
            f"{skill.path}: the skill has no variable-impedance part (vic.npz); refit it "
            "with [vic] enabled from demos with contact"
        )
    vic = skill.arrays("vic")
    ref: Reference = reference_from_skill(skill)
    box0 = nominal_box(ref, params)
    robot, q0 = place_robot(ref, params, str(skill.path))
    edge = np.array(params.knife_edge_m)
    low = int(
        np.argmin(
            (np.einsum("nij,kj->nki", ref.R_world_flange, edge) + ref.p_world[:, None])[..., 2].min(
                axis=1
            )
        )
    )
    # the tissue's top where the demos first touched it (the VA's expected contact)
    edge_at_contact = edge @ ref.R_world_flange[low].T + vic["contact"]
    height = float(edge_at_contact[:, 2].min()) - box0.z_plate
    if height < 0.003:
        raise SimulationError(
            f"{skill.path}: the demos' first contact is {height * 1e3:.1f} mm above the deepest "
            "point of the cut; too shallow a tissue to cut"
        )
    size = (box0.size[0], box0.size[1], height)
    box0 = TissueBox(box0.centre_xy, box0.u_axis, size, box0.z_plate)
    cm = _contact(params, box0, 0.0, params.toughness_n_m)
    for k in range(len(ref.t)):
        cm.step(ref.R_world_flange[k], ref.p_world[k], ref.dt)
    expected = cut_through(cm, 0.5 * params.through_tol_m)
    cut_s = skill_cut_s(skill, ref)
    return VicSim(vic, robot, q0, ref.R_world_flange[low], box0, expected, params, cut_s)


def run_trial(sim: VicSim, trial: Trial, loop: LoopParams | None = None) -> TorqueRun:
    """Run one trial and add the cut figures (the existing sim's definitions) and the points
    of disturbance (``disturbance_points_m``, the frozen ξ_m* of each, m in W)."""
    p = sim.params
    cm = _contact(p, sim.box0, trial.surface_offset_m, trial.toughness_n_m)
    ctrl = VicController(sim.vic, trial.controller, trial.tank)
    push = trial.push
    if push is not None and trial.push_cut_fraction > 0:
        push = replace(push, in_mode_s=push.in_mode_s + trial.push_cut_fraction * sim.cut_s)
    run = run_torque_loop(sim.robot, sim.q0, sim.R_d, cm, ctrl, loop or LoopParams(), push)
    run.figures["push_in_mode_s"] = push.in_mode_s if push is not None else 0.0
    run.figures["disturbance_points_m"] = [p.tolist() for p in ctrl.ds.disturbances]
    through = cut_through(cm, p.through_tol_m)
    depth = cm.depth_fraction(p.through_tol_m)
    n_exp = int(sim.expected.sum())
    fig: dict[str, Any] = run.figures
    fig["cut_length_pct"] = 100.0 * float(through[sim.expected].sum()) / max(n_exp, 1)
    fig["cut_depth_pct"] = 100.0 * float(depth[sim.expected].min()) if n_exp else 0.0
    fig["success"] = bool(
        fig["cut_length_pct"] >= 99.9 and fig["cut_depth_pct"] >= 99.9 and not fig["stop_reason"]
    )
    if not fig["success"] and not fig["stop_reason"]:
        fig["stop_reason"] = short_cut_reason(cm, sim.expected & ~through, fig)
    return run


def short_cut_reason(cm: ContactModel, missed: NDArray[np.bool_], fig: dict[str, Any]) -> str:
    """Why a run that ended by itself failed: the cut ended short, and where along the block
    (mm from its centre) the expected kerf bins are not cut through."""
    where = ""
    j = np.flatnonzero(missed)
    if len(j):
        lo, hi = 1e3 * float(cm.u_centres[j[0]]), 1e3 * float(cm.u_centres[j[-1]])
        where = f"; {len(j)} expected kerf bins not through, {lo:+.1f} to {hi:+.1f} mm along it"
    return (
        f"the cut ended short: {fig['cut_length_pct']:.1f} % long, "
        f"{fig['cut_depth_pct']:.1f} % deep{where}"
    )
