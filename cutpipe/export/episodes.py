"""A demo resampled to the dataset's frame rate: the frames of one LeRobot episode (pure).

Frame ``k`` of an episode is at ``t_k = t0 + round(k · 10⁹ / fps)`` ns on the
recording clock (``t0`` the demo's first sample), for every ``t_k`` not past
the demo's last sample. Position and wrench are interpolated linearly, the
orientation by slerp; at a demo sample time the sample itself is taken, so an
export at the demo's own rate (50 Hz by default) carries its values unchanged.

``observation.state`` is ``x y z qw qx qy qz fx fy fz tx ty tz``: the fused
flange pose ``T_world_flange`` (m, unit quaternion, sign continuous) and the
compensated wrench at the flange (N, N·m). ``action`` is the *next frame's*
pose ``x y z qw qx qy qz`` — the pose target a policy commands one frame ahead;
the last frame repeats its own pose (the demo ends at rest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.core.frames import quat_slerp
from cutpipe.export.errors import ExportError

__all__ = [
    "ACTION_NAMES",
    "PHASE",
    "POSE",
    "STATE_NAMES",
    "WRENCH",
    "Episode",
    "data_table",
    "phase_segments",
    "resample_demo",
    "sample_times",
]

Array = NDArray[np.float64]
POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")
WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")
STATE_NAMES = (*POSE, *WRENCH)
ACTION_NAMES = POSE
#: The column a demo table may carry with its phase label per sample.
PHASE = "phase"


@dataclass(frozen=True, eq=False)
class Episode:
    """One demo on the dataset's frame grid.

    Attributes
    ----------
    name : str
        The demo's name (its recording's stem).
    t_ns : array, shape (n,), int64 ns
        The frame times on the recording clock.
    state : array, shape (n, 13)
        ``observation.state`` (see the module docstring).
    action : array, shape (n, 7)
        ``action``: the next frame's pose, the last frame's own.
    phase : tuple of str, or None
        The phase label of each frame (that of the demo sample at or before
        it), when the demo table has a ``phase`` column.
    """

    name: str
    t_ns: NDArray[np.int64]
    state: Array
    action: Array
    phase: tuple[str, ...] | None

    @property
    def length(self) -> int:
        return len(self.t_ns)


def sample_times(t0_ns: int, t1_ns: int, fps: int) -> NDArray[np.int64]:
    """``t0 + round(k · 10⁹ / fps)`` ns for ``k = 0, 1, ...`` while not past ``t1_ns``."""
    span = int(t1_ns) - int(t0_ns)
    k = np.arange(span * fps // 10**9 + 2, dtype=np.int64)
    t = int(t0_ns) + (k * 10**9 + fps // 2) // fps
    return t[t <= t1_ns]


def _col(table: pa.Table, name: str) -> NDArray[np.float64]:
    return np.asarray(table.column(name).to_numpy(), dtype=np.float64)


def resample_demo(demo: pa.Table, fps: int, name: str) -> Episode:
    """The frames of one episode from a ``demo`` table (``schemas/demo.v1.json``).

    Parameters
    ----------
    demo : pyarrow.Table
        ``t_ns``, ``x y z qw qx qy qz`` and ``fx fy fz tx ty tz``; optionally ``phase``.
    fps : int
        Frame rate, Hz.
    name : str
        For messages and the episode.

    Raises
    ------
    ExportError
        Fewer than 2 frames at ``fps`` (LeRobot cannot compute the statistics of one).
    """
    t_src = np.asarray(demo.column("t_ns").to_numpy(), dtype=np.int64)
    if len(t_src) == 0:
        raise ExportError(f"demo {name}: the demo table is empty")
    t = sample_times(int(t_src[0]), int(t_src[-1]), fps)
    if len(t) < 2:
        raise ExportError(
            f"demo {name}: {(t_src[-1] - t_src[0]) * 1e-9:.3f} s gives {len(t)} frame at "
            f"--fps {fps}; an episode needs at least 2"
        )
    rel_src = (t_src - t_src[0]).astype(np.float64)
    rel = (t - t_src[0]).astype(np.float64)
    linear = [np.interp(rel, rel_src, _col(demo, c)) for c in ("x", "y", "z", *WRENCH)]
    quat = quat_slerp(
        rel_src, np.column_stack([_col(demo, c) for c in ("qw", "qx", "qy", "qz")]), rel
    )
    state = np.column_stack([*linear[:3], quat, *linear[3:]])
    action = np.vstack([state[1:, :7], state[-1:, :7]])
    phase = None
    if PHASE in demo.column_names:
        labels = [str(v) for v in demo.column(PHASE).to_pylist()]
        before = np.searchsorted(t_src, t, side="right") - 1
        phase = tuple(labels[i] for i in before)
    return Episode(name, t, state, action, phase)


def phase_segments(phase: tuple[str, ...] | None) -> list[dict[str, object]] | None:
    """Runs of equal labels: ``[{"phase", "from_frame", "to_frame"}]``, ``to_frame`` exclusive."""
    if phase is None:
        return None
    out: list[dict[str, object]] = []
    start = 0
    for k in range(1, len(phase) + 1):
        if k == len(phase) or phase[k] != phase[start]:
            out.append({"phase": phase[start], "from_frame": start, "to_frame": k})
            start = k
    return out


def _fixed(values: Array) -> pa.FixedSizeListArray:
    flat = pa.array(np.ascontiguousarray(values, dtype=np.float32).reshape(-1), pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, values.shape[1])


def data_table(episodes: list[Episode], fps: int, first_episode: int, first_index: int) -> pa.Table:
    """The rows of ``data/chunk-*/file-*.parquet`` for consecutive episodes.

    ``timestamp`` is ``frame_index / fps`` (float32 s from the episode's start,
    as LeRobot's recorder writes it); ``index`` runs over the whole dataset.
    """
    lengths = [e.length for e in episodes]
    n = sum(lengths)
    frame_index = np.concatenate([np.arange(k, dtype=np.int64) for k in lengths])
    return pa.table(
        {
            "observation.state": _fixed(np.vstack([e.state for e in episodes])),
            "action": _fixed(np.vstack([e.action for e in episodes])),
            "timestamp": pa.array((frame_index / fps).astype(np.float32), pa.float32()),
            "frame_index": pa.array(frame_index, pa.int64()),
            "episode_index": pa.array(
                np.repeat(np.arange(len(episodes), dtype=np.int64) + first_episode, lengths),
                pa.int64(),
            ),
            "index": pa.array(np.arange(n, dtype=np.int64) + first_index, pa.int64()),
            "task_index": pa.array(np.zeros(n, dtype=np.int64), pa.int64()),
        }
    )
