"""EM for a full-covariance GMM whose samples come in groups that share one component.

On an aligned demo set the samples of one aligned index (every demo at that
point of the motion) are one group: a component is a segment of the motion,
and all demos are in the same segment at the same aligned index. Scikit-learn's
EM gives each sample its own responsibilities, so a component may take more of
one demo than of another; on demos a few centimetres apart a share of 0.55
against 0.45 moves the component's mean by millimetres away from the demos'
mean, and with it the GMR reference (measured: 1.1–1.6 mm on 2-demo sets whose
equal time slices are at 0.5–0.7 mm). Here the E-step works on groups:

    log r_gc = log π_c + Σ_{i∈g} log N(ξ_i | μ_c, Σ_c) − log Σ_c' (…)

and every sample of group g gets ``r_gc``; the M-step is the usual weighted one
(``reg_covar`` added to each covariance's diagonal, as scikit-learn does). With
one sample per group this is scikit-learn's EM (tested against it). The
log-likelihood it increases is that of the groups, ``Σ_g log Σ_c π_c Π_{i∈g} N``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_triangular
from scipy.special import logsumexp

__all__ = ["grouped_em"]

Array = NDArray[np.float64]


def _log_gauss(x: Array, means: Array, covs: Array) -> Array:
    """``log N(x_i | μ_c, Σ_c)``, shape (n, K), by Cholesky factors."""
    n, dim = x.shape
    out = np.empty((n, len(means)))
    for c, (mu, cov) in enumerate(zip(means, covs, strict=True)):
        chol = np.linalg.cholesky(cov)
        y = solve_triangular(chol, (x - mu).T, lower=True)
        logdet = 2.0 * np.sum(np.log(np.diag(chol)))
        out[:, c] = -0.5 * (np.sum(y * y, axis=0) + logdet + dim * np.log(2 * np.pi))
    return out


def grouped_em(
    x: Array,
    groups: Array,
    weights: Array,
    means: Array,
    covariances: Array,
    reg_covar: float,
    max_iter: int = 500,
    tol: float = 1e-3,
) -> tuple[Array, Array, Array, bool]:
    """EM from ``(weights, means, covariances)`` with responsibilities shared within groups.

    Parameters
    ----------
    x : array, shape (n, D)
    groups : array of int, shape (n,)
        Group of each sample (any integers).
    weights, means, covariances : arrays, shapes (K,), (K, D), (K, D, D)
        The initial model.
    reg_covar : float
        Added to every covariance's diagonal in the M-step.
    max_iter : int
    tol : float
        Convergence: change of the log-likelihood per sample below ``tol``
        (scikit-learn's criterion and default).

    Returns
    -------
    weights (K,), means (K, D), covariances (K, D, D), converged
    """
    _, inverse = np.unique(groups, return_inverse=True)
    n_groups = int(inverse.max()) + 1
    n, dim = x.shape
    w, mu, cov = weights.copy(), means.copy(), covariances.copy()
    eye = reg_covar * np.eye(dim)
    prev = -np.inf
    converged = False
    for _ in range(max_iter):
        log_p = _log_gauss(x, mu, cov)
        per_group = np.zeros((n_groups, len(w)))
        np.add.at(per_group, inverse, log_p)
        per_group += np.log(w)[None]
        norm = logsumexp(per_group, axis=1, keepdims=True)
        resp = np.exp(per_group - norm)[inverse]  # (n, K)
        nk = resp.sum(axis=0) + 10 * np.finfo(np.float64).eps
        w = nk / n
        mu = (resp.T @ x) / nk[:, None]
        for c in range(len(w)):
            d = x - mu[c]
            cov[c] = (resp[:, c, None] * d).T @ d / nk[c] + eye
        ll = float(np.sum(norm)) / n
        if abs(ll - prev) < tol:
            converged = True
            break
        prev = ll
    return w, mu, cov, converged
