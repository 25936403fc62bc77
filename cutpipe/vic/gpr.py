"""Force → damping: Gaussian process regression (scikit-learn's), stored as data, no pickle.

Kernel ``C · RBF(ℓ_x, ℓ_y, ℓ_z) + White(σ²)`` on the force (N), the three
damping semi-axes as outputs (``normalize_y``: per-output mean and scale).
Its five hyper-parameters are fitted by sklearn (marginal likelihood, L-BFGS-B);
the model keeps its training set and hyper-parameters, from which the mean —
and the predictive variance — are recomputed with numpy alone
(:func:`gpr_mean`; ``cutpipe/skill_runtime.py`` does the same).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from cutpipe.vic.errors import VicError

__all__ = ["N_HYPER", "GPRModel", "fit_gpr", "gpr_mean", "training_solve"]

Array = NDArray[np.float64]

#: Hyper-parameters of the kernel: C, three length scales, the white noise.
N_HYPER = 5
#: sklearn's default jitter ``alpha`` added to the training kernel's diagonal.
JITTER = 1e-10


def _rbf(a: Array, b: Array, scale: Array) -> Array:
    d = (a[:, None, :] - b[None, :, :]) / scale
    out: Array = np.exp(-0.5 * np.sum(d * d, axis=2))
    return out


def training_solve(m: GPRModel) -> tuple[Array, Array]:
    """The training kernel's Cholesky factor ``L`` (n, n) and ``α = K⁻¹ ỹ`` (n, q), ``ỹ`` the
    normalised outputs: what every prediction of the GPR reuses."""
    K = m.constant * _rbf(m.x_train, m.x_train, m.length_scale)
    K[np.diag_indices_from(K)] += m.noise + JITTER
    L: Array = np.asarray(np.linalg.cholesky(K), dtype=np.float64)
    yn = (m.y_train - m.y_mean) / m.y_std
    alpha: Array = np.linalg.solve(L.T, np.linalg.solve(L, yn))
    return L, alpha


def gpr_mean(
    x_train: Array,
    y_train: Array,
    constant: float,
    length_scale: Array,
    noise: float,
    y_mean: Array,
    y_std: Array,
    x: Array,
) -> tuple[Array, Array]:
    """Posterior mean (n, q) and predictive variance (n, q) at ``x (n, p)`` (as sklearn's:
    the variance of a new observation, white noise included)."""
    m = GPRModel(x_train, y_train, constant, length_scale, noise, y_mean, y_std)
    L, alpha = training_solve(m)
    Ks = constant * _rbf(x, x_train, length_scale)
    mean = Ks @ alpha * y_std + y_mean
    v = np.linalg.solve(L, Ks.T)
    var_n = np.maximum(constant + noise - np.sum(v * v, axis=0), 0.0)
    return mean, var_n[:, None] * y_std[None] ** 2


@dataclass(frozen=True, eq=False)
class GPRModel:
    """A fitted GPR as data.

    Attributes
    ----------
    x_train : array, shape (n, 3), N
    y_train : array, shape (n, 3), N·s/m
    constant : float
    length_scale : array, shape (3,), N
    noise : float
        White-noise level (normalised output units).
    y_mean, y_std : array, shape (3,), N·s/m
    """

    x_train: Array
    y_train: Array
    constant: float
    length_scale: Array
    noise: float
    y_mean: Array
    y_std: Array

    def predict(self, x: Array, return_var: bool = False) -> Array | tuple[Array, Array]:
        """Mean (n, 3) N·s/m (and variance, (N·s/m)²) at forces ``x (n, 3)`` N."""
        mean, var = gpr_mean(
            self.x_train, self.y_train, self.constant, self.length_scale, self.noise,
            self.y_mean, self.y_std, np.atleast_2d(x),
        )  # fmt: skip
        return (mean, var) if return_var else mean

    def arrays(self, prefix: str = "gpr") -> dict[str, Array]:
        """The skill file's arrays, ``{prefix}_{field}`` (the scalars as 0-d arrays)."""
        return {
            f"{prefix}_{f.name}": np.asarray(getattr(self, f.name), dtype=np.float64)
            for f in fields(self)
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Array], prefix: str = "gpr") -> GPRModel:
        """The model :meth:`arrays` wrote (the scalars back as floats)."""

        def get(name: str) -> Array:
            return np.asarray(arrays[f"{prefix}_{name}"], dtype=np.float64)

        return cls(
            get("x_train"), get("y_train"), float(get("constant")), get("length_scale"),
            float(get("noise")), get("y_mean"), get("y_std"),
        )  # fmt: skip


def fit_gpr(
    x: Array, y: Array, name: str, max_points: int = 200, random_state: int = 0
) -> GPRModel:
    """Fit on ``x (n, 3)`` N, ``y (n, 3)`` N·s/m (evenly subsampled to ``max_points``).

    Raises
    ------
    VicError
        Fewer points than the kernel's hyper-parameters, or non-finite values.
    """
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    n = len(x)
    if n < N_HYPER:
        raise VicError(
            f"{name}: {n} points, fewer than the GPR's {N_HYPER} hyper-parameters; "
            "give demos with more contact samples"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise VicError(f"{name}: non-finite force or damping samples")
    sel = np.unique(np.linspace(0, n - 1, min(n, max_points)).round().astype(int))
    xs, ys = x[sel], y[sel]
    spread = np.maximum(xs.std(axis=0), 0.1)
    kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(spread, (1e-2, 1e3)) + WhiteKernel(
        1e-2, (1e-8, 1.0)
    )
    g = GaussianProcessRegressor(kernel, normalize_y=True, random_state=random_state)
    with warnings.catch_warnings():
        # Two bounds are answers, not failures: the noise at its floor (damping that is an
        # exact law of the force, as a model-written topic such as the generator's is) and a
        # length scale at its ceiling (a force axis the damping does not depend on). Any
        # other bound sklearn warns about (a length scale at its floor: overfitting) still
        # reaches the user.
        warnings.filterwarnings("ignore", r".*k2__noise_level is close to the specified lower")
        warnings.filterwarnings("ignore", r".*k1__k2__length_scale is close to the specified upper")
        g.fit(xs, ys)
    k = g.kernel_
    y_std = np.asarray(g._y_train_std, dtype=np.float64) * np.ones(ys.shape[1])
    y_mean = np.asarray(g._y_train_mean, dtype=np.float64) * np.ones(ys.shape[1])
    return GPRModel(
        xs.astype(np.float64),
        ys.astype(np.float64),
        float(k.k1.k1.constant_value),
        np.asarray(k.k1.k2.length_scale, dtype=np.float64) * np.ones(xs.shape[1]),
        float(k.k2.noise_level),
        y_mean,
        y_std,
    )
