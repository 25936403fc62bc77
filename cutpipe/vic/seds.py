"""SEDS, the stable estimator of dynamical systems (Khansari-Zadeh & Billard, IEEE T-RO 2011).

A GMM over ``[ξ, ξ̇]`` in the attractor's frame (``ξ = x − x*``) whose
regression is the first-order DS ::

    ξ̇ = f(ξ) = Σ_k h_k(ξ) A_k ξ,   A_k = Σ_ξ̇ξ,k Σ_ξ,k⁻¹,
    h_k(ξ) = π_k N(ξ | μ_ξ,k, Σ_ξ,k) / Σ_j π_j N(ξ | μ_ξ,j, Σ_ξ,j),

fitted under the sufficient conditions of global asymptotic stability at
``ξ = 0`` (V(ξ) = ξᵀξ): ``b_k = μ_ξ̇,k − A_k μ_ξ,k = 0`` and
``A_k + A_kᵀ ≺ 0``, with ``Σ_k ≻ 0``.

Written from the paper (its MATLAB code is not free to port):

* parameters ``θ``: the log-priors, ``μ_ξ,k``, ``A_k`` and the Cholesky
  factors (log-diagonal) of ``Σ_ξ,k`` and of the Schur complement ``S_k`` of
  ``Σ_k``; ``Σ_k = [[Σ_ξ, Σ_ξ Aᵀ], [A Σ_ξ, A Σ_ξ Aᵀ + S]]`` is then positive
  definite by construction, and ``b_k = 0`` holds by computing
  ``μ_ξ̇,k = A_k μ_ξ,k`` (the MSE does not depend on ``S_k``, which it leaves
  at its initial value);
* the stability condition as ``K d`` inequality constraints on the
  eigenvalues, ``−eig(A_k + A_kᵀ) − margin ≥ 0``;
* objectives: the mean negative log-likelihood of ``[ξ, ξ̇]`` (``"likelihood"``)
  or the mean squared velocity error ``½ mean‖f(ξ) − ξ̇‖²`` (``"mse"``);
* solver: ``scipy.optimize.minimize(method="SLSQP")``, initialised from
  scikit-learn's ``GaussianMixture`` on ``[ξ, ξ̇]`` made feasible (each
  ``A_k`` shifted by a multiple of I until stable, ``Σ_ξ̇ξ̇`` rebuilt from the
  Schur complement so ``Σ_k`` stays positive definite).

Positions and velocities are divided by one common scale during the fit
(``A_k`` is invariant to it); the stored parameters are in m and m/s.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_limits

from cutpipe.vic.errors import VicError

__all__ = ["OBJECTIVES", "SEDS", "SedsVelocity", "convex_gains", "fit_auto", "seds_velocity"]

#: The fits :class:`SEDS` knows (its ``objective``).
OBJECTIVES = ("convex", "mse", "likelihood")
#: ``n_components = "auto"``: the K tried, and the band within which the fewest win.
K_AUTO = (1, 2, 3, 4, 6, 8)
K_BAND = 0.10

Array = NDArray[np.float64]


def _lse(a: Array, axis: int) -> Array:
    """log Σ exp along ``axis`` (kept), numpy only: scipy's costs 0.6 ms a call here."""
    m = a.max(axis=axis, keepdims=True)
    out: Array = m + np.log(np.exp(a - m).sum(axis=axis, keepdims=True))
    return out


