"""GMM on ``ξ = [t, z]`` and Gaussian mixture regression ``z_ref(t)`` (docs/method.md §4).

The GMM is scikit-learn's :class:`~sklearn.mixture.GaussianMixture` (full
covariances, k-means initialisation, EM). The regression is written once here,
vectorised over all query times and components::

    z_ref(t) = Σ_k w_k(t) (μ_z,k + Σ_zt,k Σ_t,k⁻¹ (t − μ_t,k))
    w_k(t)   = π_k N(t | μ_t,k, Σ_t,k) / Σ_j π_j N(t | μ_t,j, Σ_t,j)

with the cross-covariance Σ_zt,k (the paper prints Σ_z,k there).

BLAS threads: EM and the regression work on matrices of a few rows; with
OpenBLAS's default thread count the threads' start-up and synchronisation cost
more than the arithmetic (the gmr package took 10 s instead of 1.5 s that way).
Both run inside ``threadpool_limits(1)``, which also keeps results independent
of the machine's core count.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from cutpipe.core.frames import quat_conj, quat_mul, rotvec_from_quat

__all__ = ["TimeGMM", "derivatives", "gmr_predict", "quat_derivatives"]

Array = NDArray[np.float64]

#: Spread of (scaled) time relative to the spread of z during EM, see :meth:`TimeGMM.fit`.
TIME_WEIGHT = 10.0


def gmr_predict(weights: Array, means: Array, covariances: Array, t: Array) -> Array:
    """Condition a GMM over ``[t, z]`` on ``t``: the GMR mean ``z_ref(t)``.

    Parameters
    ----------
    weights : array, shape (K,)
    means : array, shape (K, 1 + d), first column in s
    covariances : array, shape (K, 1 + d, 1 + d)
    t : array, shape (n,), s

    Returns
    -------
    z_ref : array, shape (n, d)
    """
    t = np.asarray(t, dtype=np.float64)
    mu_t, mu_z = means[:, 0], means[:, 1:]
    s_tt = covariances[:, 0, 0]  # Σ_t,k, shape (K,)
    s_zt = covariances[:, 1:, 0]  # Σ_zt,k, shape (K, d)
    dt = t[:, None] - mu_t[None, :]  # (n, K)
    log_p = np.log(weights)[None] - 0.5 * (dt**2 / s_tt + np.log(2 * np.pi * s_tt))[:, :]
    w = np.exp(log_p - logsumexp(log_p, axis=1, keepdims=True))  # (n, K)
    cond = mu_z[None] + (s_zt / s_tt[:, None])[None] * dt[:, :, None]  # (n, K, d)
    out: Array = np.einsum("nk,nkd->nd", w, cond)
    return out


class TimeGMM:
    """A GMM on ``[t, z]`` and its regression of z on t.

    Parameters
    ----------
    n_components : int
    reg_covar : float
    random_state : int

    Attributes
    ----------
    weights_ : array, shape (K,)
    means_ : array, shape (K, 1 + d)
    covariances_ : array, shape (K, 1 + d, 1 + d)
    bic_ : float
        BIC of the fit on its (time-scaled) training samples.
    time_scale_ : float
        ``c`` of the time scaling during EM, 1/s.
    """

    def __init__(self, n_components: int = 10, reg_covar: float = 1e-6, random_state: int = 0):
        self.n_components = n_components
        self.reg_covar = reg_covar
        self.random_state = random_state

    def fit(self, t: Array, z: Array) -> TimeGMM:
        """Fit on samples ``t (n,)`` s and ``z (n, d)``.

        EM runs on ``[c (t − t̄), z]`` with ``c`` making the spread of time
        :data:`TIME_WEIGHT` times the total spread of z, so that the k-means
        initialisation cuts the data into time segments (GMR needs components
        local in time); the fitted model is mapped back to ``[t, z]`` exactly
        (an affine change of variable), so the stored parameters are in s.
        """
        t = np.asarray(t, dtype=np.float64)
        t_mean, t_std = float(t.mean()), float(t.std()) or 1.0
        z_std = float(np.sqrt(np.sum(z.var(axis=0)))) or 1.0
        c = TIME_WEIGHT * z_std / t_std
        xi = np.column_stack([c * (t - t_mean), z])
        gmm = GaussianMixture(
            n_components=self.n_components,
            covariance_type="full",
            init_params="kmeans",
            reg_covar=self.reg_covar,
            max_iter=500,
            random_state=self.random_state,
        )
        with threadpool_limits(limits=1):
            gmm.fit(xi)
            self.bic_ = float(gmm.bic(xi))
        order = np.argsort(gmm.means_[:, 0], kind="stable")  # by time: a canonical order
        means = np.array(gmm.means_[order], dtype=np.float64)
        covs = np.array(gmm.covariances_[order], dtype=np.float64)
        means[:, 0] = means[:, 0] / c + t_mean
        covs[:, 0, :] /= c
        covs[:, :, 0] /= c
        self.weights_ = np.asarray(gmm.weights_[order], dtype=np.float64)
        self.means_ = means
        self.covariances_ = covs
        self.time_scale_ = c
        self.converged_ = bool(gmm.converged_)
        return self

    def predict(self, t: Array) -> Array:
        """GMR mean ``z_ref(t)``, shape (n, d)."""
        with threadpool_limits(limits=1):
            return gmr_predict(self.weights_, self.means_, self.covariances_, t)


def derivatives(t: Array, x: Array) -> tuple[Array, Array]:
    """Backward differences ``v_i = (x_i − x_{i−1}) / (t_i − t_{i−1})`` and again; zero at t_1.

    Parameters
    ----------
    t : array, shape (n,), s
    x : array, shape (n, k)

    Returns
    -------
    v, a : arrays, shape (n, k), per s and per s²
    """
    dt = np.diff(t)[:, None]
    v = np.zeros_like(x)
    v[1:] = np.diff(x, axis=0) / dt
    a = np.zeros_like(x)
    a[1:] = np.diff(v, axis=0) / dt
    return v, a


def quat_derivatives(t: Array, q: Array) -> tuple[Array, Array]:
    """``ω_i = log_q(q_i ⊗ conj(q_{i−1})) / (t_i − t_{i−1})`` (rad/s, world frame) and ``ω̇``.

    Parameters
    ----------
    t : array, shape (n,), s
    q : array, shape (n, 4)

    Returns
    -------
    omega, omega_dot : arrays, shape (n, 3); zero at t_1
    """
    dt = np.diff(t)[:, None]
    w = np.zeros((len(q), 3))
    w[1:] = rotvec_from_quat(quat_mul(q[1:], quat_conj(q[:-1]))) / dt
    wd = np.zeros_like(w)
    wd[1:] = np.diff(w, axis=0) / dt
    return w, wd
