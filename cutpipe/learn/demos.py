"""The aligned demo set as arrays: read from any ``aligned_set`` table, checked."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from cutpipe.core.frames import continuous_quat_signs
from cutpipe.learn.errors import FitError

__all__ = ["DemoSet", "demo_set_from_table"]

Array = NDArray[np.float64]

_VALUES = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz")


@dataclass(frozen=True, eq=False)
class DemoSet:
    """L aligned demos of M samples each.

    Attributes
    ----------
    names : tuple of str, length L, sorted
    t : array, shape (L, M), s
    x_world : array, shape (L, M, 3), m
    quat_wxyz : array, shape (L, M, 4), unit, sign continuous along each demo
        and the first sample of every demo on the side of demo 0's.
    wrench_flange : array, shape (L, M, 6), N and N·m
    """

    names: tuple[str, ...]
    t: Array
    x_world: Array
    quat_wxyz: Array
    wrench_flange: Array

    @property
    def n_demos(self) -> int:
        return len(self.names)

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[1])

    @property
    def t_common(self) -> Array:
        """The common time axis, shape (M,), s: the mean over demos of each sample's ``t``."""
        out: Array = self.t.mean(axis=0)
        return out


def demo_set_from_table(table: pa.Table, where: str) -> DemoSet:
    """Arrays of an ``aligned`` table (already conformed to the published fields).

    Rows may come in any order; they are sorted by (demo, k).

    Raises
    ------
    FitError
        Non-finite values (naming the column, demo and count), demos of
        different lengths, ``k`` not 0..M-1, time not increasing, zero quaternions.
    """
    if table.num_rows == 0:
        raise FitError(f"{where}: table 'aligned' has no rows")
    demo = np.asarray(table.column("demo").to_pylist(), dtype=object)
    k = table.column("k").to_numpy().astype(np.int64)
    vals = {c: table.column(c).to_numpy().astype(np.float64) for c in _VALUES}
    for c, v in vals.items():
        bad = ~np.isfinite(v)
        if bad.any():
            first = str(demo[np.argmax(bad)])
            raise FitError(
                f"{where}: column {c!r} of table 'aligned' has {int(bad.sum())} NaN or infinite "
                f"values (first in demo {first!r})"
            )
    names = sorted(set(demo.tolist()))
    order = np.lexsort((k, np.searchsorted(np.array(names, dtype=object), demo)))
    counts = {n: int(np.sum(demo == n)) for n in names}
    m = counts[names[0]]
    if any(c != m for c in counts.values()):
        raise FitError(
            f"{where}: demos of one aligned set must have one length M, got "
            + ", ".join(f"{n}: {c}" for n, c in counts.items())
        )
    if m < 3:
        raise FitError(f"{where}: demos have {m} samples; a fit needs at least 3 per demo")
    n_demos = len(names)
    k = k[order].reshape(n_demos, m)
    if np.any(k != np.arange(m)[None, :]):
        raise FitError(f"{where}: column 'k' must run 0..{m - 1} once per demo")
    arr = {c: v[order].reshape(n_demos, m) for c, v in vals.items()}
    if np.any(np.diff(arr["t"], axis=1) <= 0):
        raise FitError(f"{where}: column 't' must increase with k within every demo")
    q = np.stack([arr[c] for c in ("qw", "qx", "qy", "qz")], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm < 1e-6):
        raise FitError(f"{where}: columns qw, qx, qy, qz hold a zero quaternion")
    q = q / norm
    for i in range(n_demos):
        if np.dot(q[i, 0], q[0, 0]) < 0:
            q[i] = -q[i]
        q[i] = continuous_quat_signs(q[i])
    return DemoSet(
        names=tuple(str(n) for n in names),
        t=arr["t"],
        x_world=np.stack([arr[c] for c in ("x", "y", "z")], axis=-1),
        quat_wxyz=q,
        wrench_flange=np.stack([arr[c] for c in ("fx", "fy", "fz", "tx", "ty", "tz")], axis=-1),
    )
