"""Report pictures of the variable-impedance runs of a ``simulation`` artifact (schema v3).

Fig. 12 of Wu & Billard (a push mid-approach and mid-cut: the knife's position
over time, the push, the point of disturbance and where the return ended) and
the passivity of every ``--controller`` run (the tank level and the normal
force over time).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact

__all__ = ["vic_figures"]

Array = NDArray[np.float64]
MODE_NAMES = ("approach", "cut", "return", "leave")


def _groups(art: Artifact, experiment: str) -> list[tuple[dict[str, Any], dict[str, Array]]]:
    """(its vic_runs row, its trace columns) of every trial of ``experiment``."""
    runs = [r for r in art.table("vic_runs").to_pylist() if r["experiment"] == experiment]
    tr = art.table("vic_traces").to_pydict()
    keys = ("experiment", "controller", "hardness_n_m", "offset_m", "trial")
    cols = {k: np.asarray(v) for k, v in tr.items()}
    out = []
    for r in runs:
        sel = np.ones(len(cols["t"]), dtype=bool)
        for k in keys:
            sel &= cols[k] == r[k]
        out.append((r, {k: v[sel] for k, v in cols.items() if k not in keys}))
    return out


def _along(c: dict[str, Array], point: Array | None = None) -> Array:
    """Position along the cut (the horizontal direction start → end), mm from the start; of
    ``point`` (2,) m in W instead when given."""
    xy = np.column_stack([c["x"], c["y"]]).astype(np.float64)
    d = xy[-1] - xy[0]
    u = d / (float(np.linalg.norm(d)) or 1.0)
    out: Array = 1e3 * ((xy if point is None else point) - xy[0]) @ u
    return out


def _fig12(groups: list[tuple[dict[str, Any], dict[str, Array]]]) -> Figure:
    fig = Figure(figsize=(12, 6.5), layout="constrained")
    axes = fig.subplots(2, len(groups), squeeze=False, sharex="col")
    for j, (r, c) in enumerate(groups):
        t = c["t"].astype(np.float64)
        z0 = float(c["z"][0])
        series = ((_along(c), "along the cut, mm from the start"), (1e3 * (c["z"] - z0), None))
        for i, (y, label) in enumerate(series):
            ax = axes[i][j]
            ax.plot(t, y, "k", lw=1.3, label="knife (flange)")
            for k in np.flatnonzero(np.diff(c["mode"].astype(np.int64))) + 1:
                ax.axvline(t[k], color="0.6", lw=0.8, ls=":")
                if i == 0:
                    name = MODE_NAMES[int(c["mode"][k])]
                    where = ("data", "axes fraction")
                    ax.annotate(name, (t[k], 0.97), xycoords=where, fontsize=7, color="0.3",
                                rotation=90, va="top", ha="right")  # fmt: skip
            if r["push_start_s"] is not None:
                t0 = float(r["push_start_s"])
                ax.axvspan(t0, t0 + float(r["push_duration_s"]), color="tab:red", alpha=0.2,
                           label=f"push {r['push_force_n']:.0f} N up")  # fmt: skip
            if r["disturbance_z_m"] is not None:
                p = np.array([r["disturbance_x_m"], r["disturbance_y_m"]], dtype=np.float64)
                zd = 1e3 * (float(r["disturbance_z_m"]) - z0)
                ax.axhline(float(_along(c, p)) if i == 0 else zd, color="tab:blue", ls="--",
                           lw=1, label="point of disturbance")  # fmt: skip
            if r["return_end_s"] is not None:
                kr = int(np.argmin(np.abs(t - float(r["return_end_s"]))))
                err = r["return_error_max_mm"]
                ax.plot(t[kr], y[kr], "o", color="tab:green", ms=7,
                        label=f"return ends ({err:.1f} mm from it)")  # fmt: skip
            ax.grid(alpha=0.3)
            ax.set_ylabel(label or "height, mm from the start")
            ax.legend(fontsize=7, loc="best")
        done = "the cut completes" if r["success"] else f"fails: {r['stop_reason']}"
        axes[0][j].set_title(f"push in the {r['push_mode']}: {done}", fontsize=10)
        axes[1][j].set_xlabel("t, s")
    return fig


def _passivity(groups: list[tuple[dict[str, Any], dict[str, Array]]]) -> Figure:
    fig = Figure(figsize=(12, 6), layout="constrained")
    ax_s, ax_f = fig.subplots(2, 1, sharex=True)
    for i, (r, c) in enumerate(groups):
        label = f"{r['controller']} {r['offset_m'] * 1e3:+.0f} mm"
        ax_s.plot(c["t"], c["tank_j"], color=f"C{i % 10}", lw=1.1, label=label)
        ax_f.plot(c["t"], c["fz"], color=f"C{i % 10}", lw=1.0, label=label)
    r0 = groups[0][0]
    ax_s.axhline(0.0, color="tab:red", lw=1, ls="--", label="empty (0 J)")
    ax_s.axhline(r0["tank_limit_j"], color="0.4", lw=1, ls="--", label="full (s_m)")
    ax_s.set_ylabel("energy tank s, J")
    ax_s.set_title("passivity: the tank stays within [0, s_m]", fontsize=10)
    ax_f.set_ylabel("fz (tissue on knife, W), N")
    ax_f.set_xlabel("t, s")
    for ax in (ax_s, ax_f):
        ax.grid(alpha=0.3)
    ax_s.legend(fontsize=7, ncol=2)
    return fig


def vic_figures(art: Artifact) -> list[tuple[str, Figure, str]]:
    """Fig. 12 and the runs' tank levels; nothing for a simulation without torque-level runs."""
    if not art.has_table("vic_runs"):
        return []
    out: list[tuple[str, Figure, str]] = []
    runs = _groups(art, "run") or [g for g in _groups(art, "table1") if g[0]["trial"] == 1]
    if runs:
        out.append(
            (
                "vic_passivity",
                _passivity(runs),
                "The variable-impedance runs: the energy tank's level (dashed: empty and full) "
                "and the vertical contact force over time.",
            )
        )
    f12 = _groups(art, "fig12")
    if f12:
        out.append(
            (
                "vic_fig12",
                _fig12(f12),
                "Fig. 12: a push mid-approach and mid-cut (red band). The knife's position along "
                "the cut and its height; dotted lines: the controller's mode changes; dashed: the "
                "point of disturbance; green: where the return ended.",
            )
        )
    return out
