"""The columns of the variable-impedance tables, one list for every place that shows them.

The report page (:mod:`cutpipe.report.vic_page`, HTML) and the rerun view
(:mod:`cutpipe.viz.rrd_vic`, markdown) both draw Tables I and II and the runs
table from these: ``(summary key, heading, unit)``, the unit deciding the
rounding (:func:`cutpipe.core.numfmt.fmt_value`).
"""

from __future__ import annotations

__all__ = ["RUNS", "TABLE1", "TABLE2", "Column"]

Column = tuple[str, str, str]

#: The ``--controller`` runs, with their passivity figures.
RUNS: tuple[Column, ...] = (
    ("cut_length_pct", "cut length", "%"),
    ("cut_depth_pct", "depth", "%"),
    ("peak_approach_force_n", "peak penetration force", "N"),
    ("cut_force_mean_n", "cut force mean", "N"),
    ("cut_force_std_n", "std", "N"),
    ("tank_min_j", "tank min", "J"),
    ("tank_max_j", "tank max", "J"),
    ("energy_injected_max_j", "injected energy (max)", "J"),
    ("tank_s0_j", "s(0)", "J"),
)
#: Table I: per controller and hardness, means over the trials.
TABLE1: tuple[Column, ...] = (
    ("trials", "trials", ""),
    ("cut_depth_pct", "cut depth", "%"),
    ("cut_length_pct", "cut length", "%"),
    ("peak_contact_force_n", "peak contact force", "N"),
    ("success_pct", "success", "%"),
)
#: Table II: the normal force in the cut, per trial.
TABLE2: tuple[Column, ...] = (
    ("cut_force_peak_n", "peak normal force", "N"),
    ("cut_force_mean_n", "mean", "N"),
    ("cut_force_std_n", "std", "N"),
    ("cut_length_pct", "cut length", "%"),
    ("cut_depth_pct", "depth", "%"),
)
