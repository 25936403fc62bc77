"""The demos of an aligned set split by phase, ready for the DS and interaction models."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.learn.demos import DemoSet, demo_set_from_table
from cutpipe.vic.errors import VicError
from cutpipe.vic.phases import PhaseParams, Phases, read_phases, segment_phases

__all__ = ["PhasedDemos", "aligned_damping", "phased_demos"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PhasedDemos:
    """An aligned set and the phases of each demo on its common axis.

    Attributes
    ----------
    demos : DemoSet
    phases : tuple of Phases, one per demo (in ``demos.names`` order)
    source : str
        ``"table"`` when the artifact carried its phases, ``"computed"`` otherwise
        (a version 1 artifact, or one written by another program).
    """

    demos: DemoSet
    phases: tuple[Phases, ...]
    source: str

    def segment(self, phase: int) -> list[tuple[Array, Array, Array]]:
        """Per demo ``(t (n,), x (n, 3), wrench (n, 6))`` of phase 1, 2 or 3."""
        out = []
        for i, ph in enumerate(self.phases):
            a, b = {1: (0, ph.cut_start), 2: (ph.cut_start, ph.cut_end), 3: (ph.cut_end, ph.n)}[
                phase
            ]
            d = self.demos
            out.append((d.t[i, a:b], d.x_world[i, a:b], d.wrench_flange[i, a:b]))
        return out

    @property
    def cut_dir_world(self) -> Array:
        """Mean unit cut direction of the demos, shape (3,)."""
        u = np.mean([p.cut_dir_world for p in self.phases], axis=0)
        out: Array = u / np.linalg.norm(u)
        return out


def phased_demos(aligned: Artifact, params: PhaseParams) -> PhasedDemos:
    """The demos of an ``aligned_set`` and their phases (read, or computed when absent).

    Raises
    ------
    VicError
        A demo without contact or with a phase too short (naming the demo).
    """
    where = str(aligned.path)
    demos = demo_set_from_table(aligned.table("aligned"), where)
    computed = [
        segment_phases(
            demos.t[i], demos.x_world[i], demos.wrench_flange[i, :, :3], params, demos.names[i]
        )
        for i in range(demos.n_demos)
    ]
    if not aligned.has_table("phases"):
        return PhasedDemos(demos, tuple(computed), "computed")
    stored = read_phases(aligned.table("phases"), where)
    out = []
    for name, ph in zip(demos.names, computed, strict=True):
        if name in stored:
            start, end, n = stored[name]
            out.append(Phases(start, end, n, ph.cut_dir_world))
        else:
            out.append(ph)
    return PhasedDemos(demos, tuple(out), "table")


def aligned_damping(aligned: Artifact, demos: DemoSet) -> Array | None:
    """The arm damping of an aligned set on its common axis, (L, M, 3) N·s/m, or None."""
    if not aligned.has_table("arm_damping"):
        return None
    table = aligned.table("arm_damping")
    names = np.asarray(table.column("demo").to_pylist(), dtype=object)
    k = table.column("k").to_numpy().astype(np.int64)
    vals = np.column_stack([table.column(c).to_numpy() for c in ("dx", "dy", "dz")])
    out = np.full((demos.n_demos, demos.n_samples, 3), np.nan)
    for i, name in enumerate(demos.names):
        sel = names == name
        out[i, k[sel]] = vals[sel]
    if np.isnan(out).any():
        raise VicError(f"{aligned.path}: table 'arm_damping' does not cover every demo and sample")
    return out
