"""The phases (approach-penetrate 1, cut 2, leave 3) of a ``demo`` or ``aligned_set`` view."""

from __future__ import annotations

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from cutpipe.core.artifacts import Artifact
from cutpipe.viz.rrd_common import color, send_scalars

__all__ = ["log_phases"]


def log_phases(rec: rr.RecordingStream, art: Artifact, root: str) -> rrb.View | None:
    """A step series of the phase of every demo over its time axis; None without phases."""
    if not art.has_table("phases"):
        return None
    rows = art.table("phases").to_pylist()
    names = sorted({str(r["demo"]) for r in rows})
    for i, name in enumerate(names):
        t, ph = [], []
        for r in sorted((r for r in rows if r["demo"] == name), key=lambda r: r["phase"]):
            t += [float(r["t_start"]), float(r["t_end"])]
            ph += [float(r["phase"])] * 2
        send_scalars(
            rec, f"{root}/phases/{name}", np.array(t), np.array(ph), (f"phase {name}",), [color(i)]
        )
    return rrb.TimeSeriesView(
        origin=f"{root}/phases", name="phase: 1 approach-penetrate, 2 cut, 3 leave"
    )
