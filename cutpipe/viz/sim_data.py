"""The simulation artifact's traces, grouped per controller and plate offset."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact

__all__ = ["SimRun", "simulation_runs"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SimRun:
    """One run: ``t`` (n,) s, flange and desired positions (n, 3) m, wrench at E (n, 6)."""

    controller: str
    offset_m: float
    t: Array
    x: Array
    x_d: Array
    wrench: Array

    @property
    def label(self) -> str:
        return f"{self.controller} {self.offset_m * 1e3:+.0f} mm"


def simulation_runs(art: Artifact) -> list[SimRun]:
    """Every run of a ``simulation`` artifact, sorted by controller and offset."""
    tr = art.table("traces").to_pydict()
    ctrl = np.asarray(tr["controller"])
    off = np.asarray(tr["offset_m"], dtype=np.float64)
    cols = {
        k: np.asarray(v, dtype=np.float64)
        for k, v in tr.items()
        if k not in ("controller", "offset_m")
    }
    runs = []
    for c in sorted(set(ctrl)):
        for o in sorted(set(off[ctrl == c])):
            sel = (ctrl == c) & (off == o)
            runs.append(
                SimRun(
                    controller=str(c),
                    offset_m=float(o),
                    t=cols["t"][sel],
                    x=np.column_stack([cols[a][sel] for a in "xyz"]),
                    x_d=np.column_stack([cols[f"{a}_d"][sel] for a in "xyz"]),
                    wrench=np.column_stack(
                        [cols[a][sel] for a in ("fx", "fy", "fz", "tx", "ty", "tz")]
                    ),
                )
            )
    return runs
