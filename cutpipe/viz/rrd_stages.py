"""rerun views of the recording, calibration and demo kinds.

Each ``log_<kind>(rec, art, root)`` logs the artifact under the entity
``root`` and returns the blueprint container that lays out its views.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.core.frames import pq_from_transform, quat_xyzw_from_wxyz, transform_from_pq
from cutpipe.viz.data import calibration_scene, demo_track, recording_data
from cutpipe.viz.rrd_common import (
    CAMERA_COLORS,
    TIMELINE,
    axes_arrows,
    send_poses,
    send_scalars,
)
from cutpipe.viz.rrd_phases import log_phases

__all__ = ["log_calibration", "log_demo", "log_recording"]

FORCE_NAMES = ("fx", "fy", "fz")
TORQUE_NAMES = ("tx", "ty", "tz")


def _world(rec: rr.RecordingStream, root: str) -> str:
    world = f"{root}/world"
    rec.log(world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    return world


def log_recording(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """Marker observations per camera over time (corners in the image, position in the
    camera frame, reprojection error) and the raw wrench at the sensor."""
    data = recording_data(art)
    image_views: list[rrb.View] = []
    series: list[rrb.View] = []
    for cam, m in data.markers.items():
        base = f"{root}/markers/{cam}"
        ok = m.detected & np.all(np.isfinite(m.corners_px), axis=(1, 2))
        if ok.any():
            strips = np.concatenate([m.corners_px[ok], m.corners_px[ok][:, :1]], axis=1)
            rec.send_columns(
                f"{base}/image/corners",
                indexes=[rr.TimeColumn(TIMELINE, duration=m.t[ok])],
                columns=rr.LineStrips2D.columns(strips=strips).partition(np.ones(int(ok.sum()))),
            )
            rec.log(
                f"{base}/image/corners",
                rr.LineStrips2D.from_fields(colors=CAMERA_COLORS.get(cam)),
                static=True,
            )
            w, h = m.size_px
            if w and h:
                rec.log(
                    f"{base}/image/frame",
                    rr.Boxes2D(mins=[0, 0], sizes=[w, h], colors=[(128, 128, 128)]),
                    static=True,
                )
            send_scalars(rec, f"{base}/x_cam", m.t[ok], m.x_cam[ok], ("x", "y", "z"))
            send_scalars(rec, f"{base}/reproj_px", m.t[ok], m.reproj_px[ok], ("reproj px",))
        send_scalars(rec, f"{base}/detected", m.t, m.detected.astype(np.float64), ("detected",))
        image_views.append(rrb.Spatial2DView(origin=f"{base}/image", name=f"{cam} marker corners"))
        series.append(
            rrb.TimeSeriesView(origin=base, name=f"{cam}: T_{cam}_marker position, detections")
        )
    if data.wrench is not None:
        wr = data.wrench
        send_scalars(rec, f"{root}/wrench/force", wr.t, wr.force, FORCE_NAMES)
        send_scalars(rec, f"{root}/wrench/torque", wr.t, wr.torque, TORQUE_NAMES)
        series.append(rrb.TimeSeriesView(origin=f"{root}/wrench/force", name="raw force (S), N"))
        series.append(
            rrb.TimeSeriesView(origin=f"{root}/wrench/torque", name="raw torque (S), N·m")
        )
    top: list[rrb.View] = list(image_views)
    if data.flange_T is not None and data.flange_t is not None:
        world = _world(rec, root)
        x, q = pq_from_transform(data.flange_T)
        rec.log(f"{world}/flange_path", rr.LineStrips3D([x]), static=True)
        send_poses(rec, f"{world}/flange", data.flange_t, x, q, 0.05)
        top.append(rrb.Spatial3DView(origin=world, name="T_world_flange"))
    rows: list[rrb.Container | rrb.View] = []
    if top:
        rows.append(rrb.Horizontal(*top))
    if series:
        rows.append(rrb.Grid(*series))
    return rrb.Vertical(*rows, name=f"recording {art.path.name}")


def log_calibration(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """Both cameras as pinholes in the world, the static flange and marker poses, residuals."""
    scene = calibration_scene(art)
    world = _world(rec, root)
    for cam, (T, K, (w, h)) in scene.cameras.items():
        x, q = pq_from_transform(T)
        rec.log(
            f"{world}/{cam}",
            rr.Transform3D(translation=x, quaternion=rr.Quaternion(xyzw=quat_xyzw_from_wxyz(q))),
            rr.TransformAxes3D(0.05),
            static=True,
        )
        rec.log(
            f"{world}/{cam}/image",
            rr.Pinhole(
                image_from_camera=K,
                resolution=[w or 2 * K[0, 2], h or 2 * K[1, 2]],
                camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=0.15,
                color=CAMERA_COLORS.get(cam),
            ),
            static=True,
        )
    o, v, c = axes_arrows(scene.T_world_flange, 0.03)
    rec.log(f"{world}/flange_poses", rr.Arrows3D(origins=o, vectors=v, colors=c), static=True)
    rec.log(
        f"{world}/flange_positions",
        rr.Points3D(scene.T_world_flange[:, :3, 3], radii=0.004, colors=[(30, 30, 30)]),
        static=True,
    )
    if scene.T_world_marker is not None:
        o, v, c = axes_arrows(scene.T_world_marker, 0.02)
        rec.log(f"{world}/marker_poses", rr.Arrows3D(origins=o, vectors=v, colors=c), static=True)
    lines = ["| residual | value |", "|---|---|"]
    lines += [f"| {k} | {v:.4g} |" for k, v in scene.residuals.items()]
    used = sum(1 for w in scene.windows if w.get("used"))
    lines += ["", f"static windows: {len(scene.windows)}, used: {used}"]
    rejected = [
        f"- window {i}: {w['reason']}" for i, w in enumerate(scene.windows) if not w["used"]
    ]
    lines += rejected
    rec.log(
        f"{root}/residuals",
        rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    return rrb.Horizontal(
        rrb.Spatial3DView(origin=world, name="cameras, flange and marker poses (W)"),
        rrb.TextDocumentView(origin=f"{root}/residuals", name="residuals"),
        column_shares=[3, 1],
        name=f"calibration {art.path.name}",
    )


def log_demo(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """The fused flange trajectory with tool axes, each camera's own estimate, the wrench."""
    d = demo_track(art)
    world = _world(rec, root)
    rec.log(f"{world}/fused_path", rr.LineStrips3D([d.x], colors=[(20, 20, 20)]), static=True)
    send_poses(rec, f"{world}/flange", d.t, d.x, d.quat_wxyz, 0.03)
    step = max(1, len(d.t) // 25)
    o, v, c = axes_arrows(transform_from_pq(d.x[::step], d.quat_wxyz[::step]), 0.015)
    rec.log(f"{world}/tool_axes", rr.Arrows3D(origins=o, vectors=v, colors=c), static=True)
    for cam, (tc, xc, _qc) in d.cameras.items():
        col = CAMERA_COLORS.get(cam, (128, 128, 128))
        rec.log(f"{world}/{cam}_estimate", rr.Points3D(xc, radii=0.0015, colors=[col]), static=True)
        for i, axis in enumerate("xyz"):
            send_scalars(
                rec, f"{root}/position/{axis}/{cam}", tc, xc[:, i], (f"{axis} {cam}",), [col]
            )
    for i, axis in enumerate("xyz"):
        send_scalars(
            rec, f"{root}/position/{axis}/fused", d.t, d.x[:, i], (f"{axis} fused",), [(20, 20, 20)]
        )
    send_scalars(rec, f"{root}/wrench/force", d.t, d.wrench[:, :3], FORCE_NAMES)
    send_scalars(rec, f"{root}/wrench/torque", d.t, d.wrench[:, 3:], TORQUE_NAMES)
    send_scalars(rec, f"{root}/std/pos_mm", d.t, d.std[:, 0] * 1e3, ("position std mm",))
    phases = log_phases(rec, art, root)
    return rrb.Horizontal(
        rrb.Spatial3DView(origin=world, name=f"{d.name}: fused flange and cameras (W)"),
        rrb.Vertical(
            rrb.Horizontal(
                *(
                    rrb.TimeSeriesView(origin=f"{root}/position/{a}", name=f"{a} (W), m")
                    for a in "xyz"
                )
            ),
            rrb.TimeSeriesView(origin=f"{root}/wrench/force", name="force (E, compensated), N"),
            rrb.TimeSeriesView(origin=f"{root}/wrench/torque", name="torque (E), N·m"),
            rrb.TimeSeriesView(origin=f"{root}/std", name="fused position std, mm"),
            *([phases] if phases is not None else []),
        ),
        column_shares=[1, 1],
        name=f"demo {d.name}",
    )