@functools.cache
def _tril(d: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``numpy.tril_indices(d)``, built once per ``d`` (the fit asks for it every step)."""
    rows, cols = np.tril_indices(d)
    rows.flags.writeable = cols.flags.writeable = False
    return rows, cols


def seds_velocity(priors: Array, means: Array, covariances: Array, xi: Array) -> Array:
    """``f(ξ)`` of a SEDS model, vectorised.

    Parameters
    ----------
    priors : array, shape (K,)
    means : array, shape (K, 2d), m and m/s
    covariances : array, shape (K, 2d, 2d)
    xi : array, shape (n, d), m, in the attractor's frame

    Returns
    -------
    xi_dot : array, shape (n, d), m/s
    """
    d = xi.shape[1]
    s_x = covariances[:, :d, :d]
    A = np.einsum("kij,kjl->kil", covariances[:, d:, :d], np.linalg.inv(s_x))
    h = _gates(priors, means[:, :d], s_x, xi)
    ax = xi @ np.transpose(A, (0, 2, 1))  # (K, n, d)
    out: Array = np.sum(h[..., None] * ax, axis=0)
    return out


def _bands(r: Array, k: int) -> NDArray[np.intp]:
    """The band (0..k-1) of each sample: k bands of equal count along ``r``, the distance
    to the attractor (an EM start with the components in order along the motion)."""
    out: NDArray[np.intp] = np.minimum(
        (np.argsort(np.argsort(r, kind="stable")) * k) // len(r), k - 1
    )
    return out


def _joint(mu_x: Array, s_x: Array, A: Array, S: Array) -> tuple[Array, Array]:
    """The joint means (K, 2d) and covariances (K, 2d, 2d) over ``[ξ, ξ̇]`` of gates
    ``(μ_ξ, Σ_ξ)``, gains ``A`` and velocity residual covariances ``S``: ``μ_ξ̇ = A μ_ξ``
    (``b = 0``) and ``Σ = [[Σ_ξ, Σ_ξ Aᵀ], [A Σ_ξ, A Σ_ξ Aᵀ + S]]``."""
    s_vx = A @ s_x
    sigma = np.concatenate(
        [
            np.concatenate([s_x, np.transpose(s_vx, (0, 2, 1))], axis=2),
            np.concatenate([s_vx, s_vx @ np.transpose(A, (0, 2, 1)) + S], axis=2),
        ],
        axis=1,
    )
    return np.concatenate([mu_x, (A @ mu_x[..., None])[..., 0]], axis=1), sigma


class SedsVelocity:
    """``f(ξ)`` of a SEDS model with its gains and gate factors computed once: what
    :func:`seds_velocity` gives (to rounding), for the many small calls of a rollout."""

    def __init__(self, priors: Array, means: Array, covariances: Array) -> None:
        d = means.shape[1] // 2
        s_x = covariances[:, :d, :d]
        self.d = d
        self.A_T = np.transpose(
            np.einsum("kij,kjl->kil", covariances[:, d:, :d], np.linalg.inv(s_x)), (0, 2, 1)
        )
        L = np.linalg.cholesky(s_x)
        self.mu = means[:, :d]
        self.Li_T = np.transpose(np.linalg.inv(L), (0, 2, 1))
        logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
        self.bias = (np.log(priors) - 0.5 * logdet)[:, None]

    def __call__(self, xi: Array) -> Array:
        """``ξ̇ (n, d)`` m/s at ``ξ (n, d)`` m."""
        z = (xi[None] - self.mu[:, None]) @ self.Li_T
        log_p = self.bias - 0.5 * np.sum(z**2, axis=2)
        h = np.exp(log_p - _lse(log_p, 0))
        out: Array = np.sum(h[..., None] * (xi @ self.A_T), axis=0)
        return out


def _gates(priors: Array, mu_x: Array, s_x: Array, xi: Array) -> Array:
    """``h_k(ξ)``, shape (K, n): the components' posteriors over ``ξ`` alone."""
    L = np.linalg.cholesky(s_x)
    diff = xi[None] - mu_x[:, None]  # (K, n, d)
    z = diff @ np.transpose(np.linalg.inv(L), (0, 2, 1))
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    log_p = np.log(priors)[:, None] - 0.5 * (np.sum(z**2, axis=2) + logdet[:, None])
    out: Array = np.exp(log_p - _lse(log_p, 0))
    return out


class SEDS:
    """A SEDS model of one motion towards the origin.

    Parameters
    ----------
    n_components : int
    objective : "convex", "mse" or "likelihood"
        ``"convex"`` (the default): the gates fitted to the positions alone (EM to
        convergence, started from K bands of equal count along the distance to the
        attractor), then the gains the one solution of a strictly convex problem (the
        velocity MSE plus a ridge of weight ``ridge`` towards the phase's best isotropic
        gain, under the stability constraint): a fit that moves with its data, not with
        the last bits of the arithmetic. ``"mse"`` and ``"likelihood"``: the joint
        SLSQP fit of the paper (gates and gains together; it stops at ``max_iter``
        before it converges, where rounding can steer it to another optimum).
    margin : float, 1/s
        ``A_k + A_kᵀ ≼ −margin I``.
    max_iter : int
        SLSQP iterations.
    max_samples : int
        Samples the objective is evaluated on (evenly subsampled).
    reg_covar : float
        Added to the diagonal of every Σ (in the scaled units).
    random_state : int
    n_init : int
        Initialisations (GMMs of seeds ``random_state + i``), and one more whose EM starts
        from K bands of equal count along the distance to the attractor (the components in
        order along the motion: the seeded starts can all end with the components side by
        side, a K-component fit no better than one of fewer); the best feasible fit is kept.
    tol : float
        SLSQP's ``ftol``.
    ridge : float
        ``"convex"``: the ridge's weight (scaled units, positions of RMS 1).

    Attributes
    ----------
    priors_ : array, shape (K,)
    means_ : array, shape (K, 2d), m and m/s
    covariances_ : array, shape (K, 2d, 2d)
    A_ : array, shape (K, d, d), 1/s
    objective_ : float
        Final value of the objective (scaled units).
    n_iter_ : int
    success_ : bool
        SLSQP's own verdict; the constraints hold in any case (checked; when
        SLSQP ends outside them, its feasible starting point is kept).
    """

    def __init__(
        self,
        n_components: int = 3,
        objective: str = "convex",
        margin: float = 1e-3,
        max_iter: int = 100,
        max_samples: int = 200,
        reg_covar: float = 1e-6,
        random_state: int = 0,
        n_init: int = 3,
        tol: float = 1e-7,
        ridge: float = 1e-3,
    ) -> None:
        self.n_components = n_components
        self.objective = objective
        self.margin = margin
        self.max_iter = max_iter
        self.max_samples = max_samples
        self.reg_covar = reg_covar
        self.random_state = random_state
        self.n_init = n_init
        self.tol = tol
        self.ridge = ridge

    # -- parameterisation -------------------------------------------------
    # θ = [log π (K), μ_ξ (K d), chol Σ_ξ (K t), A (K d²), chol S (K t)] with
    # t = d(d+1)/2, log-diagonal Cholesky factors, and
    # Σ = [[Σ_ξ, Σ_ξ Aᵀ], [A Σ_ξ, A Σ_ξ Aᵀ + S]], positive definite whenever
    # Σ_ξ and the Schur complement S are; then A_k = Σ_ξ̇ξ Σ_ξ⁻¹ is the A of θ.
    # The MSE does not depend on S: it is not optimised there (kept from the
    # initialisation).
    def _chol(self, tri: Array, d: int) -> Array:
        K = tri.shape[0]
        rows, cols = _tril(d)
        L = np.zeros((K, d, d))
        L[:, rows, cols] = tri
        diag = np.arange(d)
        L[:, diag, diag] = np.exp(np.clip(L[:, diag, diag], -12.0, 6.0))
        return L

    def _tri(self, sigma: Array) -> Array:
        d = sigma.shape[1]
        L = np.linalg.cholesky(sigma)
        diag = np.arange(d)
        L[:, diag, diag] = np.log(L[:, diag, diag])
        rows, cols = _tril(d)
        out: Array = np.asarray(L[:, rows, cols], dtype=np.float64)
        return out

    def _unpack(self, theta: Array, d: int) -> tuple[Array, Array, Array, Array]:
        K, t = self.n_components, d * (d + 1) // 2
        i = np.cumsum([0, K, K * d, K * t, K * d * d])
        log_pi = np.clip(theta[: i[1]], -20.0, 20.0)
        mu_x = theta[i[1] : i[2]].reshape(K, d)
        Lx = self._chol(theta[i[2] : i[3]].reshape(K, t), d)
        A = theta[i[3] : i[4]].reshape(K, d, d)
        s_tri = theta[i[4] :].reshape(K, t) if len(theta) > i[4] else self._s_tri
        Ls = self._chol(s_tri, d)
        eye = self.reg_covar * np.eye(d)
        s_x = Lx @ np.transpose(Lx, (0, 2, 1)) + eye
        S = Ls @ np.transpose(Ls, (0, 2, 1)) + eye
        mu, sigma = _joint(mu_x, s_x, A, S)
        pi = np.exp(log_pi - _lse(log_pi, 0))
        return pi, mu, sigma, A

    def _init(self, data: Array, d: int, seed: int, along_path: bool = False) -> Array:
        means_init = None
        if along_path:
            # EM started from K bands of equal count in the distance to the attractor:
            # the components lie in order along the motion, where their gains can differ
            band = _bands(np.linalg.norm(data[:, :d], axis=1), self.n_components)
            means_init = np.array([data[band == k].mean(axis=0) for k in range(self.n_components)])
        gmm = GaussianMixture(
            self.n_components,
            covariance_type="full",
            reg_covar=1e-4,
            random_state=seed,
            means_init=means_init,
        ).fit(data)
        order = np.argsort(-np.linalg.norm(gmm.means_[:, :d], axis=1), kind="stable")
        s_xs, As, Ss = [], [], []
        for k in order:
            c = gmm.covariances_[k]
            s_x, s_vx = c[:d, :d], c[d:, :d]
            A = s_vx @ np.linalg.inv(s_x)
            lam = float(np.linalg.eigvalsh(A + A.T).max())
            if lam > -4.0 * self.margin:  # shift into the feasible set
                A = A - 0.5 * (lam + 4.0 * self.margin + 0.5) * np.eye(d)
            s_xs.append(s_x)
            As.append(A)
            Ss.append(c[d:, d:] - s_vx @ np.linalg.inv(s_x) @ s_vx.T + 1e-4 * np.eye(d))
        self._s_tri = self._tri(np.array(Ss))
        parts = [
            np.log(gmm.weights_[order]),
            gmm.means_[order, :d].ravel(),
            self._tri(np.array(s_xs)).ravel(),
            np.array(As).ravel(),
        ]
        if self.objective == "likelihood":
            parts.append(self._s_tri.ravel())
        return np.concatenate(parts)

    # -- objectives and constraints ---------------------------------------
    def _loss(self, theta: Array, x: Array, v: Array) -> float:
        d = x.shape[1]
        pi, mu, sigma, A = self._unpack(theta, d)
        if self.objective == "mse":
            err = seds_velocity(pi, mu, sigma, x) - v
            return float(0.5 * np.mean(np.sum(err**2, axis=1)))
        # log N([ξ; ξ̇] | μ, Σ) = log N(ξ | μ_ξ, Σ_ξ) + log N(ξ̇ | A ξ, S): the block
        # structure of Σ, exact and better conditioned than a 2d x 2d Cholesky
        s_x = sigma[:, :d, :d]
        S = sigma[:, d:, d:] - A @ s_x @ np.transpose(A, (0, 2, 1))
        log_p = np.log(pi)[:, None] - d * np.log(2 * np.pi)
        for cov, diff in (
            (s_x, x[None] - mu[:, None, :d]),
            (S, v[None] - x[None] @ np.transpose(A, (0, 2, 1))),
        ):
            L = np.linalg.cholesky(cov)
            z = diff @ np.transpose(np.linalg.inv(L), (0, 2, 1))
            logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
            log_p = log_p - 0.5 * (np.sum(z**2, axis=2) + logdet[:, None])
        return float(-np.mean(_lse(log_p, 0)))

    def _mse_grad(self, theta: Array, x: Array, v: Array) -> Array:
        """Analytic gradient of the MSE objective with respect to θ (checked by a test)."""
        K, d = self.n_components, x.shape[1]
        t = d * (d + 1) // 2
        n = len(x)
        i = np.cumsum([0, K, K * d, K * t, K * d * d])
        log_pi = np.clip(theta[: i[1]], -20.0, 20.0)
        pi = np.exp(log_pi - _lse(log_pi, 0))
        mu = theta[i[1] : i[2]].reshape(K, d)
        raw = theta[i[2] : i[3]].reshape(K, t)
        L = self._chol(raw, d)
        A = theta[i[3] : i[4]].reshape(K, d, d)
        s_x = L @ np.transpose(L, (0, 2, 1)) + self.reg_covar * np.eye(d)
        P = np.linalg.inv(s_x)  # (K, d, d)
        delta = x[None] - mu[:, None]  # (K, n, d)
        pd_ = delta @ P  # P symmetric: rows are (P δ)ᵀ
        _s, logdet = np.linalg.slogdet(s_x)
        log_p = np.log(pi)[:, None] - 0.5 * (np.sum(pd_ * delta, axis=2) + logdet[:, None])
        h = np.exp(log_p - _lse(log_p, 0))  # (K, n)
        ax = x[None] @ np.transpose(A, (0, 2, 1))  # (K, n, d)
        r = np.sum(h[..., None] * ax, axis=0) - v  # (n, d)
        g_A = np.einsum("kn,ni,nj->kij", h, r, x) / n
        c = np.sum(ax * r[None], axis=2) / n  # (K, n)
        g = h * (c - np.sum(h * c, axis=0, keepdims=True))  # dJ/dlog p_k(n)
        g_mu = np.einsum("kn,knd->kd", g, pd_)
        g_sig = 0.5 * (np.einsum("kn,kni,knj->kij", g, pd_, pd_) - g.sum(axis=1)[:, None, None] * P)
        g_L = 2.0 * g_sig @ L
        diag = np.arange(d)
        g_L[:, diag, diag] *= L[:, diag, diag]
        rows, cols = _tril(d)
        g_raw = g_L[:, rows, cols]
        clipped = (raw[:, rows == cols] < -12.0) | (raw[:, rows == cols] > 6.0)
        g_raw[:, rows == cols] = np.where(clipped, 0.0, g_raw[:, rows == cols])
        gs = g.sum(axis=1)
        g_a = gs - pi * gs.sum()
        return np.concatenate([g_a, g_mu.ravel(), g_raw.ravel(), g_A.ravel()])

    def _a_slice(self, d: int) -> slice:
        """Where the ``A_k`` (K, d, d) lie in ``θ`` (after the priors, ``μ_ξ`` and ``Σ_ξ``)."""
        K, t = self.n_components, d * (d + 1) // 2
        i0 = K + K * d + K * t
        return slice(i0, i0 + K * d * d)

    def _gain_constraint(self, a: Array, d: int, margin: float) -> Array:
        """``−λ_i(A_k + A_kᵀ) − margin`` (K·d,), ≥ 0 when stable, of the flat gains ``a``."""
        A = a.reshape(self.n_components, d, d)
        eig = np.linalg.eigvalsh(A + np.transpose(A, (0, 2, 1)))
        out: Array = np.asarray(-eig - margin, dtype=np.float64).ravel()
        return out

    def _gain_constraint_jac(self, a: Array, d: int) -> Array:
        """Its Jacobian in ``a``, (K·d, K·d²): ``−dλ_i/dA = −2 v_i v_iᵀ`` (symmetric
        eigenvectors), block-diagonal over the components."""
        K = self.n_components
        A = a.reshape(K, d, d)
        _w, V = np.linalg.eigh(A + np.transpose(A, (0, 2, 1)))
        vv = -2.0 * np.einsum("kaj,kbj->kjab", V, V).reshape(K, d, d * d)  # row (k, j)
        jac = np.zeros((K * d, K * d * d))
        for k in range(K):
            jac[k * d : (k + 1) * d, k * d * d : (k + 1) * d * d] = vv[k]
        return jac

    def _stability(self, theta: Array, d: int, margin: float) -> Array:
        return self._gain_constraint(theta[self._a_slice(d)], d, margin)  # A alone plays a part

    def _stability_jac(self, theta: Array, d: int, margin: float) -> Array:
        """Jacobian of :meth:`_stability` in ``θ``: :meth:`_gain_constraint_jac` at ``A``."""
        sl = self._a_slice(d)
        jac = np.zeros((self.n_components * d, len(theta)))
        jac[:, sl] = self._gain_constraint_jac(theta[sl], d)
        return jac

    def _fit_gains(self, theta: Array, x: Array, v: Array, d: int) -> Array:
        """``θ`` with its ``A_k`` the best stable ones for its gates, by the MSE.

        With the priors, ``μ_ξ`` and ``Σ_ξ`` held, ``h_k(ξ)`` is fixed and ``f`` is linear
        in the ``A_k``: a convex problem (least squares under ``A_k + A_kᵀ ≼ −margin I``),
        which SLSQP solves to its optimum. The GMM's own ``A_k``, shifted into the feasible
        set, can start the full fit so far off that it ends with the gates flattened, a
        K-component fit no better than one linear DS.
        """
        K, sl = self.n_components, self._a_slice(d)
        pi, mu, sigma, _A = self._unpack(theta, d)
        h = _gates(pi, mu[:, :d], sigma[:, :d, :d], x)  # (K, n)
        n = len(x)

        def residual(a: Array) -> Array:  # f(ξ) − ξ̇ (n, d) with the gains a
            f = np.einsum("kn,knd->nd", h, x[None] @ np.transpose(a.reshape(K, d, d), (0, 2, 1)))
            out: Array = f - v
            return out

        def loss(a: Array) -> float:
            return float(0.5 * np.mean(np.sum(residual(a) ** 2, axis=1)))

        def grad(a: Array) -> Array:
            out: Array = np.einsum("kn,ni,nj->kij", h, residual(a), x).ravel() / n
            return out

        res = minimize(
            loss,
            theta[sl],
            jac=grad,
            method="SLSQP",
            constraints=[
                {
                    "type": "ineq",
                    "fun": lambda a: self._gain_constraint(a, d, 2 * self.margin),
                    "jac": lambda a: self._gain_constraint_jac(a, d),
                }
            ],
            options={"maxiter": 3 * self.max_iter, "ftol": self.tol},
        )
        if np.all(self._gain_constraint(res.x, d, self.margin) >= 0.0) and loss(res.x) < loss(
            theta[sl]
        ):
            fitted = theta.copy()
            fitted[sl] = res.x
            return fitted
        return theta

    # -- public -----------------------------------------------------------
    def fit(self, xi: Array, xi_dot: Array, name: str = "DS") -> SEDS:
        """Fit on samples ``ξ (n, d)`` m (attractor at 0) and ``ξ̇ (n, d)`` m/s.

        Raises
        ------
        VicError
            Fewer samples than 5 per parameter block, or no feasible fit.
        """
        if self.objective not in OBJECTIVES:
            raise VicError(
                f"{name}: SEDS objective {self.objective!r}, expected one of {OBJECTIVES}"
            )
        n, d = xi.shape
        if n < 10 * self.n_components:
            raise VicError(
                f"{name}: {n} samples, too few to fit a DS of {self.n_components} components "
                f"(need {10 * self.n_components})"
            )
        sel = np.unique(np.linspace(0, n - 1, min(n, self.max_samples)).round().astype(int))
        scale = float(np.sqrt(np.mean(np.sum(xi**2, axis=1)))) or 1.0
        x, v = xi[sel] / scale, xi_dot[sel] / scale
        if self.objective == "convex":
            return self._fit_convex(x, v, scale, name)
        best: tuple[float, Array, Array, int, bool] | None = None
        with threadpool_limits(limits=1):
            for i in range(self.n_init + 1):
                theta0 = self._init(
                    np.concatenate([x, v], axis=1), d, self.random_state + i, i == self.n_init
                )
                s_tri = self._s_tri
                theta0 = self._fit_gains(theta0, x, v, d)
                res = minimize(
                    self._loss,
                    theta0,
                    args=(x, v),
                    jac=self._mse_grad if self.objective == "mse" else None,
                    method="SLSQP",
                    # twice the margin while solving: SLSQP may end slightly outside
                    constraints=[
                        {
                            "type": "ineq",
                            "fun": self._stability,
                            "jac": self._stability_jac,
                            "args": (d, 2 * self.margin),
                        }
                    ],
                    options={"maxiter": self.max_iter, "ftol": self.tol},
                )
                for theta in (res.x, theta0):
                    if np.all(self._stability(theta, d, self.margin) >= 0.0):
                        f = self._loss(theta, x, v)
                        if best is None or f < best[0]:
                            best = (f, theta, s_tri, int(res.nit), bool(res.success))
                        break
        if best is None:
            raise VicError(f"{name}: SEDS found no stable fit")
        f, theta, self._s_tri, nit, success = best
        pi, mu, sigma, A = self._unpack(theta, d)
        self.priors_ = pi
        self.means_ = mu * scale
        self.covariances_ = sigma * scale**2
        self.A_ = A
        self.objective_ = float(f)
        self.n_iter_ = nit
        self.success_ = success
        return self

    def _fit_convex(self, x: Array, v: Array, scale: float, name: str) -> SEDS:
        """The ``"convex"`` fit on scaled samples (see the class)."""
        K, d = self.n_components, x.shape[1]
        with threadpool_limits(limits=1):
            band = _bands(np.linalg.norm(x, axis=1), K)
            gmm = GaussianMixture(
                K,
                covariance_type="full",
                reg_covar=1e-4,
                random_state=self.random_state,
                means_init=np.array([x[band == k].mean(axis=0) for k in range(K)]),
                tol=1e-5,
                max_iter=100,
            )
            with warnings.catch_warnings():  # a slow EM ridge: its gates are near still
                warnings.simplefilter("ignore", ConvergenceWarning)
                gmm.fit(x)
            order = np.argsort(-np.linalg.norm(gmm.means_, axis=1), kind="stable")
            pi, mu_x, s_x = gmm.weights_[order], gmm.means_[order], gmm.covariances_[order]
            h = _gates(pi, mu_x, s_x, x)
            A, _loss, nit = convex_gains(h, x, v, self.margin, self.ridge)
        f = np.einsum("kn,knd->nd", h, np.einsum("kij,nj->kni", A, x))
        res = v - f
        S = np.einsum("kn,ni,nj->kij", h, res, res) / np.maximum(h.sum(axis=1), 1e-12)[
            :, None, None
        ] + 1e-4 * np.eye(d)
        mu, sigma = _joint(mu_x, s_x, A, S)
        self.priors_ = pi
        self.means_ = mu * scale
        self.covariances_ = sigma * scale**2
        self.A_ = A
        self.objective_ = float(0.5 * np.mean(np.sum(res**2, axis=1)))
        self.n_iter_ = nit
        self.success_ = True
        if not np.all(self._gain_constraint(A.ravel(), d, self.margin) >= 0.0):
            raise VicError(f"{name}: SEDS found no stable fit")  # pragma: no cover
        return self

    def predict(self, xi: Array) -> Array:
        """``ξ̇ = f(ξ)``, shape (n, d), m/s, for ``ξ (n, d)`` m in the attractor's frame."""
        return seds_velocity(self.priors_, self.means_, self.covariances_, np.atleast_2d(xi))

    def rollout(self, xi0: Array, dt: float, n_steps: int) -> Array:
        """Euler rollout from ``ξ0 (d,)``: shape (n_steps + 1, d), m."""
        out = np.empty((n_steps + 1, len(xi0)))
        out[0] = xi0
        for i in range(n_steps):
            out[i + 1] = out[i] + dt * self.predict(out[i][None])[0]
        return out


def convex_gains(
    h: Array, x: Array, v: Array, margin: float, ridge: float, max_iter: int = 2000
) -> tuple[Array, float, int]:
    """The gains ``A_k (K, d, d)`` of the gates ``h (K, n)``: the minimiser of ::

        ½ mean‖Σ_k h_k A_k ξ − ξ̇‖² + ½ ridge Σ_k ‖A_k + c I‖²_F
        s.t. A_k + A_kᵀ ≼ −2 margin I,

    ``c = max(−Σ ξ·ξ̇ / Σ ξ·ξ, margin)`` the best isotropic gain (feasible itself). The
    objective is strictly convex and the set convex: one solution, which SLSQP reaches
    (``ftol`` 1e-15). Without the ridge a gate that sees a straight stretch of the path
    leaves its gain across the path free, and where the solver stops there (so the DS off
    the path) would depend on rounding. Returns the gains, the objective and SLSQP's
    iterations; when SLSQP ends outside the constraint, the feasible ``−c I`` is kept.
    """
    K, (n, d) = h.shape[0], x.shape
    c = max(-float(np.sum(x * v)) / max(float(np.sum(x * x)), 1e-300), margin)
    ref = np.tile(-c * np.eye(d), (K, 1, 1)).ravel()
    tool = SEDS(K, margin=margin)

    def residual(a: Array) -> Array:
        f = np.einsum("kn,knd->nd", h, np.einsum("kij,nj->kni", a.reshape(K, d, d), x))
        out: Array = f - v
        return out

    def loss(a: Array) -> float:
        return float(0.5 * np.mean(np.sum(residual(a) ** 2, axis=1))) + 0.5 * ridge * float(
            np.sum((a - ref) ** 2)
        )

    def grad(a: Array) -> Array:
        out: Array = np.einsum("kn,ni,nj->kij", h, residual(a), x).ravel() / n
        return out + ridge * (a - ref)

    res = minimize(
        loss,
        ref,
        jac=grad,
        method="SLSQP",
        constraints=[
            {
                "type": "ineq",
                "fun": lambda a: tool._gain_constraint(a, d, 2 * margin),
                "jac": lambda a: tool._gain_constraint_jac(a, d),
            }
        ],
        options={"maxiter": max_iter, "ftol": 1e-15},
    )
    a = res.x if np.all(tool._gain_constraint(res.x, d, margin) >= 0.0) else ref
    return a.reshape(K, d, d), loss(a), int(res.nit)


def fit_auto(
    xi: Array, xi_dot: Array, margin: float, random_state: int = 0, name: str = "DS"
) -> tuple[SEDS, dict[int, float]]:
    """The ``"convex"`` SEDS of the fewest components in :data:`K_AUTO` whose velocity MSE
    is within :data:`K_BAND` of the least, and every K's MSE (scaled units).

    A K whose fit the samples cannot carry (fewer than 10 per component) is not tried.

    Raises
    ------
    VicError
        Too few samples for one component.
    """
    fits: dict[int, SEDS] = {}
    for k in K_AUTO:
        if len(xi) < 10 * k:
            break
        fits[k] = SEDS(k, "convex", margin=margin, random_state=random_state).fit(
            xi, xi_dot, name=name
        )
    if not fits:
        SEDS(1, "convex", margin=margin).fit(xi, xi_dot, name=name)  # raises: too few
    scores = {k: m.objective_ for k, m in fits.items()}
    best = min(scores.values())
    k = min(k for k, s in scores.items() if s <= (1.0 + K_BAND) * best)
    return fits[k], scores
