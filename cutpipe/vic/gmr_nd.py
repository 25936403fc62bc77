"""Gaussian mixture regression on any split of the variables, K by cross-validated BIC.

The GMM is scikit-learn's ``GaussianMixture`` (full covariances) over ``[u, y]``;
the regression conditions it on the inputs ``u`` (the same formula as
:mod:`cutpipe.learn.gmr`, there for a scalar time input)::

    y(u) = Σ_k w_k(u) (μ_y,k + Σ_yu,k Σ_uu,k⁻¹ (u − μ_u,k)),
    w_k(u) ∝ π_k N(u | μ_u,k, Σ_uu,k).

The number of components: for each K in a range, the held-out BIC
``−2 log L(held-out) + p log n_held`` averaged over ``n_folds`` folds
(the paper's "10-fold cross-validation and Bayesian information criterion",
5 folds by default for speed); the K of the least mean is refitted on all data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from sklearn.mixture import GaussianMixture
from sklearn.model_selection import KFold
from threadpoolctl import threadpool_limits

from cutpipe.vic.errors import VicError

__all__ = ["GMRModel", "cv_bic", "fit_gmr", "gmr_condition"]

Array = NDArray[np.float64]


def gmr_condition(priors: Array, means: Array, covariances: Array, u: Array) -> Array:
    """Condition a GMM over ``[u, y]`` on ``u (n, p)``: the GMR mean, shape (n, q)."""
    p = u.shape[1]
    mu_u, mu_y = means[:, :p], means[:, p:]
    s_uu, s_yu = covariances[:, :p, :p], covariances[:, p:, :p]
    L = np.linalg.cholesky(s_uu)
    Linv = np.linalg.inv(L)
    diff = u[None] - mu_u[:, None]  # (K, n, p)
    z = diff @ np.transpose(Linv, (0, 2, 1))
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    log_w = np.log(priors)[:, None] - 0.5 * (np.sum(z**2, axis=2) + logdet[:, None])
    log_w -= log_w.max(axis=0, keepdims=True)
    w = np.exp(log_w)
    w /= w.sum(axis=0, keepdims=True)
    gain = s_yu @ np.transpose(Linv, (0, 2, 1)) @ Linv  # Σ_yu Σ_uu⁻¹, (K, q, p)
    cond = mu_y[:, None] + diff @ np.transpose(gain, (0, 2, 1))  # (K, n, q)
    out: Array = np.sum(w[..., None] * cond, axis=0)
    return out


@dataclass(frozen=True, eq=False)
class GMRModel:
    """A GMM over ``[u, y]`` with ``n_in`` inputs; ``predict(u)`` is the GMR mean.

    Attributes
    ----------
    priors : array, shape (K,)
    means : array, shape (K, n_in + n_out)
    covariances : array, shape (K, n_in + n_out, n_in + n_out)
    n_in : int
    bic_by_k : dict of int to float
        Mean held-out BIC of each K tried.
    """

    priors: Array
    means: Array
    covariances: Array
    n_in: int
    bic_by_k: dict[int, float]

    def predict(self, u: Array) -> Array:
        """GMR mean, shape (n, n_out), for inputs ``u (n, n_in)``."""
        return gmr_condition(self.priors, self.means, self.covariances, np.atleast_2d(u))


def _gmm(k: int, data: Array, seed: int) -> GaussianMixture:
    return GaussianMixture(k, covariance_type="full", reg_covar=1e-6, random_state=seed).fit(data)


def cv_bic(
    z: Array, k_range: tuple[int, int], n_folds: int = 5, random_state: int = 0
) -> dict[int, float]:
    """Mean held-out BIC ``−2 log L(held-out) + p log n_held`` of a full GMM on ``z (n, dim)``
    for each K of ``k_range`` (inclusive) over ``n_folds`` shuffled folds; a K with fewer
    than 4 training samples per component is not tried (nor any larger)."""
    n, dim = z.shape
    scores: dict[int, float] = {}
    folds = KFold(n_folds, shuffle=True, random_state=random_state)
    for k in range(k_range[0], k_range[1] + 1):
        if n * (n_folds - 1) / n_folds < 4 * k:
            break
        n_par = k * (dim + dim * (dim + 1) / 2) + k - 1
        vals = []
        for train, test in folds.split(z):
            g = _gmm(k, z[train], random_state)
            vals.append(-2.0 * g.score(z[test]) * len(test) + n_par * np.log(len(test)))
        scores[k] = float(np.mean(vals))
    return scores


def fit_gmr(
    u: Array,
    y: Array,
    name: str,
    k_range: tuple[int, int] = (1, 6),
    n_folds: int = 5,
    random_state: int = 0,
) -> GMRModel:
    """Fit a GMR of ``y (n, q)`` on ``u (n, p)``, K chosen by cross-validated BIC.

    Raises
    ------
    VicError
        Fewer samples than folds times the largest K.
    """
    data = np.column_stack([u, y]).astype(np.float64)
    n, dim = data.shape
    if n < n_folds * 2 * k_range[0]:
        raise VicError(f"{name}: {n} samples, too few for a GMR with {n_folds}-fold validation")
    scale = data.std(axis=0)
    scale[scale == 0] = 1.0
    z = data / scale
    with threadpool_limits(limits=1):
        scores = cv_bic(z, k_range, n_folds, random_state)
        best = min(scores, key=lambda k: scores[k])
        g = _gmm(best, z, random_state)
    order = np.argsort(g.means_[:, 0], kind="stable")
    means = g.means_[order] * scale
    covs = g.covariances_[order] * np.outer(scale, scale)
    return GMRModel(
        np.asarray(g.weights_[order], dtype=np.float64),
        np.asarray(means, dtype=np.float64),
        np.asarray(covs, dtype=np.float64),
        u.shape[1] if u.ndim > 1 else 1,
        scores,
    )
