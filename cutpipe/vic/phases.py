"""Phases of a cutting demo after Wu & Billard (their Fig. 2), from speed and contact force.

1. approach–penetrate: from the start until the blade is in the tissue and
   moves along the cut;
2. cut: in contact, the velocity along the cut direction dominating;
3. leave: from the first sample after the cut where the contact ends or the
   motion turns to a lift (upward speed above the speed along the cut).

Rules, on velocities from positions (``numpy.gradient``) smoothed by a moving
mean of ``smooth_s``: contact is ``|F| > contact_force_n``; the contact run is
the longest one (gaps shorter than ``smooth_s`` bridged); the cut direction
``u`` is the horizontal direction from the run's first to its last position.
With the depth ``d = z(run start) − z`` and its largest value ``d_max`` in
the run, the cut starts at the first sample of the run where the blade is
down (``d ≥ depth_fraction d_max``) and moves along the cut (``v·u > 0.2
max(v·u)``); it ends at the first later sample where the contact ends or
the blade rises above ``(depth_fraction − 0.25) d_max`` (a hysteresis
against tremor). The start then moves on to the onset of the slice, the first
sample of the run of ``v·u ≥ 5 %`` of its peak that holds the peak: the press
(the blade at rest in the tissue before it slices) ends approach–penetrate.
Depth and not the velocity's direction decides, because the flange (not the
blade point) is tracked and a change of the knife's pitch moves it sideways.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.vic.errors import VicError

__all__ = [
    "PhaseParams",
    "Phases",
    "phase_labels",
    "phases_table",
    "read_phases",
    "segment_phases",
    "warp_phases",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PhaseParams:
    """Thresholds of the segmentation.

    Attributes
    ----------
    contact_force_n : float, N
        ``|F|`` above which the blade is in contact.
    min_contact_s : float, s
        Shortest contact run that counts as a cut.
    smooth_s : float, s
        Moving-mean window of the velocity; also the longest contact gap bridged.
    min_phase_samples : int
        Fewest samples a phase may have.
    depth_fraction : float
        Share of the run's largest depth that counts as "down" (see the module).
    """

    contact_force_n: float = 1.0
    min_contact_s: float = 0.2
    smooth_s: float = 0.1
    min_phase_samples: int = 5
    depth_fraction: float = 0.75


@dataclass(frozen=True)
class Phases:
    """Boundaries of one demo: phase 1 = [0, cut_start), 2 = [cut_start, cut_end), 3 = [cut_end, n).

    Attributes
    ----------
    cut_start, cut_end, n : int
        Sample indices (``cut_end`` exclusive) and the demo's length.
    cut_dir_world : array, shape (3,)
        Unit horizontal direction of the cut in W.
    """

    cut_start: int
    cut_end: int
    n: int
    cut_dir_world: Array

    def bounds(self) -> list[tuple[int, int, int]]:
        """``(phase, k_start, k_end)`` of the three phases, ``k_end`` exclusive."""
        return [
            (1, 0, self.cut_start),
            (2, self.cut_start, self.cut_end),
            (3, self.cut_end, self.n),
        ]


def phase_labels(phases: Phases) -> NDArray[np.int8]:
    """The phase (1, 2, 3) of every sample, shape (n,)."""
    out = np.full(phases.n, 3, dtype=np.int8)
    out[: phases.cut_end] = 2
    out[: phases.cut_start] = 1
    return out


def _smooth(v: Array, n: int) -> Array:
    if n <= 1:
        return v
    kernel = np.ones(n) / n
    out: Array = np.column_stack(
        [
            np.convolve(np.pad(c, (n // 2, n - 1 - n // 2), mode="edge"), kernel, "valid")
            for c in v.T
        ]
    )
    return out


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _slice_onset(along: Array, start: int, end: int) -> int:
    """The first sample of the motion along the cut that holds its fastest sample.

    Walking back from the peak of ``along`` in ``[start, end)`` while it stays
    above 5 % of the peak: the press (the blade at rest in the tissue before it
    slices) stays in phase 1, the end of approach–penetrate, and phase 2 starts
    where the slice starts moving.
    """
    peak = start + int(np.argmax(along[start:end]))
    k = peak
    while k > start and along[k - 1] >= 0.05 * along[peak]:
        k -= 1
    return k


def segment_phases(
    t: Array, x_world: Array, force: Array, params: PhaseParams, name: str
) -> Phases:
    """Split a demo into approach–penetrate, cut and leave.

    Parameters
    ----------
    t : array, shape (n,), s
    x_world : array, shape (n, 3), m
    force : array, shape (n, 3), N (any frame: only its norm is used)
    params : PhaseParams
    name : str
        The demo, for the messages.

    Raises
    ------
    VicError
        No contact run (no phase 2), or a phase shorter than ``min_phase_samples``.
    """
    n = len(t)
    if n < 3 * params.min_phase_samples:
        raise VicError(f"demo {name}: {n} samples, too few to split into three phases")
    dt = float(np.median(np.diff(t)))
    w = max(1, int(round(params.smooth_s / dt)))
    contact = np.linalg.norm(force, axis=1) > params.contact_force_n
    for a, b in _runs(~contact):  # bridge short gaps
        if a > 0 and b < n and b - a < w:
            contact[a:b] = True
    runs = [(a, b) for a, b in _runs(contact) if (b - a) * dt >= params.min_contact_s]
    if not runs:
        peak = float(np.linalg.norm(force, axis=1).max()) if n else 0.0
        raise VicError(
            f"demo {name}: no contact (|F| peaks at {peak:.2f} N, never above "
            f"contact_force_n = {params.contact_force_n:g} N for {params.min_contact_s:g} s): "
            "no cut phase; give demos that cut, or lower [vic] contact_force_n"
        )
    a, b = max(runs, key=lambda r: r[1] - r[0])
    d = x_world[b - 1, :2] - x_world[a, :2]
    if np.linalg.norm(d) < 1e-6:
        raise VicError(f"demo {name}: no horizontal motion while in contact: no cut phase")
    u = np.array([d[0], d[1], 0.0]) / np.linalg.norm(d)
    v = _smooth(np.gradient(x_world, t, axis=0), w)
    along = v @ u
    depth = x_world[a, 2] - x_world[:, 2]
    down = depth >= params.depth_fraction * float(depth[a:b].max())
    cutting = down & (along > 0.2 * float(along[a:b].max()))
    idx = np.flatnonzero(cutting[a:b])
    if not idx.size:
        raise VicError(f"demo {name}: no motion along the cut while in contact: no cut phase")
    start = a + int(idx[0])
    still = depth >= (params.depth_fraction - 0.25) * float(depth[a:b].max())
    later = np.flatnonzero(~(contact[start:] & still[start:]))
    end = start + int(later[0]) if later.size else n
    start = _slice_onset(along, start, end)
    m = params.min_phase_samples
    for phase, length in ((1, start), (2, end - start), (3, n - end)):
        if length < m:
            raise VicError(
                f"demo {name}: phase {phase} has {length} samples, fewer than "
                f"min_phase_samples = {m}; too short to fit a DS"
            )
    return Phases(start, end, n, u)


def phases_table(name: str, t: Array, phases: Phases) -> pa.Table:
    """The rows of a ``phases`` table (see :mod:`cutpipe.core.kinds`) for one demo."""
    rows = phases.bounds()
    return pa.table(
        {
            "demo": [name] * 3,
            "phase": pa.array([p for p, _, _ in rows], pa.int8()),
            "k_start": pa.array([a for _, a, _ in rows], pa.int32()),
            "k_end": pa.array([b for _, _, b in rows], pa.int32()),
            "t_start": [float(t[a]) if a < len(t) else float(t[-1]) for _, a, _ in rows],
            "t_end": [float(t[max(b - 1, 0)]) for _, _, b in rows],
        }
    )


def warp_phases(phases: Phases, j_of_i: Array) -> Phases:
    """The boundaries of a demo carried onto the common axis by its DTW map ``j_of_i`` (M,)."""
    m = len(j_of_i)
    start = int(np.searchsorted(j_of_i, phases.cut_start, side="left"))
    end = int(np.searchsorted(j_of_i, phases.cut_end, side="left"))
    start = min(max(start, 1), m - 2)
    end = min(max(end, start + 1), m - 1)
    return Phases(start, end, m, phases.cut_dir_world)


def read_phases(table: pa.Table, where: str) -> dict[str, tuple[int, int, int]]:
    """``demo -> (cut_start, cut_end, n)`` from a ``phases`` table."""
    out: dict[str, dict[int, tuple[int, int]]] = {}
    for r in table.to_pylist():
        out.setdefault(str(r["demo"]), {})[int(r["phase"])] = (int(r["k_start"]), int(r["k_end"]))
    res = {}
    for name, ph in out.items():
        if set(ph) != {1, 2, 3}:
            raise VicError(f"{where}: phases of demo {name} are {sorted(ph)}, expected 1, 2, 3")
        res[name] = (ph[2][0], ph[2][1], ph[3][1])
    return res
