"""The rerun view of a ``simulation`` artifact: force curves per plate offset."""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.viz.rrd_common import send_scalars
from cutpipe.viz.rrd_vic import log_vic
from cutpipe.viz.sim_data import simulation_runs

__all__ = ["log_simulation"]


def log_simulation(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.Container:
    """fz and |F| over time for every controller and offset, and the tracking error; the
    variable-impedance trials (:mod:`cutpipe.viz.rrd_vic`) beside them."""
    runs = simulation_runs(art) if art.table("traces").num_rows else []
    controllers = sorted({r.controller for r in runs})
    for r in runs:
        name = f"{r.offset_m * 1e3:.0f}mm"  # no "+": rerun would escape it in the path
        send_scalars(rec, f"{root}/{r.controller}/fz/{name}", r.t, r.wrench[:, 2], (r.label,))
        err_mm = 1e3 * ((r.x - r.x_d) ** 2).sum(axis=1) ** 0.5
        send_scalars(rec, f"{root}/{r.controller}/track/{name}", r.t, err_mm, (r.label,))
    vic = log_vic(rec, art, root)
    columns: list[rrb.Container] = [
        rrb.Vertical(
            rrb.TimeSeriesView(origin=f"{root}/{c}/fz", name=f"{c}: fz at E per offset, N"),
            rrb.TimeSeriesView(origin=f"{root}/{c}/track", name=f"{c}: tracking error, mm"),
        )
        for c in controllers
    ]
    if vic:
        columns.append(rrb.Vertical(*vic, name="variable impedance"))
    return rrb.Horizontal(*columns, name=f"simulation {art.path.name}")
