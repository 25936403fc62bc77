"""Which part of the kerf the knife's edge can touch in a step: the contact model's shortcuts.

:meth:`cutpipe.sim.contact.ContactModel.step` interpolates the edge's samples
(N, u increasing) at the kerf bins' centres. An element's height interpolates
between two neighbouring samples, so where both are above every ``z_cut``
(by 1e-12 m, against rounding) the element cannot be in the material. These
functions skip such bins and give the same integers and the same bits as the
full step (checked on replayed runs).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["count_below", "edge_clear", "narrow_span"]

Array = NDArray[np.float64]


def count_below(lu: Array, uc: Array) -> NDArray[np.intp]:
    """``np.searchsorted(lu, uc)``: per centre, the samples below it. For sorted ``lu`` it
    searches the samples in the centres instead (N searches, not one per centre)."""
    if not bool((lu[1:] >= lu[:-1]).all()):
        out: NDArray[np.intp] = np.searchsorted(lu, uc)
        return out
    s = np.searchsorted(uc, lu, side="right")  # sample i is below centres s_i, s_i + 1, ...
    return np.bincount(s, minlength=len(uc) + 1)[: len(uc)].cumsum()


def edge_clear(
    pts: Array, steps: Array, R: Array, u_axis: tuple[float, float], zc_max: float
) -> bool:
    """Whether no element of the edge can be in the material.

    The edge's samples are ``pts`` (N, 3) in W, with steps (N − 1, 3) between them in E.
    The flange rotation is ``R`` and the block's u axis is ``u_axis`` (W). ``zc_max`` is
    the highest ``z_cut`` under the edge. The edge is clear when its lowest sample is
    above ``zc_max`` and the samples' u is monotonic (each step moves > 1 nm along u).
    """
    if float(pts[:, 2].min()) < zc_max + 1e-12:
        return False
    du = steps @ (R[0] * u_axis[0] + R[1] * u_axis[1])  # the samples' steps along u
    return bool((du > 1e-9).all() or (du < -1e-9).all())


def narrow_span(
    lu: Array, lz: Array, zc_max: float, j0: int, j1: int, u0: float, du: float
) -> tuple[int, int]:
    """The bins j0..j1 (centres ``u0 + j du``) narrowed to those whose neighbouring samples
    (u ``lu``, height ``lz``) are not both above ``zc_max``; (j0, −1) when none is."""
    if not bool((lu[1:] >= lu[:-1]).all()):
        return j0, j1
    below = np.flatnonzero(lz < zc_max + 1e-12)
    if not len(below):
        return j0, -1
    u_lo = lu[max(int(below[0]) - 1, 0)]
    u_hi = lu[min(int(below[-1]) + 1, len(lu) - 1)]
    ja = max(j0, int(np.floor((u_lo - u0) / du)))
    jb = min(j1, int(np.ceil((u_hi - u0) / du)))
    return ja, jb
