"""matplotlib figures of the recording, calibration and demo kinds (same data as the views).

Figures are built with :class:`matplotlib.figure.Figure` and the Agg canvas
only: no pyplot, no global state, no display needed.
"""

from __future__ import annotations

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
            ax.set_title(f"{cam}: marker corners ({ok.sum()}/{len(ok)} images), colour = time")
        page.append(("markers_image", fig, "Marker corners in each camera image over time."))
        fig = Figure(figsize=(10, 2.5 * len(data.markers)), layout="constrained")
        for i, (cam, m) in enumerate(data.markers.items()):
            ax = fig.add_subplot(len(data.markers), 1, i + 1)
            _lines(ax, m.t, m.x_cam, ("x", "y", "z"), "m")
            miss = m.t[~m.detected]
            ax.plot(miss, np.zeros_like(miss), "k|", ms=8, label="no marker")
            ax.set_title(f"{cam}: T_{cam}_marker position (| = image without the marker)")
        ax.set_xlabel("time from the first stamp, s")
        page.append(("markers_time", fig, "The marker pose in each camera frame over time."))
    if data.wrench is not None:
        wr = data.wrench
        fig = Figure(figsize=(10, 5), layout="constrained")
        ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
        _lines(ax1, wr.t, wr.force, ("fx", "fy", "fz"), "N")
        _lines(ax2, wr.t, wr.torque, ("tx", "ty", "tz"), "N·m")
        ax1.set_title(f"raw wrench at the sensor (frame {wr.frame}), {len(wr.t)} samples")
        ax2.set_xlabel("time from the first stamp, s")
        page.append(("wrench", fig, "The raw wrench as recorded."))
    return page


def _axes3d(ax: Axes, T: np.ndarray, length: float) -> None:
    for k in range(3):
        o, v = T[:, :3, 3], T[:, :3, k] * length
        ax.quiver(o[:, 0], o[:, 1], o[:, 2], v[:, 0], v[:, 1], v[:, 2], color=XYZ[k], lw=0.8)


def calibration_figures(art: Artifact) -> Page:
    """The cameras, static flange and marker poses in the world; the residuals."""
    scene = calibration_scene(art)
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    _axes3d(ax, scene.T_world_flange, 0.03)
    if scene.T_world_marker is not None:
        _axes3d(ax, scene.T_world_marker, 0.015)
    for cam, (T, _K, _size) in scene.cameras.items():
        p = T[:3, 3]
        z = T[:3, 2] * 0.15
        ax.scatter(*p, color=CAM_COLORS.get(cam, "k"), s=40, label=cam)
        ax.quiver(*p, *z, color=CAM_COLORS.get(cam, "k"))
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("z, m")
    ax.legend(fontsize=8)
    ax.set_title("cameras (optical axis), flange and marker poses in W")
    ax2 = fig.add_subplot(1, 2, 2)
    names = list(scene.residuals)
    ax2.barh(names, [scene.residuals[n] for n in names], color="tab:gray")
    for i, n in enumerate(names):
        ax2.text(scene.residuals[n], i, f" {scene.residuals[n]:.3g}", va="center", fontsize=7)
    ax2.set_xscale("log")
    ax2.set_title("residuals (units in the names)")
    return [("calibration", fig, "The calibration in the world frame and its residuals.")]


def demo_figures(art: Artifact) -> Page:
    """The fused trajectory in 3D with tool axes, each camera's estimate, the wrench."""
    d = demo_track(art)
    fig = Figure(figsize=(12, 6), layout="constrained")
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(d.x[:, 0], d.x[:, 1], d.x[:, 2], "k-", lw=1, label="fused")
    step = max(1, len(d.t) // 20)
    _axes3d(ax, transform_from_pq(d.x[::step], d.quat_wxyz[::step]), 0.01)
    for cam, (_tc, xc, _q) in d.cameras.items():
        ax.scatter(xc[:, 0], xc[:, 1], xc[:, 2], s=2, color=CAM_COLORS.get(cam), label=cam)
    ax.legend(fontsize=8)
    ax.set_title(f"{d.name}: T_world_flange, fused and per camera")
    for i, a in enumerate("xyz"):
        axi = fig.add_subplot(5, 2, 2 * i + 2)
        for cam, (tc, xc, _q) in d.cameras.items():
            axi.plot(tc, xc[:, i], ".", ms=2, color=CAM_COLORS.get(cam), label=cam)
        axi.plot(d.t, d.x[:, i], "k-", lw=0.8, label="fused")
        axi.set_ylabel(f"{a}, m")
        axi.grid(alpha=0.3)
    axf = fig.add_subplot(5, 2, 8)
    _lines(axf, d.t, d.wrench[:, :3], ("fx", "fy", "fz"), "N")
    axt = fig.add_subplot(5, 2, 10)
    _lines(axt, d.t, d.wrench[:, 3:], ("tx", "ty", "tz"), "N·m")
    axt.set_xlabel("t, s")
    return [("demo", fig, "Fused flange trajectory, each camera's own estimate, the wrench at E.")]
