"""The arm damping (``/human/arm_damping``) onto the demo grid, and warped like the demo."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.align.dtw import warp_series

__all__ = ["resample_damping", "warp_damping"]

AXES = ("dx", "dy", "dz")


def resample_damping(
    table: pa.Table, grid_ns: NDArray[np.int64], t: NDArray[np.float64]
) -> pa.Table:
    """Linear interpolation of the recording's damping at the demo's stamps (held at the ends)."""
    t_ns = table.column("t_ns").to_numpy().astype(np.float64)
    cols = {
        a: np.interp(grid_ns.astype(np.float64), t_ns, table.column(a).to_numpy()) for a in AXES
    }
    return pa.table({"t": t, **cols})


def warp_damping(
    tables: Sequence[pa.Table], names: Sequence[str], j_of_i: Sequence[NDArray[np.float64]]
) -> pa.Table:
    """Each demo's damping sampled at its DTW indices ``j_of_i`` (as its pose and wrench)."""
    parts = []
    for table, name, j in zip(tables, names, j_of_i, strict=True):
        w = warp_series({a: table.column(a).to_numpy().astype(np.float64) for a in AXES}, j)
        parts.append(
            pa.table({"demo": [name] * len(j), "k": np.arange(len(j), dtype=np.int32), **w})
        )
    return pa.concat_tables(parts)
