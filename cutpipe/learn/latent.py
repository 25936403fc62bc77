"""The latent model: standardised features of the demos and PCA (docs/method.md §4).

Features per sample (12): position ``x, y, z`` (m); orientation as the rotation
vector ``log_q(q ⊗ conj(q̄))`` relative to the scenario's mean orientation
``q̄`` (rad), never raw quaternion components; wrench ``fx … tz`` (N, N·m).
Each feature is centred and divided by its standard deviation over all L·M
samples; a constant feature (a planar motion, no wrench, a fixed orientation)
keeps scale 1, so nothing is divided by zero, and is listed in
``constant_features_``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from sklearn.decomposition import PCA

from cutpipe.core.frames import (
    quat_angle,
    quat_conj,
    quat_from_rotvec,
    quat_mean,
    quat_mul,
    rotvec_from_quat,
)

__all__ = ["FEATURES", "LatentPCA", "features_from_demos", "pose_wrench_from_features"]

Array = NDArray[np.float64]

FEATURES = ("x", "y", "z", "rx", "ry", "rz", "fx", "fy", "fz", "tx", "ty", "tz")

#: A feature whose standard deviation is below this (in its own unit) is constant.
CONSTANT_STD = 1e-12


def features_from_demos(x_world: Array, quat_wxyz: Array, wrench: Array, q_mean: Array) -> Array:
    """Stack the features of samples, shape (..., 12).

    Parameters
    ----------
    x_world : array, shape (..., 3), m
    quat_wxyz : array, shape (..., 4)
    wrench : array, shape (..., 6), N and N·m
    q_mean : array, shape (4,), the scenario's mean orientation
    """
    r = rotvec_from_quat(quat_mul(quat_wxyz, quat_conj(q_mean)))
    return np.concatenate([x_world, r, wrench], axis=-1)


def pose_wrench_from_features(h: Array, q_mean: Array) -> tuple[Array, Array, Array]:
    """Inverse of :func:`features_from_demos`.

    Returns
    -------
    x (..., 3) m, quat_wxyz (..., 4) renormalised, wrench (..., 6)
    """
    q = quat_mul(quat_from_rotvec(h[..., 3:6]), q_mean)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return h[..., 0:3].copy(), q, h[..., 6:12].copy()


class LatentPCA:
    """PCA of the standardised demo features, with deterministic component signs.

    Parameters
    ----------
    n_components : int
        Latent dimension d (at most 12).

    Attributes
    ----------
    quat_mean_ : array, shape (4,)
        Mean orientation of all samples.
    feature_mean_, feature_scale_ : array, shape (12,)
        Standardisation (feature units; scale 1 for a constant feature).
    constant_features_ : list of str
    components_ : array, shape (d, 12)
        Principal axes in standardised units; each axis's largest-magnitude
        entry is positive (fixes the sign so reruns are identical).
    mean_ : array, shape (12,)
        PCA mean of the standardised features (zero up to rounding).
    explained_variance_ratio_ : array, shape (d,)
    """

    def __init__(self, n_components: int) -> None:
        self.n_components = n_components

    def fit(self, x_world: Array, quat_wxyz: Array, wrench: Array) -> LatentPCA:
        """Fit on samples ``x_world (n, 3)``, ``quat_wxyz (n, 4)``, ``wrench (n, 6)``."""
        self.quat_mean_ = quat_mean(quat_wxyz, axis=0)
        h = features_from_demos(x_world, quat_wxyz, wrench, self.quat_mean_)
        self.feature_mean_ = h.mean(axis=0)
        std = h.std(axis=0)
        const = std < CONSTANT_STD
        self.feature_scale_ = np.where(const, 1.0, std)
        self.constant_features_ = [f for f, c in zip(FEATURES, const, strict=True) if c]
        hs = (h - self.feature_mean_) / self.feature_scale_
        pca = PCA(n_components=self.n_components, svd_solver="full").fit(hs)
        comps = pca.components_.copy()
        signs = np.sign(comps[np.arange(len(comps)), np.argmax(np.abs(comps), axis=1)])
        self.components_ = comps * signs[:, None]
        self.mean_ = pca.mean_.copy()
        self.explained_variance_ratio_ = pca.explained_variance_ratio_.copy()
        self.all_explained_variance_ratio_ = _full_ratio(hs)
        return self

    def transform(self, x_world: Array, quat_wxyz: Array, wrench: Array) -> Array:
        """Latent coordinates z, shape (n, d)."""
        h = features_from_demos(x_world, quat_wxyz, wrench, self.quat_mean_)
        out: Array = (
            (h - self.feature_mean_) / self.feature_scale_ - self.mean_
        ) @ self.components_.T
        return out

    def inverse_transform(self, z: Array) -> tuple[Array, Array, Array]:
        """Decode ``z (n, d)`` to ``(x (n, 3) m, quat_wxyz (n, 4) renormalised, wrench (n, 6))``."""
        h = (z @ self.components_ + self.mean_) * self.feature_scale_ + self.feature_mean_
        return pose_wrench_from_features(h, self.quat_mean_)

    def recon_errors(self, x_world: Array, quat_wxyz: Array, wrench: Array) -> tuple[float, float]:
        """Mean position (m) and orientation (rad) error of encode-decode of the samples."""
        x, q, _ = self.inverse_transform(self.transform(x_world, quat_wxyz, wrench))
        return (
            float(np.mean(np.linalg.norm(x - x_world, axis=-1))),
            float(np.mean(quat_angle(q, quat_wxyz))),
        )


def _full_ratio(hs: Array) -> Array:
    """Explained variance ratio of every component of standardised features (for reports)."""
    s = np.linalg.svd(hs - hs.mean(axis=0), compute_uv=False)
    var = s**2
    total = var.sum()
    out: Array = var / total if total > 0 else np.zeros_like(var)
    return out


def choose_latent_dim(
    x_world: Array, quat_wxyz: Array, wrench: Array, tol_m: float, tol_rad: float
) -> tuple[int, list[dict[str, float]]]:
    """Smallest d whose PCA reconstructs the samples within ``tol_m`` and ``tol_rad``.

    Returns
    -------
    d, trace : the chosen dimension (12 when none is within tolerance), and
        ``{"d", "recon_m", "recon_rad"}`` for every dimension tried.
    """
    trace: list[dict[str, float]] = []
    n_max = min(len(FEATURES), len(x_world))
    for d in range(1, n_max + 1):
        m, rad = (
            LatentPCA(d).fit(x_world, quat_wxyz, wrench).recon_errors(x_world, quat_wxyz, wrench)
        )
        trace.append({"d": d, "recon_m": m, "recon_rad": rad})
        if m <= tol_m and rad <= tol_rad:
            return d, trace
    return n_max, trace
