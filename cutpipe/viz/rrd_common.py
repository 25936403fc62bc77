"""Column-wise logging helpers shared by the rerun views of every kind.

Long series always go through :func:`rerun.RecordingStream.send_columns` (one
call per entity, not one per sample): a 60 s demo is written in milliseconds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from cutpipe.core.frames import quat_xyzw_from_wxyz

__all__ = [
    "CAMERA_COLORS",
    "TIMELINE",
    "axes_arrows",
    "color",
    "send_poses",
    "send_scalars",
    "series_style",
]

Array = NDArray[np.float64]

#: The one timeline of every view: seconds from the start of the artifact's data.
TIMELINE = "time"

CAMERA_COLORS = {"cam1": (230, 120, 30), "cam2": (40, 120, 220)}
_PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
XYZ_COLORS = ((220, 50, 50), (50, 180, 50), (50, 90, 220))


def color(i: int) -> tuple[int, int, int]:
    """The i-th colour of a tab10-like palette (demos, GMM components)."""
    return _PALETTE[i % len(_PALETTE)]


def series_style(
    rec: rr.RecordingStream,
    path: str,
    names: Sequence[str],
    colors: Sequence[tuple[int, int, int]] | None = None,
    width: float = 1.5,
) -> None:
    """Static names, colours and width of the lines of a scalar entity."""
    cols = list(colors) if colors is not None else [XYZ_COLORS[i % 3] for i in range(len(names))]
    rec.log(
        path,
        rr.SeriesLines(names=list(names), colors=cols[: len(names)], widths=[width] * len(names)),
        static=True,
    )


def send_scalars(
    rec: rr.RecordingStream,
    path: str,
    t: Array,
    values: Array,
    names: Sequence[str] | None = None,
    colors: Sequence[tuple[int, int, int]] | None = None,
) -> None:
    """A (multi-line) time series: ``values`` shape (n,) or (n, k) over ``t`` (n,) s."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]
    if names is not None:
        series_style(rec, path, names, colors)
    rec.send_columns(
        path,
        indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=np.float64))],
        columns=rr.Scalars.columns(scalars=v),
    )


def send_poses(
    rec: rr.RecordingStream, path: str, t: Array, x: Array, quat_wxyz: Array, axis_m: float
) -> None:
    """A moving frame: ``x`` (n, 3) m and ``quat_wxyz`` (n, 4) over ``t`` (n,) s, with axes."""
    rec.log(path, rr.TransformAxes3D(axis_m), static=True)
    rec.send_columns(
        path,
        indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=np.float64))],
        columns=rr.Transform3D.columns(translation=x, quaternion=quat_xyzw_from_wxyz(quat_wxyz)),
    )


def axes_arrows(T: Array, length: float) -> tuple[Array, Array, NDArray[np.uint8]]:
    """Arrows of the x, y, z axes of frames ``T`` (n, 4, 4): origins, vectors, RGB colours."""
    T = np.asarray(T, dtype=np.float64).reshape(-1, 4, 4)
    origins = np.repeat(T[:, :3, 3], 3, axis=0)
    vectors = np.swapaxes(T[:, :3, :3], 1, 2).reshape(-1, 3) * length
    colors = np.tile(np.asarray(XYZ_COLORS, dtype=np.uint8), (len(T), 1))
    return origins, vectors, colors
