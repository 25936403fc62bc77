"""The skill's SEDS and GMR models at a point, with their constants computed once.

The controller evaluates them at every control step
(:mod:`cutpipe.sim.vic_controller`). :class:`SedsField` is
:func:`cutpipe.vic.seds.seds_velocity` and :class:`GmrField`
:func:`cutpipe.vic.gmr_nd.gmr_condition` with what depends on the model only
(``A_k``, the inverse Cholesky factors, the log-determinants and log-priors,
the regression gains ``Σ_yu Σ_uu⁻¹``) computed at construction: the same
operations on the same values, so the same bits
(``tests/vic/test_torque_loop.py`` checks equality). The reductions are the ufuncs'
own (``np.add.reduce``, ``np.maximum.reduce``) and the squares ``z * z``: what
``np.sum``, ``.max`` and ``z**2`` call, without their per-call overhead on the tiny
arrays of one point.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["GmrField", "SedsField", "in_plane"]

Array = NDArray[np.float64]
#: The ufuncs' own reductions: what ``np.sum`` / ``ndarray.max`` call, without their wrappers.
_sum, _max = np.add.reduce, np.maximum.reduce


def _lse(a: Array, axis: int) -> Array:
    """log Σ exp along ``axis`` (kept), as :mod:`cutpipe.vic.seds`."""
    m = _max(a, axis=axis, keepdims=True)
    out: Array = m + np.log(_sum(np.exp(a - m), axis=axis, keepdims=True))
    return out


class SedsField:
    """``f(ξ)`` of a SEDS model: priors (K,), means (K, 2d), covariances (K, 2d, 2d)."""

    def __init__(self, priors: Array, means: Array, covariances: Array) -> None:
        d = means.shape[1] // 2
        s_x = covariances[:, :d, :d]
        A = np.einsum("kij,kjl->kil", covariances[:, d:, :d], np.linalg.inv(s_x))
        L = np.linalg.cholesky(s_x)
        self.mu: Array = means[:, :d]
        self.A_T: Array = np.transpose(A, (0, 2, 1))
        self.L_inv_T: Array = np.transpose(np.linalg.inv(L), (0, 2, 1))
        self.logdet: Array = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)[:, None]
        self.log_prior: Array = np.log(priors)[:, None]

    def __call__(self, xi: Array) -> Array:
        """``ξ̇`` (n, d), m/s, at ``ξ`` (n, d), m, in the attractor's frame."""
        diff = xi[None] - self.mu[:, None]  # (K, n, d)
        z = diff @ self.L_inv_T
        log_p = self.log_prior - 0.5 * (_sum(z * z, axis=2) + self.logdet)
        h = np.exp(log_p - _lse(log_p, 0))  # (K, n)
        ax = xi @ self.A_T  # (K, n, d)
        out: Array = _sum(h[..., None] * ax, axis=0)
        return out


class GmrField:
    """The GMR mean of a GMM over ``[u, y]`` (priors (K,), means (K, p + q), covariances)
    conditioned on its first ``n_in`` = p variables."""

    def __init__(self, priors: Array, means: Array, covariances: Array, n_in: int) -> None:
        p = n_in
        self.mu_u: Array = means[:, :p]
        self.mu_y: Array = means[:, p:]
        s_uu, s_yu = covariances[:, :p, :p], covariances[:, p:, :p]
        L = np.linalg.cholesky(s_uu)
        L_inv = np.linalg.inv(L)
        self.L_inv_T: Array = np.transpose(L_inv, (0, 2, 1))
        self.logdet: Array = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)[:, None]
        self.log_prior: Array = np.log(priors)[:, None]
        gain = s_yu @ self.L_inv_T @ L_inv  # Σ_yu Σ_uu⁻¹, (K, q, p)
        self.gain_T: Array = np.transpose(gain, (0, 2, 1))

    def __call__(self, u: Array) -> Array:
        """The GMR mean (n, q) at inputs ``u`` (n, p)."""
        diff = u[None] - self.mu_u[:, None]  # (K, n, p)
        z = diff @ self.L_inv_T
        log_w = self.log_prior - 0.5 * (_sum(z * z, axis=2) + self.logdet)
        log_w -= _max(log_w, axis=0, keepdims=True)
        w = np.exp(log_w)
        w /= _sum(w, axis=0, keepdims=True)
        cond = self.mu_y[:, None] + diff @ self.gain_T  # (K, n, q)
        out: Array = _sum(w[..., None] * cond, axis=0)
        return out


def in_plane(priors: Array, means: Array, covariances: Array, basis: Array) -> GmrField:
    """The GMR of a GMM over ``[x, y]`` (x (3,)) conditioned on ``basis @ x`` only (basis
    (p, 3), orthonormal rows): the mixture of ``[basis x, y]``, its other inputs marginalised."""
    q = means.shape[1] - 3
    T = np.zeros((len(basis) + q, 3 + q))
    T[: len(basis), :3], T[len(basis) :, 3:] = basis, np.eye(q)
    return GmrField(priors, means @ T.T, T @ covariances @ T.T, len(basis))
