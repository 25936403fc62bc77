"""``cutpipe simulate``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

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


def _num(v: float | None, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def _vic_lines(v: dict[str, Any]) -> list[str]:
    """The torque-level runs and the paper's tables, as the terminal shows them."""
    out = [f"  variable-impedance runs (torque loop {v['rate_hz']:.0f} Hz):"] if v["runs"] else []
    head = "    controller        offset  length  depth  approach F  cut F mean+-std  tank min"
    out += [head + "  passive  success"] if v["runs"] else []
    for r in v["runs"]:
        out.append(
            f"    {r['controller']:<16} {r['offset_m'] * 1e3:+5.0f} mm {r['cut_length_pct']:5.1f} %"
            f" {r['cut_depth_pct']:5.1f} % {r['peak_approach_force_n']:8.1f} N"
            f" {r['cut_force_mean_n']:7.1f} +- {r['cut_force_std_n']:4.1f} N"
            f" {r['tank_min_j']:6.2f} J  {'yes' if r['passive'] else 'NO':>7}"
            f"  {'yes' if r['success'] else 'no':>7}"
            + (f"  {r['stop_reason']}" if r["stop_reason"] else "")
        )
    if v["table1"]:
        out.append("  Table I   controller        G N/m  depth %  length %  peak F N  success %")
        for r in v["table1"]:
            out.append(
                f"            {r['controller']:<16} {r['hardness_n_m']:6.0f}"
                f" {r['cut_depth_pct']:8.1f}"
                f" {r['cut_length_pct']:9.1f} {r['peak_contact_force_n']:9.1f}"
                f" {r['success_pct']:10.0f}"
            )
    for r in v["table3"]:
        peaks = " ".join("fail" if p is None else f"{p:.1f} N" for p in r["peak_n"])
        out.append(
            f"  Table III {r['controller']:<16} surface {r['offset_m'] * 1e3:+4.0f} mm: peak F "
            f"{peaks}, success {r['success_pct']:.0f} %, x{_num(r['ratio'], '.2f')} of expected"
        )
    for r in v["fig12"]:
        out.append(
            f"  Fig. 12   push {r['push_force_n']:.0f} N in the {r['push_mode']}: return error "
            f"{_num(r['return_error_max_mm'], '.1f')} mm, cut "
            f"{'completes' if r['success'] else 'fails: ' + (r['stop_reason'] or 'incomplete')}"
        )
    if v.get("wall_s"):
        took = ", ".join(f"{k} {s:.0f} s" for k, s in v["wall_s"].items())
        out.append(f"  torque-level time: {took}; every run passive: {v['passive']}")
    return out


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
            help="ivac, position (the baseline), press-push-slice, the variable-impedance "
            "fixed-impedance, position-vi, ffbvi, ffbvi+dsmod, ffbvi+dsmod+va (torque-level, "
            "a skill with vic.npz), a comma-separated list, both (ivac,position) or all "
            "(default: the first three).",
        ),
    ] = None,
    experiments: Annotated[
        str | None,
        typer.Option(
            "--experiments",
            help="Wu & Billard's experiments: vic (all), none, or a comma list of vic-table1, "
            "vic-table2, vic-table3, vic-fig12 (default [simulate.vic] experiments: none). "
            "Minutes: Table I is 5 x 2 x --trials torque-level runs.",
        ),
    ] = None,
    trials: Annotated[
        int | None,
        typer.Option("--trials", help="Trials per cell of Tables I and III (default 6)."),
    ] = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Check a skill in simulation before it touches a robot.

    A simulated arm cuts a simulated block on a rigid plate, with the
    inverse-velocity admittance controller (IVAC, 50 Hz) and the position
    baseline, one run per plate offset: wrench max/min/mean per axis, cut
    length and depth, peak force. The variable-impedance controllers of Wu &
    Billard run on a torque-level loop, with the energy tank's figures per run;
    --experiments adds the paper's Tables I-III and Fig. 12.

    Example:

    \b
        cutpipe simulate out/store/skill-* --plate-offset -0.03:0.03:0.01 --out out/store
        cutpipe simulate out/store/skill-* --controller ffbvi+dsmod+va --plate-offset 0 \\
            --experiments vic-fig12 --out out/store
    """
    from cutpipe.core.artifacts import Store
    from cutpipe.sim.run import run_simulate
    from cutpipe.sim.summary import summarize

    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        art, skipped = run_simulate(
            Store(out), skill, cfg, robot, plate_offset, controller, progress, experiments, trials
        )
    s = summarize(art)
    lines = [
        f"{'reused' if skipped else 'wrote'} simulation of {skill} on {s['robot']} "
        f"({s['rate_hz']:.0f} Hz)",
    ]
    if s["runs"]:
        lines.append(
            "  controller        offset   peak F   plate F  fz min   cut/block cut/ref  depth"
            "  limit  success  separated  energy"
        )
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
    if s.get("vic"):
        lines += _vic_lines(s["vic"])
    lines += [f"  warning: {w}" for w in s["warnings"]]
    emit({"skipped": skipped, **s}, art.path, as_json, lines, print_path)
