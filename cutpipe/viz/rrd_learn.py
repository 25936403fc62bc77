"""rerun views of the aligned_set and skill kinds (see :mod:`cutpipe.viz.rrd_stages`)."""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.viz.learn_data import Curves, aligned_data, skill_data
from cutpipe.viz.rrd_common import color, send_scalars
from cutpipe.viz.rrd_phases import log_phases

__all__ = ["log_aligned_set", "log_skill"]

#: The channels drawn for demos: (label, column of x or of the wrench, unit).
CHANNELS = (
    ("x", "x", 0),
    ("y", "x", 1),
    ("z", "x", 2),
    ("fx", "w", 0),
    ("fy", "w", 1),
    ("fz", "w", 2),
)
REF_COLOR = (0, 0, 0)
ROLL_COLOR = (220, 0, 120)


def _curves(rec: rr.RecordingStream, base: str, c: Curves) -> None:
    for i, name in enumerate(c.names):
        for label, src, j in CHANNELS:
            v = c.x[i][:, j] if src == "x" else c.wrench[i][:, j]
            send_scalars(rec, f"{base}/{label}/{name}", c.t[i], v, (name,), [color(i)])


def log_aligned_set(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """All demos overlaid in 3D, and each channel before and after DTW; the warping paths."""
    data = aligned_data(art)
    world = f"{root}/world"
    rec.log(world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for i, name in enumerate(data.after.names):
        rec.log(
            f"{world}/{name}", rr.LineStrips3D([data.after.x[i]], colors=[color(i)]), static=True
        )
    _curves(rec, f"{root}/after", data.after)
    if data.before is not None:
        _curves(rec, f"{root}/before", data.before)
    for i, (name, ij) in enumerate(sorted(data.paths.items())):
        rec.log(
            f"{root}/paths/{name}",
            rr.LineStrips2D([ij[:, ::-1].astype(np.float64)], colors=[color(i)], labels=[name]),
            static=True,
        )
    cols: list[rrb.Horizontal | rrb.View] = []
    for label in ("z", "fz", "y"):
        views = [rrb.TimeSeriesView(origin=f"{root}/after/{label}", name=f"{label} after DTW")]
        if data.before is not None:
            views.insert(
                0,
                rrb.TimeSeriesView(
                    origin=f"{root}/before/{label}", name=f"{label} before (own time)"
                ),
            )
        cols.append(rrb.Horizontal(*views))
    phases = log_phases(rec, art, root)
    if phases is not None:
        cols.append(phases)
    side: list[rrb.View] = [rrb.Spatial3DView(origin=world, name="aligned demos (W)")]
    if data.paths:
        side.append(
            rrb.Spatial2DView(
                origin=f"{root}/paths", name=f"DTW paths (j on demo vs i on {data.reference})"
            )
        )
    return rrb.Horizontal(
        rrb.Vertical(*side),
        rrb.Vertical(*cols),
        column_shares=[1, 2],
        name=f"aligned_set {art.path.name}",
    )


def log_skill(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """Fig. 3 (GMM over (t, z1) with the GMR curve), Fig. 6 (reference vs demos: position,
    orientation, wrench) and the DMP rollout against the reference."""
    s = skill_data(art)
    gmm = f"{root}/fig3_gmm"
    # y up in the 2D view: draw -z1 (the view's y axis points down).
    flip = np.array([1.0, -1.0])
    rec.log(
        f"{gmm}/components",
        rr.LineStrips2D(
            list(s.gmm_outlines * flip),
            colors=[color(k) for k in range(len(s.gmm_outlines))],
            labels=[f"k={k}" for k in range(len(s.gmm_outlines))],
        ),
        static=True,
    )
    rec.log(f"{gmm}/means", rr.Points2D(s.gmm_means[:, :2] * flip, radii=0.03), static=True)
    if s.demo_z is not None and s.demos is not None:
        rec.log(
            f"{gmm}/demos",
            rr.LineStrips2D(
                [
                    np.column_stack([s.demos.t[i], -s.demo_z[i, :, 0]])
                    for i in range(len(s.demos.t))
                ],
                colors=[(150, 150, 150)],
            ),
            static=True,
        )
    rec.log(
        f"{gmm}/gmr",
        rr.LineStrips2D(
            [np.column_stack([s.gmr_t, -s.gmr_z[:, 0]])],
            colors=[REF_COLOR],
            radii=0.02,
            labels=["GMR"],
        ),
        static=True,
    )

    fig6 = f"{root}/fig6"
    ref_r, roll_r = s.ref_r, s.roll_r
    chans = [
        ("x", s.ref_x[:, 0], s.roll_x[:, 0]),
        ("y", s.ref_x[:, 1], s.roll_x[:, 1]),
        ("z", s.ref_x[:, 2], s.roll_x[:, 2]),
    ]
    chans += [(f"r{a}", ref_r[:, i], roll_r[:, i]) for i, a in enumerate("xyz")]
    chans += [
        (f, s.ref_wrench[:, i], s.roll_wrench[:, i])
        for i, f in enumerate(("fx", "fy", "fz", "tx", "ty", "tz"))
    ]
    demo_r = s.demo_r
    for ci, (label, ref, roll) in enumerate(chans):
        base = f"{fig6}/{label}"
        send_scalars(rec, f"{base}/reference", s.ref_t, ref, ("reference",), [REF_COLOR])
        send_scalars(rec, f"{base}/dmp_rollout", s.roll_t, roll, ("DMP rollout",), [ROLL_COLOR])
        if s.demos is None:
            continue
        for i, name in enumerate(s.demos.names):
            if ci < 3:
                v = s.demos.x[i][:, ci]
            elif ci < 6:
                v = demo_r[i][:, ci - 3]
            else:
                v = s.demos.wrench[i][:, ci - 6]
            send_scalars(rec, f"{base}/{name}", s.demos.t[i], v, (name,), [(170, 170, 170)])
    world = f"{root}/world"
    rec.log(world, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(f"{world}/reference", rr.LineStrips3D([s.ref_x], colors=[REF_COLOR]), static=True)
    rec.log(f"{world}/dmp_rollout", rr.LineStrips3D([s.roll_x], colors=[ROLL_COLOR]), static=True)
    if s.demos is not None:
        rec.log(
            f"{world}/demos",
            rr.LineStrips3D(list(s.demos.x), colors=[(170, 170, 170)]),
            static=True,
        )

    def grid(labels: tuple[str, ...], unit: str) -> rrb.Grid:
        return rrb.Grid(
            *(rrb.TimeSeriesView(origin=f"{fig6}/{lab}", name=f"{lab} {unit}") for lab in labels)
        )

    return rrb.Tabs(
        rrb.Horizontal(
            rrb.Spatial2DView(origin=gmm, name="Fig. 3: GMM over (t [s], -z1) and GMR"),
            rrb.Spatial3DView(origin=world, name="reference, DMP rollout, demos (W)"),
            name="GMM-GMR and rollout",
        ),
        rrb.Vertical(
            grid(("x", "y", "z"), "m"), grid(("rx", "ry", "rz"), "rad"), name="Fig. 6: pose"
        ),
        rrb.Vertical(
            grid(("fx", "fy", "fz"), "N"), grid(("tx", "ty", "tz"), "N·m"), name="Fig. 6: wrench"
        ),
        name=f"skill {art.path.name}",
    )
