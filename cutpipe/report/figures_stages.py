"""matplotlib figures of the recording, calibration and demo kinds (same data as the views).

Figures are built with :class:`matplotlib.figure.Figure` and the Agg canvas
only: no pyplot, no global state, no display needed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cutpipe.core.artifacts import Artifact
from cutpipe.core.frames import transform_from_pq
from cutpipe.viz.data import calibration_scene, demo_track, recording_data

__all__ = ["Page", "calibration_figures", "demo_figures", "recording_figures"]

#: (file stem, figure, caption) of every picture of a page.
Page = list[tuple[str, Figure, str]]

CAM_COLORS = {"cam1": "tab:orange", "cam2": "tab:blue"}
XYZ = ("tab:red", "tab:green", "tab:blue")


def _lines(ax: Axes, t: np.ndarray, v: np.ndarray, names: tuple[str, ...], unit: str) -> None:
    for i, n in enumerate(names):
        ax.plot(t, v[:, i], lw=0.8, color=XYZ[i % 3], label=n)
    ax.set_ylabel(unit)
    ax.legend(loc="upper right", fontsize=7, ncol=len(names))
    ax.grid(alpha=0.3)


def recording_figures(art: Artifact) -> Page:
    """Marker corners per camera, detections and T_camK_marker over time; the raw wrench."""
    data = recording_data(art)
    page: Page = []
    if data.markers:
        fig = Figure(figsize=(5 * len(data.markers), 4), layout="constrained")
        for i, (cam, m) in enumerate(data.markers.items()):
            ax = fig.add_subplot(1, len(data.markers), i + 1)
            ok = m.detected
            c = m.corners_px[ok].reshape(-1, 2)
            ax.scatter(c[:, 0], c[:, 1], s=1, c=np.repeat(m.t[ok], 4), cmap="viridis")
            w, h = m.size_px
            if w and h:
                ax.set_xlim(0, w)
                ax.set_ylim(h, 0)
            ax.set_aspect("equal")
            ax.set_xlabel("u, px")
            ax.set_ylabel("v, px")
            ax.set_title(
                f"{cam}: corners in {ok.sum()}/{len(ok)} images (colour: time)", fontsize=10
            )
        page.append(("markers_image", fig, "Marker corners in each camera image over time."))
        fig = Figure(figsize=(10, 2.5 * len(data.markers)), layout="constrained")
        for i, (cam, m) in enumerate(data.markers.items()):
            ax = fig.add_subplot(len(data.markers), 1, i + 1)
            _lines(ax, m.t, m.x_cam, ("x", "y", "z"), "position, m")
            miss = m.t[~m.detected]
            ax.plot(miss, np.zeros_like(miss), "k|", ms=8, label="no marker")
            ax.set_title(f"{cam}: T_{cam}_marker position (| = image without the marker)")
            ax.set_xlabel("time from the first stamp, s")
        page.append(("markers_time", fig, "The marker pose in each camera frame over time."))
    if data.wrench is not None:
        wr = data.wrench
        fig = Figure(figsize=(10, 5), layout="constrained")
        ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
        _lines(ax1, wr.t, wr.force, ("fx", "fy", "fz"), "force, N")
        _lines(ax2, wr.t, wr.torque, ("tx", "ty", "tz"), "torque, N·m")
        ax1.set_title(f"raw wrench at the sensor (frame {wr.frame}), {len(wr.t)} samples")
        ax2.set_xlabel("time from the first stamp, s")
        page.append(("wrench", fig, "The raw wrench as recorded."))
    return page


def equal_3d(ax: Any, points: np.ndarray, unit: str = "m") -> None:
    """Equal scale on the three axes (geometry drawn true to shape), labelled with the unit."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        mid, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1e-3)
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel(f"x, {unit}")
    ax.set_ylabel(f"y, {unit}")
    ax.set_zlabel(f"z, {unit}")


#: Residual name suffix -> (unit shown, scale to it, panel title).
RESIDUAL_UNITS = (
    ("_px_cam1", "px", 1.0, "reprojection RMS"),
    ("_px_cam2", "px", 1.0, "reprojection RMS"),
    ("_mm", "mm", 1.0, "pose residual"),
    ("_deg", "deg", 1.0, "pose residual"),
    ("_nm", "N·m", 1.0, "wrench residual"),
    ("_n", "N", 1.0, "wrench residual"),
    ("_kg", "kg", 1.0, "tool mass"),
    ("condition_number", "", 1.0, "gravity design matrix"),
)


def _residual_groups(residuals: dict[str, float]) -> dict[str, list[tuple[str, float]]]:
    groups: dict[str, list[tuple[str, float]]] = {}
    for name, v in residuals.items():
        unit = next((u for suffix, u, _s, _t in RESIDUAL_UNITS if name.endswith(suffix)), "?")
        label = name.replace("_px_cam", " cam").replace("_", " ")
        groups.setdefault(unit, []).append((label, float(v)))
    return groups


