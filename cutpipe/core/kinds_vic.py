"""The tables the variable-impedance runs add to the ``simulation`` artifact (version 3)."""

from __future__ import annotations

import pyarrow as pa

from cutpipe.core.spec import F64, I32, I64, STR, Field, TableSpec

__all__ = ["VIC_TABLES"]

I8 = pa.int8()
BOOL = pa.bool_()


def _opt(name: str, type_: pa.DataType, unit: str, frame: str, doc: str) -> Field:
    return Field(name, type_, unit, frame, doc, nullable=True)


_CELL = (
    Field("experiment", STR, "", "", "run (a --controller run), table1, table3 or fig12"),
    Field("controller", STR, "", "", "fixed-impedance, position-vi, ffbvi, ffbvi+dsmod(+va)"),
    Field("hardness_n_m", F64, "N/m", "", "the cell's nominal tissue toughness G"),
    Field("offset_m", F64, "m", "W", "the cell's nominal surface (and plate) offset"),
    Field("trial", I32, "", "", "trial number within its cell, from 1"),
)

VIC_RUNS = TableSpec(
    "vic_runs",
    (
        *_CELL,
        Field("toughness_n_m", F64, "N/m", "", "this trial's toughness (randomised +-10 %)"),
        Field("surface_offset_m", F64, "m", "W", "this trial's surface offset (+-1 mm)"),
        Field("push_mode", STR, "", "", "approach or cut: when the push came; empty: no push"),
        _opt("push_start_s", F64, "s", "", "when the push began"),
        Field("push_duration_s", F64, "s", "", "how long it lasted"),
        Field("push_force_n", F64, "N", "W", "its magnitude (up, out of the tissue)"),
        Field("success", BOOL, "", "", "cut length and depth 100 % and no stop"),
        Field("stop_reason", STR, "", "", "why it stopped early or failed, empty on success"),
        Field("cut_length_pct", F64, "%", "", "expected length cut through"),
        Field("cut_depth_pct", F64, "%", "", "shallowest cut over the expected length"),
        Field(
            "peak_approach_force_n",
            F64,
            "N",
            "W",
            "largest vertical force of phase 1: approach, penetration",
        ),
        Field("cut_force_peak_n", F64, "N", "W", "largest vertical force in the cut"),
        Field("cut_force_mean_n", F64, "N", "W", "mean vertical force in the cut"),
        Field("cut_force_std_n", F64, "N", "W", "its standard deviation"),
        Field("tank_min_j", F64, "J", "", "lowest energy-tank level (>= 0 when passive)"),
        Field("tank_max_j", F64, "J", "", "highest energy-tank level (<= tank_limit_j)"),
        Field("tank_s0_j", F64, "J", "", "the tank's initial level s(0)"),
        Field("tank_limit_j", F64, "J", "", "the tank's maximum s_m"),
        Field("energy_injected_max_j", F64, "J", "", "largest running integral of v.F_c dt"),
        Field("passive", BOOL, "", "", "energy_injected_max_j <= tank_s0_j"),
        Field("disturbances", I64, "", "", "times a push pulled the knife out (eq. 6)"),
        _opt("return_error_max_mm", F64, "mm", "W", "largest distance to the point of disturbance"),
        _opt("return_end_s", F64, "s", "", "when the first return ended (return to cut)"),
        *(_opt(f"disturbance_{a}_m", F64, "m", "W", f"point of disturbance, {a}") for a in "xyz"),
        Field("sim_time_s", F64, "s", "", "simulated time"),
        Field("steps", I64, "", "", "loop steps"),
    ),
    doc="One row per torque-level trial (docs/variable-impedance.md §7).",
    optional=True,
)

VIC_TRACES = TableSpec(
    "vic_traces",
    (
        *_CELL,
        Field("t", F64, "s", "", "time from the start of the trial"),
        *(Field(a, F64, "m", "W", f"flange position {a}") for a in "xyz"),
        *(Field(f"f{a}", F64, "N", "W", f"the tissue's force on the knife, {a}") for a in "xyz"),
        Field("tank_j", F64, "J", "", "energy-tank level"),
        Field("lambda1_n_s_m", F64, "N*s/m", "", "damping along the motion"),
        Field("mode", I8, "", "", "0 approach, 1 cut, 2 return, 3 leave"),
    ),
    doc="Every 10th loop step of a trial (every step of a Fig. 12 trial).",
    optional=True,
)

VIC_TABLES = (VIC_RUNS, VIC_TRACES)
