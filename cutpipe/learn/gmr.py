"""GMM on ``ξ = [t, z]`` and Gaussian mixture regression ``z_ref(t)`` (docs/method.md §4).

Three ways to build the GMM (``[fit] gmm``, docs/fit.md):

- ``"slices"``: the samples are cut into K slices of equal time (equal
  sample counts, as pbdlib's ``init_GMM_timeBased``), and component k
  is the weight, mean and covariance of slice k, used as they are. Every
  component is local in time and the pieces are spread evenly along the
  motion, so the GMR follows the demos' mean wherever it curves;
- ``"slices_em"`` (the default): the same components as the initialisation
  of EM whose samples of one aligned index share their responsibilities
  (:mod:`cutpipe.learn.tied_em`), so every demo weighs the same in every
  component;
- ``"kmeans_em"`` (the paper's): k-means initialisation, then EM. EM places
  its components where the joint density of ``[t, z]`` needs them (the
  contact phase, whose wrench varies), and leaves one straight piece for a
  fast free-space approach: the reference then misses the mean there by mm.

The regression is written once here, vectorised over all query times and
components::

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
from scipy.stats import multivariate_normal
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from cutpipe.core.frames import quat_conj, quat_mul, rotvec_from_quat
from cutpipe.learn.params import GMM_METHODS
from cutpipe.learn.tied_em import grouped_em

__all__ = [
    "GMM_METHODS",
    "TimeGMM",
    "derivatives",
    "gmm_bic",
    "gmr_predict",
    "quat_derivatives",
    "time_slices",
]

Array = NDArray[np.float64]

#: Spread of (scaled) time relative to the spread of z during EM, see :meth:`TimeGMM.fit`.
TIME_WEIGHT = 10.0


def time_slices(t: Array, x: Array, k: int, reg_covar: float) -> tuple[Array, Array, Array]:
    """Weights, means and covariances of K slices of samples of equal time extent.

    The distinct values of ``t`` are cut into K runs of (as nearly as possible)
    equal counts, and slice k holds every sample whose key is in run k: on an
    aligned set (key: the aligned sample index, or a time grid the demos share)
    these are K slices of equal time that hold every demo's samples of their
    times, never a part of them. A slice cut between the demos of one time
    would weigh one demo more than the others, and with demos centimetres
    apart its mean would miss theirs by millimetres. With fewer distinct keys
    than K the sorted samples are cut instead. No slice is ever empty.

    Parameters
    ----------
    t : array, shape (n,)
        The key the samples are sliced on.
    x : array, shape (n, D)
        The samples (``t`` may be one of their columns).
    k : int
        Slices, at most n.
    reg_covar : float
        Added to each covariance's diagonal.

    Returns
    -------
    weights (K,) summing to 1, means (K, D), covariances (K, D, D)
    """
    order = np.argsort(t, kind="stable")
    ts = np.asarray(t)[order]
    starts = np.flatnonzero(np.r_[True, ts[1:] != ts[:-1]])  # first sample of each key
    if len(starts) >= k:
        first = [int(starts[g[0]]) for g in np.array_split(np.arange(len(starts)), k)]
        parts = np.split(order, first[1:])
    else:
        parts = np.array_split(order, k)
    eye = reg_covar * np.eye(x.shape[1])
    weights = np.array([len(p) for p in parts], dtype=np.float64) / len(t)
    means = np.array([x[p].mean(axis=0) for p in parts])
    covs = np.array(
        [np.atleast_2d(np.cov(x[p].T, bias=True)) + eye for p in parts], dtype=np.float64
    )
    return weights, means, covs


def gmm_bic(x: Array, weights: Array, means: Array, covariances: Array) -> float:
    """BIC of a full-covariance GMM on samples ``x (n, D)``, as scikit-learn counts it.

    ``−2 log L + p log n`` with ``p = K D (D + 1)/2 + K D + K − 1``.
    """
    n, dim = x.shape
    k = len(weights)
    log_p = np.column_stack(
        [
            np.log(w) + multivariate_normal(m, c, allow_singular=True).logpdf(x)
            for w, m, c in zip(weights, means, covariances, strict=True)
        ]
    )
    ll = float(np.sum(logsumexp(log_p, axis=1)))
    n_params = k * dim * (dim + 1) / 2 + k * dim + k - 1
    return float(-2.0 * ll + n_params * np.log(n))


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
        Seed of k-means (``"kmeans_em"``) and of scikit-learn's unused draw (``"slices_em"``).
    method : str
        One of :data:`GMM_METHODS`.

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

    def __init__(
        self,
        n_components: int = 10,
        reg_covar: float = 1e-6,
        random_state: int = 0,
        method: str = "slices",
    ):
        if method not in GMM_METHODS:
            raise ValueError(f"method: expected one of {GMM_METHODS}, got {method!r}")
        self.n_components = n_components
        self.reg_covar = reg_covar
        self.random_state = random_state
        self.method = method

    def fit(self, t: Array, z: Array, key: Array | None = None) -> TimeGMM:
        """Fit on samples ``t (n,)`` s and ``z (n, d)``.

        ``key (n,)``, increasing with time (default ``t``), names the aligned
        sample each sample belongs to (an aligned set's index ``k``): the slices
        hold whole keys, and EM of ``"slices_em"`` shares the responsibilities
        of one key's samples (:func:`cutpipe.learn.tied_em.grouped_em`), so
        that every demo weighs the same in every component.

        The GMM is built (see :data:`GMM_METHODS`) on ``[c (t − t̄), z]``
        with ``c`` making the spread of time :data:`TIME_WEIGHT` times the
        total spread of z, so that the k-means initialisation cuts the data
        into time segments (GMR needs components local in time) and
        ``reg_covar`` means the same in every method; the fitted model is
        mapped back to ``[t, z]`` exactly (an affine change of variable), so
        the stored parameters are in s.
        """
        t = np.asarray(t, dtype=np.float64)
        t_mean, t_std = float(t.mean()), float(t.std()) or 1.0
        z_std = float(np.sqrt(np.sum(z.var(axis=0)))) or 1.0
        c = TIME_WEIGHT * z_std / t_std
        xi = np.column_stack([c * (t - t_mean), z])
        with threadpool_limits(limits=1):
            w, mu, cov = self._build(t if key is None else np.asarray(key), xi)
        order = np.argsort(mu[:, 0], kind="stable")  # by time: a canonical order
        means = np.array(mu[order], dtype=np.float64)
        covs = np.array(cov[order], dtype=np.float64)
        means[:, 0] = means[:, 0] / c + t_mean
        covs[:, 0, :] /= c
        covs[:, :, 0] /= c
        self.weights_ = np.asarray(w[order], dtype=np.float64)
        self.means_ = means
        self.covariances_ = covs
        self.time_scale_ = c
        return self

    def _build(self, t: Array, xi: Array) -> tuple[Array, Array, Array]:
        """Weights, means, covariances on the scaled samples ``xi``; sets ``bic_``, ``converged_``.

        ``t`` (n,) is the key of the slices and of EM's groups.
        """
        k = self.n_components
        if self.method != "kmeans_em":
            w, mu, cov = time_slices(t, xi, k, self.reg_covar)
            if self.method == "slices":
                self.bic_ = gmm_bic(xi, w, mu, cov)
                self.converged_ = True
                return w, mu, cov
            w, mu, cov, self.converged_ = grouped_em(xi, t, w, mu, cov, self.reg_covar)
            self.bic_ = gmm_bic(xi, w, mu, cov)
            return w, mu, cov
        gmm = GaussianMixture(
            n_components=k,
            covariance_type="full",
            reg_covar=self.reg_covar,
            max_iter=500,
            random_state=self.random_state,
            init_params="kmeans",
        ).fit(xi)
        self.bic_ = float(gmm.bic(xi))
        self.converged_ = bool(gmm.converged_)
        return gmm.weights_, gmm.means_, gmm.covariances_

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
