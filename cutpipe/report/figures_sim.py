"""Report pictures of a ``simulation`` artifact: the controllers against each other (Table 2),
and the sensor's force split into fracture, friction and board (Mu, Xue & Jia's Fig. 7).

One plot per quantity, both controllers overlaid on one scale, failed runs
marked with a cross: the comparison the paper makes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.sim.summary import summarize
from cutpipe.viz.sim_data import simulation_runs

__all__ = ["CONTROLLER_STYLE", "simulation_figures"]

#: Colour and marker of each controller, the same in every picture.
CONTROLLER_STYLE = {
    "ivac": ("tab:blue", "o"),
    "position": ("tab:orange", "s"),
    "press-push-slice": ("tab:green", "D"),
}


def _style(c: str) -> tuple[str, str]:
    return CONTROLLER_STYLE.get(c, ("tab:gray", "^"))


def _offset_axis(ax: Axes, off_mm: Any) -> None:
    """The plate-offset axis spans at least 20 mm (one offset alone is not a ±0.05 mm axis)."""
    off = np.asarray(off_mm, dtype=np.float64)
    if off.size and float(np.ptp(off)) < 20.0:
        c = 0.5 * (float(off.min()) + float(off.max()))
        ax.set_xlim(c - 10.0, c + 10.0)


def _by_offset(ax: Axes, s: dict[str, Any], value: Any, ylabel: str, title: str) -> None:
    """``value(run)`` against the plate offset, one line per controller, failures crossed."""
    for c in s["controllers"]:
        runs = [r for r in s["runs"] if r["controller"] == c]
        off = np.array([r["offset_m"] * 1e3 for r in runs])
        v = np.array([np.nan if value(r) is None else value(r) for r in runs], dtype=np.float64)
        color, marker = _style(c)
        ax.plot(off, v, marker=marker, color=color, lw=1.2, ms=5, label=c)
        bad = np.array([not r["success"] for r in runs])
        if bad.any():
            ax.plot(off[bad], v[bad], "x", color="tab:red", ms=10, mew=2)
    ax.plot([], [], "x", color="tab:red", ms=8, mew=2, label="failed run")
    _offset_axis(ax, [r["offset_m"] * 1e3 for r in s["runs"]])
    ax.set_xlabel("plate offset, mm")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def simulation_figures(art: Artifact) -> list[tuple[str, Figure, str]]:
    """Table 2's forces, the cut and the peak force against the offset; fz over time per offset."""
    from cutpipe.report.figures_vic import vic_figures

    s = summarize(art)
    if not s["runs"]:  # only torque-level runs
        return vic_figures(art)
    runs = simulation_runs(art)
    ok = {(r["controller"], r["offset_m"]): r["success"] for r in s["runs"]}

    fig = Figure(figsize=(12, 7.5), layout="constrained")
    t2 = s["table2"]
    for j, (axis, unit) in enumerate((("fx", "N"), ("fy", "N"), ("fz", "N"))):
        ax = fig.add_subplot(2, 3, j + 1)
        for c in s["controllers"]:
            color, marker = _style(c)
            off = np.array(s["plate_offsets_m"]) * 1e3
            lo, hi, mean = (
                np.array(t2[c][axis][k], dtype=np.float64) for k in ("min", "max", "mean")
            )
            n = min(len(off), len(mean))
            ax.fill_between(off[:n], lo[:n], hi[:n], color=color, alpha=0.15, lw=0)
            if n == 1:  # one offset: the band is a bar
                ax.vlines(off[:1], lo[:1], hi[:1], color=color, alpha=0.35, lw=6)
            ax.plot(
                off[:n], mean[:n], marker=marker, color=color, label=f"{c} mean (band: min..max)"
            )
        _offset_axis(ax, np.array(s["plate_offsets_m"]) * 1e3)
        ax.set_xlabel("plate offset, mm")
        ax.set_ylabel(f"{axis}, {unit}")
        ax.set_title(f"Table 2: {axis} at the flange (E)", fontsize=10)
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=7)
    _by_offset(
        fig.add_subplot(2, 3, 4),
        s,
        lambda r: r["peak_contact_force_n"],
        "peak |F| of the contact, N",
        "peak contact force",
    )
    ax = fig.add_subplot(2, 3, 5)
    _by_offset(
        ax,
        s,
        lambda r: r["cut_length_block_pct"],
        "cut through, % of the block's length",
        "cut length (of the block)",
    )
    ax.set_ylim(-5, 105)
    ax.legend(fontsize=7)
    ax = fig.add_subplot(2, 3, 6)
    _by_offset(ax, s, lambda r: r["cut_depth_pct"], "shallowest cut, % of a through cut", "depth")
    ax.set_ylim(-5, 105)
    pages = [
        (
            "simulation_table2",
            fig,
            "Table 2 and the cut against the plate offset: IVAC and the position baseline "
            "on one scale per quantity; a red cross marks a failed run.",
        )
    ]

    offsets = sorted({r.offset_m for r in runs})
    cols = min(4, len(offsets))
    rows = -(-len(offsets) // cols)
    fig2 = Figure(figsize=(3.2 * cols, 2.6 * rows + 0.6), layout="constrained")
    axes = fig2.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
    for k, o in enumerate(offsets):
        ax = axes[k // cols][k % cols]
        failed = []
        for r in runs:
            if r.offset_m != o:
                continue
            color, _ = _style(r.controller)
            good = ok.get((r.controller, r.offset_m), True)
            ax.plot(
                r.t,
                r.wrench[:, 2],
                color=color,
                lw=0.9,
                ls="-" if good else "--",
                label=r.controller,
            )
            if not good:
                failed.append(r.controller)
        note = f" (failed: {', '.join(failed)})" if failed else ""
        ax.set_title(
            f"plate {o * 1e3:+.0f} mm{note}", fontsize=9, color="tab:red" if failed else "black"
        )
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("fz at E, N")
        if k // cols == rows - 1:
            ax.set_xlabel("t, s")
    for k in range(len(offsets), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    axes[0][0].legend(fontsize=7)
    pages.append(
        (
            "simulation_fz",
            fig2,
            "fz at the flange over time, one panel per plate offset, both controllers on one "
            "scale (dashed, red title: a failed run).",
        )
    )
    dec = decomposition_figure(art)
    if dec is not None:
        pages.append(dec)
    return pages + vic_figures(art)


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
