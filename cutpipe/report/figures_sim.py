"""Report pictures of a ``simulation`` artifact: force curves per plate offset (Table 2),
and the sensor's force split into fracture, friction and board (Mu, Xue & Jia's Fig. 7)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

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
    caption = "Contact force per plate offset for each controller (paper, Table 2)."
    out = [("simulation", fig, caption)]
    dec = decomposition_figure(art)
    if dec is not None:
        out.append(dec)
    return out


def decomposition_figure(art: Artifact) -> tuple[str, Figure, str] | None:
    """Sensor, fracture, friction and board force over one run (None for a version-1 artifact).

    The run: press-push-slice at the offset nearest 0 if there is one, else the
    first controller's; the horizontal component is the one along the cut (the
    largest of the run's x and y), the vertical one is z (W).
    """
    tr = art.table("traces").to_pydict()
    if "phase" not in tr or tr["fracture_fx"][0] is None:
        return None
    ctrl = np.asarray(tr["controller"])
    off = np.asarray(tr["offset_m"], dtype=np.float64)
    name = "press-push-slice" if "press-push-slice" in set(ctrl) else str(ctrl[0])
    o = off[ctrl == name][np.argmin(np.abs(off[ctrl == name]))]
    sel = (ctrl == name) & (off == o)

    def col(k: str) -> NDArray[np.float64]:
        out: NDArray[np.float64] = np.asarray(tr[k], dtype=np.float64)[sel]
        return out

    t = col("t")
    h = "x" if np.ptp(col("x")) >= np.ptp(col("y")) else "y"
    fig = Figure(figsize=(12, 7), layout="constrained")
    for i, (a, label) in enumerate(((h, f"{h} (along the cut)"), ("z", "z (vertical)"))):
        ax = fig.add_subplot(2, 1, i + 1)
        parts = [col(f"{p}_f{a}") for p in ("fracture", "friction", "board")]
        ax.plot(t, col(f"contact_f{a}"), "k", lw=2.2, label="sensor (contact force in W)")
        names = ("fracture", "friction", "board")
        for part, lab, c in zip(parts, names, ("C0", "C1", "C2"), strict=True):
            ax.plot(t, part, color=c, lw=1.1, label=lab)
        ax.plot(
            t, parts[0] + parts[1] + parts[2], "m:", lw=1.4, label="fracture + friction + board"
        )
        if i == 1 and "phase" in tr:
            ph = np.asarray(tr["phase"])[sel]
            for k in np.flatnonzero(np.diff(ph.astype(np.int64))) + 1:
                ax.axvline(t[k], color="0.6", lw=0.8, ls="--")
        ax.set_title(f"{name}, plate offset {o * 1e3:+.0f} mm: force {label}")
        ax.set_xlabel("t, s")
        ax.set_ylabel(f"f{a}, N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    caption = (
        "The sensor's force and its modelled parts: fracture, friction along the edge, board "
        "(the paper's Fig. 7); dashed lines: press, push, slice, lift."
    )
    return ("force_decomposition", fig, caption)
