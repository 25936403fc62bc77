"""matplotlib figures of the aligned_set and skill kinds (the paper's Fig. 3 and Fig. 6)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from cutpipe.core.artifacts import Artifact
from cutpipe.report.figures_stages import Page, equal_3d
from cutpipe.viz.learn_data import Curves, SkillData, aligned_data, skill_data

__all__ = ["aligned_set_figures", "skill_figures", "skill_fig3"]

CHANNELS = (("x", "m"), ("y", "m"), ("z", "m"), ("fx", "N"), ("fy", "N"), ("fz", "N"))


def _channel(c: Curves, i: int, ch: int) -> np.ndarray:
    return c.x[i][:, ch] if ch < 3 else c.wrench[i][:, ch - 3]


def aligned_set_figures(art: Artifact) -> Page:
    """Every channel of every demo, before DTW (own time) and after (reference axis)."""
    data = aligned_data(art)
    sets = [("after DTW", data.after)]
    if data.before is not None:
        sets.insert(0, ("before (own time)", data.before))
    fig = Figure(figsize=(5 * len(sets), 11), layout="constrained")
    for col, (title, c) in enumerate(sets):
        for row, (name, unit) in enumerate(CHANNELS):
            ax = fig.add_subplot(len(CHANNELS), len(sets), row * len(sets) + col + 1)
            for i, demo in enumerate(c.names):
                ax.plot(c.t[i], _channel(c, i, row), lw=0.8, color=f"C{i}", label=demo)
            ax.set_ylabel(f"{name}, {unit}")
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(title)
                ax.legend(fontsize=6)
        ax.set_xlabel("t, s")
    page: Page = [("aligned", fig, f"All demos before and after DTW (reference {data.reference}).")]
    if data.paths:
        fig2 = Figure(figsize=(5, 5), layout="constrained")
        ax = fig2.add_subplot(1, 1, 1)
        for i, (name, ij) in enumerate(sorted(data.paths.items())):
            ax.plot(ij[:, 0], ij[:, 1], color=f"C{i}", lw=1, label=name)
        ax.set_xlabel(f"index on the reference {data.reference}")
        ax.set_ylabel("index on the demo")
        ax.legend(fontsize=7)
        ax.set_title("DTW warping paths")
        page.append(("paths", fig2, "The warping path of each demo against the reference."))
    return page


def skill_fig3(s: SkillData) -> Figure:
    """Fig. 3: the GMM components (2σ ellipses over (t, z1)), the demos in z1 and the GMR curve."""
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    if s.demo_z is not None and s.demos is not None:
        for i in range(len(s.demos.t)):
            ax.plot(
                s.demos.t[i],
                s.demo_z[i, :, 0],
                color="0.65",
                lw=0.8,
                label="demos" if i == 0 else None,
            )
    for k, outline in enumerate(s.gmm_outlines):
        ax.fill(outline[:, 0], outline[:, 1], color=f"C{k % 10}", alpha=0.25, lw=1)
    ax.plot(s.gmm_means[:, 0], s.gmm_means[:, 1], "k+", ms=6, label="component means")
    ax.plot(s.gmr_t, s.gmr_z[:, 0], "k-", lw=2, label="GMR")
    ax.set_xlabel("t, s")
    ax.set_ylabel("z1 (latent, standardised)")
    ax.set_title(f"GMM with {len(s.gmm_means)} components over (t, z1) and the GMR curve")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def skill_figures(art: Artifact) -> Page:
    """Fig. 3, Fig. 6 (reference position, orientation, wrench against the demos), rollout."""
    s = skill_data(art)
    page: Page = [("fig3_gmm_gmr", skill_fig3(s), "Fig. 3: GMM over (t, z1) with GMR.")]
    ref_r, roll_r, demo_r = s.ref_r, s.roll_r, s.demo_r
    labels = [
        ("x", "m"),
        ("y", "m"),
        ("z", "m"),
        ("rx", "rad"),
        ("ry", "rad"),
        ("rz", "rad"),
        ("fx", "N"),
        ("fy", "N"),
        ("fz", "N"),
        ("tx", "N·m"),
        ("ty", "N·m"),
        ("tz", "N·m"),
    ]
    ref = np.column_stack([s.ref_x, ref_r, s.ref_wrench])
    roll = np.column_stack([s.roll_x, roll_r, s.roll_wrench])
    fig = Figure(figsize=(13, 9), layout="constrained")
    for j, (name, unit) in enumerate(labels):
        ax = fig.add_subplot(4, 3, j + 1)
        if s.demos is not None:
            for i in range(len(s.demos.t)):
                d = np.column_stack([s.demos.x[i], demo_r[i], s.demos.wrench[i]])
                ax.plot(
                    s.demos.t[i], d[:, j], color="0.7", lw=0.7, label="demos" if i == 0 else None
                )
        ax.plot(s.ref_t, ref[:, j], "k-", lw=1.5, label="reference")
        ax.plot(s.roll_t, roll[:, j], "--", color="tab:pink", lw=1.2, label="DMP rollout")
        ax.set_ylabel(f"{name}, {unit}")
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=7)
        if j >= 9:
            ax.set_xlabel("t, s")
    fig.suptitle(
        "Fig. 6: reference position, orientation (rotation vector from the mean) and wrench"
        " vs the demos"
    )
    page.append(("fig6_reference", fig, "Fig. 6: the reference and the DMP rollout vs the demos."))
    fig3d = Figure(figsize=(7, 6.5), layout="constrained")
    ax = fig3d.add_subplot(1, 1, 1, projection="3d")
    if s.demos is not None:
        for x in s.demos.x:
            ax.plot(x[:, 0], x[:, 1], x[:, 2], color="0.7", lw=0.7)
    ax.plot(s.ref_x[:, 0], s.ref_x[:, 1], s.ref_x[:, 2], "k-", lw=1.5, label="reference")
    ax.plot(
        s.roll_x[:, 0], s.roll_x[:, 1], s.roll_x[:, 2], "--", color="tab:pink", label="DMP rollout"
    )
    equal_3d(ax, np.concatenate([s.ref_x, s.roll_x, *(s.demos.x if s.demos is not None else [])]))
    ax.legend(fontsize=8)
    ax.set_title("DMP rollout vs the reference in W (equal axis scales)")
    page.append(("rollout", fig3d, "The DMP rollout against the GMR reference in the world."))
    return page
