"""Quaternion algebra on ``(w, x, y, z)`` arrays.

log and exp come from :mod:`cutpipe.core.frames`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cutpipe.core.frames import rotvec_from_quat

__all__ = ["quat_angle", "quat_conj", "quat_mean", "quat_mul"]

Array = NDArray[np.float64]


def quat_mul(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product ``a ⊗ b`` of ``(w, x, y, z)`` quaternions, broadcast over ``...``."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: ArrayLike) -> Array:
    """Conjugate (inverse of a unit quaternion), shape (..., 4)."""
    out = np.array(q, dtype=np.float64, copy=True)
    out[..., 1:] *= -1.0
    return out


def quat_angle(a: ArrayLike, b: ArrayLike) -> Array:
    """Rotation angle between ``a`` and ``b`` (rad, in [0, π]), shape (...)."""
    out: Array = np.linalg.norm(rotvec_from_quat(quat_mul(a, quat_conj(b))), axis=-1)
    return out


def quat_mean(q: ArrayLike, axis: int = 0) -> Array:
    """The proper quaternion mean (Markley et al. 2007): the principal eigenvector of ``Σ q qᵀ``.

    Sign-invariant in its inputs; the result is on the side of the first sample
    along ``axis`` (so a series of means is as continuous as its inputs).

    Parameters
    ----------
    q : array, shape (..., n, ..., 4), unit quaternions
    axis : the axis averaged over

    Returns
    -------
    mean : array, shape of ``q`` without ``axis``, unit quaternions
    """
    q = np.moveaxis(np.asarray(q, dtype=np.float64), axis, -2)
    m = np.einsum("...ni,...nj->...ij", q, q)
    _, vecs = np.linalg.eigh(m)
    mean: Array = vecs[..., :, -1]
    sign = np.sign(np.einsum("...i,...i->...", mean, q[..., 0, :]))
    mean = mean * np.where(sign == 0, 1.0, sign)[..., None]
    return mean