def _axes3d(ax: Axes, T: np.ndarray, length: float) -> None:
    for k in range(3):
        o, v = T[:, :3, 3], T[:, :3, k] * length
        ax.quiver(o[:, 0], o[:, 1], o[:, 2], v[:, 0], v[:, 1], v[:, 2], color=XYZ[k], lw=0.8)


def calibration_figures(art: Artifact) -> Page:
    """The cameras, static flange and marker poses in the world; the residuals."""
    scene = calibration_scene(art)
    fig = Figure(figsize=(12, 6), layout="constrained")
    ax = fig.add_subplot(fig.add_gridspec(1, 2)[0, 0], projection="3d")
    _axes3d(ax, scene.T_world_flange, 0.03)
    if scene.T_world_marker is not None:
        _axes3d(ax, scene.T_world_marker, 0.015)
    for cam, (T, _K, _size) in scene.cameras.items():
        p = T[:3, 3]
        z = T[:3, 2] * 0.15
        ax.scatter(*p, color=CAM_COLORS.get(cam, "k"), s=40, label=cam)
        ax.quiver(*p, *z, color=CAM_COLORS.get(cam, "k"))
    pts = [scene.T_world_flange[:, :3, 3]] + [
        T[None, :3, 3] for T, _K, _s in scene.cameras.values()
    ]
    equal_3d(ax, np.concatenate(pts))
    ax.legend(fontsize=8)
    ax.set_title("cameras (optical axis), flange and marker poses in W")
    groups = _residual_groups(dict(scene.residuals))
    sub = fig.add_gridspec(1, 2)[0, 1].subgridspec(len(groups) or 1, 1)
    for i, (unit, items) in enumerate(groups.items()):
        axr = fig.add_subplot(sub[i, 0])
        labels, values = [n for n, _ in items], [v for _, v in items]
        axr.barh(labels, values, color="tab:gray", height=0.6)
        for k, v in enumerate(values):
            axr.text(v, k, f" {v:.3g}", va="center", fontsize=7)
        axr.set_xlim(0, max(values) * 1.35 if max(values) > 0 else 1)
        axr.set_xlabel(unit or "(no unit)", fontsize=8)
        axr.tick_params(labelsize=7)
    return [
        (
            "calibration",
            fig,
            "The calibration in the world frame (equal axis scales) and its residuals, one "
            "panel per unit.",
        )
    ]


def demo_figures(art: Artifact) -> Page:
    """The fused trajectory in 3D with tool axes, each camera's estimate, the wrench."""
    d = demo_track(art)
    fig = Figure(figsize=(13, 9), layout="constrained")
    grid = fig.add_gridspec(5, 2, width_ratios=(1, 1.2))
    ax = fig.add_subplot(grid[:, 0], projection="3d")
    ax.plot(d.x[:, 0], d.x[:, 1], d.x[:, 2], "k-", lw=1, label="fused")
    step = max(1, len(d.t) // 20)
    _axes3d(ax, transform_from_pq(d.x[::step], d.quat_wxyz[::step]), 0.01)
    for cam, (_tc, xc, _q) in d.cameras.items():
        ax.scatter(xc[:, 0], xc[:, 1], xc[:, 2], s=2, color=CAM_COLORS.get(cam), label=cam)
    equal_3d(ax, d.x)
    ax.legend(fontsize=8)
    ax.set_title(f"{d.name}: T_world_flange, fused and per camera", fontsize=10)
    for i, a in enumerate("xyz"):
        axi = fig.add_subplot(grid[i, 1])
        for cam, (tc, xc, _q) in d.cameras.items():
            axi.plot(tc, xc[:, i], ".", ms=2, color=CAM_COLORS.get(cam), label=cam)
        axi.plot(d.t, d.x[:, i], "k-", lw=0.8, label="fused")
        axi.set_ylabel(f"{a}, m")
        axi.grid(alpha=0.3)
        axi.tick_params(labelbottom=False)
        if i == 0:
            axi.legend(fontsize=7, ncol=3, loc="upper right")
    axf = fig.add_subplot(grid[3, 1])
    _lines(axf, d.t, d.wrench[:, :3], ("fx", "fy", "fz"), "force, N")
    axf.tick_params(labelbottom=False)
    axt = fig.add_subplot(grid[4, 1])
    _lines(axt, d.t, d.wrench[:, 3:], ("tx", "ty", "tz"), "torque, N·m")
    axt.set_xlabel("t, s")
    return [("demo", fig, "Fused flange trajectory, each camera's own estimate, the wrench at E.")]
