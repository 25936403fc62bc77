"""``cutpipe simulate``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import (
    ConfigOpt,
    JsonOpt,
    OutOpt,
    PrintPathOpt,
    emit,
    load_checked_config,
    progress_bar,
)


def _pct(v: float | None) -> str:
    return "   n/a  " if v is None else f"{v:6.1f} %"


def _signed_pct(v: float | None) -> str:
    return "   -  " if v is None else f"{v:+5.1f} %"


def simulate(
    skill: Annotated[Path, typer.Argument(help="A `skill` artifact folder.")],
    out: OutOpt,
    config: ConfigOpt = None,
    robot: Annotated[
        str | None, typer.Option("--robot", help="Robot model (default [simulate] robot: ur5e).")
    ] = None,
    plate_offset: Annotated[
        str | None,
        typer.Option(
            "--plate-offset",
            help="Plate heights start:stop:step in m, stop included (default -0.03:0.03:0.01).",
        ),
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            "--controller",
            help="ivac, position (the baseline), press-push-slice, a comma-separated list, "
            "both (ivac,position) or all (default: the three).",
        ),
    ] = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Check a skill in simulation before it touches a robot.

    A simulated arm cuts a simulated block on a rigid plate, with the
    inverse-velocity admittance controller (IVAC, 50 Hz) and the position
    baseline, one run per plate offset: wrench max/min/mean per axis, cut
    length and depth, peak force.

    Example:

    \b
        cutpipe simulate out/store/skill-* --plate-offset -0.03:0.03:0.01 --out out/store
    """
    from cutpipe.core.artifacts import Store
    from cutpipe.sim.run import run_simulate
    from cutpipe.sim.summary import summarize

    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        art, skipped = run_simulate(
            Store(out), skill, cfg, robot, plate_offset, controller, progress
        )
    s = summarize(art)
    lines = [
        f"{'reused' if skipped else 'wrote'} simulation of {skill} on {s['robot']} "
        f"({s['rate_hz']:.0f} Hz)",
        "  controller        offset   peak F   plate F  fz min   cut/block cut/ref  depth  limit"
        "  success  separated  energy",
    ]
    for r in s["runs"]:
        i = s["plate_offsets_m"].index(r["offset_m"])
        fz = s["table2"][r["controller"]]["fz"]["min"][i]
        stop = f"  {r['stop_reason']}" if r["stop_reason"] else ""
        lines.append(
            f"  {r['controller']:<16} {r['offset_m'] * 1e3:+5.0f} mm"
            f" {r['peak_contact_force_n']:7.1f} N {r['peak_plate_force_n']:7.1f} N {fz:7.1f} N"
            f"  {_pct(r['cut_length_block_pct'])} {r['cut_length_pct']:5.1f} %"
            f" {r['cut_depth_pct']:5.1f} %"
            f" {r['joint_limit_hits']:5d}  {'yes' if r['success'] else 'no':>7}"
            f"  {'yes' if r.get('separated') else 'no':>9}"
            f"  {_signed_pct(r.get('energy_residual_pct'))}"
            f"{stop}"
        )
    for c, g in s["peak_force_growth_n_per_m"].items():
        if g is not None:
            lines.append(f"  {c}: peak force grows {g:.0f} N/m of plate offset (offsets >= 0)")
    lines += [f"  warning: {w}" for w in s["warnings"]]
    emit({"skipped": skipped, **s}, art.path, as_json, lines, print_path)
