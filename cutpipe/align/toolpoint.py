"""The tool point whose path repeats across demos (used by DTW, :mod:`cutpipe.align.dtw`).

A demo held at a slightly different tilt has a flange
offset that is not constant: the flange sits ``R p`` from the point of the
tool that repeats the task (the blade edge), and ``R`` changes along the
motion (the knife pitches into the cut). On a straight slice a timing shift
and a position offset look alike, so that varying offset shifts the phase of
the whole slice. DTW therefore compares the path of the *tool point*
``x + R p`` rather than of the flange: ``p`` (in the flange frame) is the
point whose paths agree best up to a constant offset per demo — the least
squares ``(R_k[j] − R_ref[i]) p − b_k = x_ref[i] − x_k[j]`` over the matched
pairs of every demo, with the offsets ``b_k`` eliminated by centring — and
it is re-estimated with the new paths ``tool_point_iterations`` times. With
no orientation change between demos ``p`` is not observable and stays at
the flange (``lstsq`` with a relative cut-off keeps the minimum-norm part).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import rotation_from_quat

__all__ = ["POSITION", "QUAT", "TOOL_POINT_MAX_M", "TOOL_POINT_RCOND", "tool_point"]

Array = NDArray[np.float64]

QUAT = ("qw", "qx", "qy", "qz")
POSITION = ("x", "y", "z")
#: Relative singular-value cut-off of the least squares.
TOOL_POINT_RCOND = 1e-3
#: A tool point farther than this from the flange (m) is not believed (kept at the flange).
TOOL_POINT_MAX_M = 0.5


def tool_point(
    series: Sequence[dict[str, Array]], ref: int, paths: Sequence[NDArray[np.int64]]
) -> Array:
    """Least-squares tool point of demos matched along their warping paths.

    Parameters
    ----------
    series : list of dict of column name to array (n_l,)
        The demos, with ``x, y, z`` (m) and ``qw, qx, qy, qz`` columns, in one hemisphere.
    ref : int
        The reference demo.
    paths : list of array, shape (n_path, 2), int
        Per demo, its ``(i, j)`` pairs against the reference.

    Returns
    -------
    p : array, shape (3,), m in the flange frame; zeros when it is not observable
        (no orientation change between demos) or farther than :data:`TOOL_POINT_MAX_M`.
    """
    R = [rotation_from_quat(np.column_stack([s[q] for q in QUAT])).as_matrix() for s in series]
    x = [np.column_stack([s[c] for c in POSITION]) for s in series]
    rows, rhs = [], []
    for k, path in enumerate(paths):
        if k == ref:
            continue
        i, j = path[:, 0], path[:, 1]
        a = R[k][j] - R[ref][i]
        y = x[ref][i] - x[k][j]
        rows.append((a - a.mean(axis=0)).reshape(-1, 3))
        rhs.append((y - y.mean(axis=0)).reshape(-1))
    if not rows:
        return np.zeros(3)
    p = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=TOOL_POINT_RCOND)[0]
    return np.asarray(p if np.linalg.norm(p) <= TOOL_POINT_MAX_M else np.zeros(3))
