"""Report pictures of a ``simulation`` artifact: force curves per plate offset (Table 2)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from cutpipe.core.artifacts import Artifact
from cutpipe.viz.sim_data import simulation_runs

__all__ = ["simulation_figures"]


def simulation_figures(art: Artifact) -> list[tuple[str, Figure, str]]:
    """fz over time per offset for each controller, and the peak force against the offset."""
    runs = simulation_runs(art)
    controllers = sorted({r.controller for r in runs})
    fig = Figure(figsize=(12, 4 * len(controllers)), layout="constrained")
    for i, c in enumerate(controllers):
        ax = fig.add_subplot(len(controllers), 2, 2 * i + 1)
        mine = [r for r in runs if r.controller == c]
        colors = [(v, 0.2, 1 - v) for v in np.linspace(0, 1, max(len(mine), 2))]
        for r, col in zip(mine, colors, strict=False):
            ax.plot(r.t, r.wrench[:, 2], color=col, lw=0.9, label=f"{r.offset_m * 1e3:+.0f} mm")
        ax.set_title(f"{c}: fz at the flange per plate offset")
        ax.set_xlabel("t, s")
        ax.set_ylabel("fz, N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        axp = fig.add_subplot(len(controllers), 2, 2 * i + 2)
        peak = [float(np.max(np.linalg.norm(r.wrench[:, :3], axis=1))) for r in mine]
        axp.plot([r.offset_m * 1e3 for r in mine], peak, "o-")
        axp.set_title(f"{c}: peak |F| against the plate offset")
        axp.set_xlabel("plate offset, mm")
        axp.set_ylabel("peak |F|, N")
        axp.grid(alpha=0.3)
    caption = "Contact force per plate offset, IVAC and the position baseline (paper, Table 2)."
    return [("simulation", fig, caption)]
