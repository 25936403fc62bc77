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

Each also has :meth:`~SedsField.at`, the same model at one point for the loop:
one matrix-vector product of the stacked per-component matrices, the rest in
Python floats (the same formulas in another order: equal to rounding,
``tests/vic/test_torque_loop.py`` checks 1e-12 relative).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cutpipe.vic.gpr import GPRModel, training_solve

__all__ = ["GmrField", "GprField", "SedsField", "in_plane"]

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
        # at(): z_k = L_k⁻¹ (ξ − μ_k) and A_k ξ for every k from one product
        K, L_inv = len(priors), np.transpose(self.L_inv_T, (0, 2, 1))
        self._stack: Array = np.concatenate([L_inv.reshape(K * d, d), A.reshape(K * d, d)])
        self._shift: Array = np.concatenate([(L_inv @ self.mu[..., None]).ravel(), np.zeros(K * d)])
        self._w0: list[float] = (self.log_prior[:, 0] - 0.5 * self.logdet[:, 0]).tolist()
        self._kd = (K, d)

    def at(self, xi: Sequence[float]) -> list[float]:
        """``ξ̇`` (d,) at one ``ξ`` (d,): :meth:`__call__` to rounding, without numpy's
        per-call overhead."""
        r: list[float] = (self._stack.dot(np.asarray(xi)) - self._shift).tolist()
        return _mixture(r, self._w0, *self._kd, self._kd[1])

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
        # at(): z_k = L_k⁻¹ (u − μ_u,k) and μ_y,k + G_k (u − μ_u,k) for every k from one product
        K, q = len(priors), means.shape[1] - p
        mu_u = self.mu_u[..., None]
        self._stack: Array = np.concatenate([L_inv.reshape(K * p, p), gain.reshape(K * q, p)])
        self._shift: Array = np.concatenate(
            [(L_inv @ mu_u).ravel(), (gain @ mu_u).ravel() - self.mu_y.ravel()]
        )
        self._w0: list[float] = (self.log_prior[:, 0] - 0.5 * self.logdet[:, 0]).tolist()
        self._kpq = (K, p, q)

    def at(self, u: Sequence[float]) -> list[float]:
        """The GMR mean (q,) at one input ``u`` (p,): :meth:`__call__` to rounding, without
        numpy's per-call overhead."""
        r: list[float] = (self._stack.dot(np.asarray(u)) - self._shift).tolist()
        return _mixture(r, self._w0, *self._kpq)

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


def _mixture(r: list[float], w0: list[float], K: int, p: int, q: int) -> list[float]:
    """The weighted mean of K outputs: ``r`` holds the K whitened inputs ``z_k`` (p each),
    then the K outputs (q each); the weights ``∝ exp(w0_k − ‖z_k‖²/2)`` (3-vectors
    written out: the models' inputs and most outputs are 3-D)."""
    if p == 3:
        log_w = [
            w0[k] - 0.5 * (r[3 * k] ** 2 + r[3 * k + 1] ** 2 + r[3 * k + 2] ** 2) for k in range(K)
        ]
    else:
        log_w = [w0[k] - 0.5 * sum([z * z for z in r[k * p : k * p + p]]) for k in range(K)]
    top = max(log_w)
    w = [math.exp(lw - top) for lw in log_w]
    total = sum(w)
    o = K * p
    if q == 3:
        a = b = c = 0.0
        for k in range(K):
            wk, j = w[k], o + 3 * k
            a += wk * r[j]
            b += wk * r[j + 1]
            c += wk * r[j + 2]
        return [a / total, b / total, c / total]
    out = [0.0] * q
    for k in range(K):
        wk, j = w[k], o + q * k
        for i in range(q):
            out[i] += wk * r[j + i]
    return [v / total for v in out]


class GprField:
    """The GPR posterior mean of :func:`cutpipe.vic.gpr.gpr_mean` (its training solve done
    once): ``C k(u, X) α σ_y + μ_y`` (m, q) at inputs ``u`` (m, p), the RBF kernel of length
    scales ``ℓ`` (p,).

    The kernel's exponent ``−‖u' − x'‖²/2`` (``u' = u/ℓ``, ``x' = x/ℓ``) is expanded as
    ``u'·x' − ‖x'‖²/2 − ‖u'‖²/2``: one product of ``[u', 1, −‖u'‖²/2]`` with the
    training set's ``[x'ᵀ; log C − ‖x'‖²/2; 1]``. The expansion rounds the exponent to
    ~1e-16 of ``‖x'‖²`` (the inputs are forces over length scales of ~0.4 N on the sample
    skill: a relative 1e-12 in the kernel at 40 N).
    """

    def __init__(self, model: GPRModel) -> None:
        X, ls = np.asarray(model.x_train, dtype=np.float64), model.length_scale
        _L, alpha = training_solve(model)
        self._inv_ls: list[float] = (1.0 / np.asarray(ls, dtype=np.float64)).tolist()
        xs = X / ls
        b = np.log(model.constant) - 0.5 * np.sum(xs * xs, axis=1)
        self._train: Array = np.vstack([xs.T, b[None], np.ones((1, len(X)))])
        self._alpha: Array = alpha * model.y_std  # σ_y folded in
        self._y_mean: Array = np.asarray(model.y_mean, dtype=np.float64)

    def rows(self, us: Sequence[Sequence[float]]) -> Array:
        """The mean (m, q) at the inputs ``us`` (m sequences of p floats)."""
        il = self._inv_ls
        flat: list[float] = []
        for u in us:
            r = [float(u[i]) * il[i] for i in range(len(il))]
            flat += r
            flat += (1.0, -0.5 * sum([v * v for v in r]))
        U = np.array(flat).reshape(len(us), len(il) + 2)
        out: Array = np.exp(U.dot(self._train)).dot(self._alpha) + self._y_mean
        return out

    def __call__(self, u: Array) -> Array:
        """The mean (m, q) at ``u`` (m, p)."""
        return self.rows(np.asarray(u, dtype=np.float64).tolist())


def in_plane(priors: Array, means: Array, covariances: Array, basis: Array) -> GmrField:
    """The GMR of a GMM over ``[x, y]`` (x (3,)) conditioned on ``basis @ x`` only (basis
    (p, 3), orthonormal rows): the mixture of ``[basis x, y]``, its other inputs marginalised."""
    q = means.shape[1] - 3
    T = np.zeros((len(basis) + q, 3 + q))
    T[: len(basis), :3], T[len(basis) :, 3:] = basis, np.eye(q)
    return GmrField(priors, means @ T.T, T @ covariances @ T.T, len(basis))
