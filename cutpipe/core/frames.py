"""Rigid transforms and quaternion algebra, in the conventions of docs/contract.md.

``T_a_b`` is a 4x4 homogeneous matrix: the pose of frame b in frame a; it maps
points of b into a (``p_a = T_a_b @ p_b``). Quaternions in cutpipe are always
``(w, x, y, z)`` (``quat_wxyz``); ROS messages carry ``(x, y, z, w)``
(``quat_xyzw``). This module is the one place where the order is converted, and the one home
of quaternion algebra (product, conjugate, angle, mean, log and exp).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation, Slerp

__all__ = [
    "continuous_quat_signs",
    "invert_transform",
    "matrix_from_quat",
    "pq_from_transform",
    "quat_angle",
    "quat_conj",
    "quat_mean",
    "quat_mul",
    "quat_from_matrix",
    "quat_wxyz_from_xyzw",
    "quat_xyzw_from_wxyz",
    "rotation_from_quat",
    "quat_from_rotvec",
    "quat_slerp",
    "rotvec_from_quat",
    "transform_from_pq",
    "transform_from_rt",
]

Array = NDArray[np.float64]


def quat_wxyz_from_xyzw(quat_xyzw: ArrayLike) -> Array:
    """Reorder ROS ``(x, y, z, w)`` quaternions to cutpipe's ``(w, x, y, z)``.

    Parameters
    ----------
    quat_xyzw : array, shape (..., 4)
    """
    q = np.asarray(quat_xyzw, dtype=np.float64)
    return np.concatenate([q[..., 3:4], q[..., 0:3]], axis=-1)


def quat_xyzw_from_wxyz(quat_wxyz: ArrayLike) -> Array:
    """Reorder cutpipe ``(w, x, y, z)`` quaternions to ROS ``(x, y, z, w)``."""
    q = np.asarray(quat_wxyz, dtype=np.float64)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def rotation_from_quat(quat_wxyz: ArrayLike) -> Rotation:
    """A scipy Rotation from ``(w, x, y, z)`` quaternion(s)."""
    return Rotation.from_quat(np.asarray(quat_wxyz, dtype=np.float64), scalar_first=True)


def quat_from_matrix(R: ArrayLike) -> Array:
    """Unit ``(w, x, y, z)`` quaternion(s) of rotation matrices, shape (..., 4), w >= 0."""
    q: Array = Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_quat(
        canonical=True, scalar_first=True
    )
    return q


def matrix_from_quat(quat_wxyz: ArrayLike) -> Array:
    """Rotation matrices, shape (..., 3, 3), of ``(w, x, y, z)`` quaternions."""
    m: Array = rotation_from_quat(quat_wxyz).as_matrix()
    return m


def rotvec_from_quat(quat_wxyz: ArrayLike) -> Array:
    """``log_q``: rotation vectors (angle x axis, rad), shape (..., 3)."""
    r: Array = rotation_from_quat(quat_wxyz).as_rotvec()
    return r


def quat_from_rotvec(rotvec: ArrayLike) -> Array:
    """``exp_q``: ``(w, x, y, z)`` quaternions of rotation vectors (rad)."""
    q: Array = Rotation.from_rotvec(np.asarray(rotvec, dtype=np.float64)).as_quat(scalar_first=True)
    return q


def transform_from_rt(R: ArrayLike, t: ArrayLike) -> Array:
    """4x4 transform from a rotation matrix and a translation (m)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64)
    T[:3, 3] = np.asarray(t, dtype=np.float64).reshape(3)
    return T


def transform_from_pq(p: ArrayLike, quat_wxyz: ArrayLike) -> Array:
    """Transform(s) from positions (m) and ``(w, x, y, z)`` quaternions.

    Parameters
    ----------
    p : array, shape (..., 3), metres
    quat_wxyz : array, shape (..., 4)

    Returns
    -------
    T : array, shape (..., 4, 4)
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(quat_wxyz, dtype=np.float64)
    shape = np.broadcast_shapes(p.shape[:-1], q.shape[:-1])
    T = np.zeros((*shape, 4, 4))
    T[..., :3, :3] = matrix_from_quat(q)
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def pq_from_transform(T: ArrayLike) -> tuple[Array, Array]:
    """Positions (m) and ``(w, x, y, z)`` quaternions (w >= 0) of transform(s)."""
    T = np.asarray(T, dtype=np.float64)
    return T[..., :3, 3].copy(), quat_from_matrix(T[..., :3, :3])


def invert_transform(T_a_b: ArrayLike) -> Array:
    """``T_b_a`` from ``T_a_b`` (exact for rigid transforms), shape (..., 4, 4)."""
    T = np.asarray(T_a_b, dtype=np.float64)
    R = T[..., :3, :3]
    t = T[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, t)
    out[..., 3, 3] = 1.0
    return out


def continuous_quat_signs(quat_wxyz: ArrayLike) -> Array:
    """Flip signs along a series so that consecutive quaternions have a positive dot.

    ``q`` and ``-q`` are the same rotation; a series that jumps between them
    breaks interpolation, differentiation and PCA. The first sample keeps its
    sign.

    Parameters
    ----------
    quat_wxyz : array, shape (n, 4)
    """
    q = np.array(quat_wxyz, dtype=np.float64, copy=True)
    if q.ndim != 2 or q.shape[0] < 2:
        return q
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.cumsum(dots < 0) % 2 == 1
    q[1:][flips] *= -1.0
    return q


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


def quat_slerp(t_key: ArrayLike, quat_wxyz: ArrayLike, t: ArrayLike) -> Array:
    """Spherical linear interpolation of a quaternion series (scipy's ``Slerp``).

    Parameters
    ----------
    t_key : array, shape (n,), increasing (any time unit)
    quat_wxyz : array, shape (n, 4), the series at ``t_key``
    t : array, shape (m,), within ``[t_key[0], t_key[-1]]``

    Returns
    -------
    quat_wxyz : array, shape (m, 4)
        At a key time the key quaternion itself, bit for bit; between keys the
        slerp, its sign that of the preceding key (so a sign-continuous series
        stays sign-continuous).
    """
    tk = np.asarray(t_key, dtype=np.float64)
    q = np.asarray(quat_wxyz, dtype=np.float64)
    tq = np.asarray(t, dtype=np.float64)
    out = np.empty((len(tq), 4))
    i = np.clip(np.searchsorted(tk, tq, side="right") - 1, 0, len(tk) - 1)
    at_key = tk[i] == tq
    out[at_key] = q[i[at_key]]
    between = ~at_key
    if between.any():
        s = Slerp(tk, Rotation.from_quat(q, scalar_first=True))(tq[between])
        qs = s.as_quat(scalar_first=True)
        flip = np.sum(qs * q[i[between]], axis=1) < 0
        qs[flip] *= -1.0
        out[between] = qs
    return out
