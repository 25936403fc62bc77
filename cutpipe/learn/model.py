"""PCA + GMM-GMR of one aligned set: the reference X_ref, Q_ref, F_ref (docs/method.md §4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import continuous_quat_signs
from cutpipe.learn.demos import DemoSet
from cutpipe.learn.errors import FitError
from cutpipe.learn.gmr import TimeGMM
from cutpipe.learn.latent import LatentPCA, choose_latent_dim
from cutpipe.learn.params import PAPER_COMPONENTS, FitParams

__all__ = ["LatentReference", "fit_latent_reference", "min_samples"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LatentReference:
    """A fitted latent model and its decoder.

    Attributes
    ----------
    pca : LatentPCA
    gmm : TimeGMM
    dim_trace : list of dict
        Encode-decode errors of each latent dimension tried by ``auto`` (else empty).
    bic_trace : list of dict
        ``{"k", "bic", "gmr_vs_mean_m", "em"}`` of each GMM fitted by ``bic`` or ``auto``
        (else empty); ``em`` 1 when EM ran.
    """

    pca: LatentPCA
    gmm: TimeGMM
    dim_trace: list[dict[str, float]]
    bic_trace: list[dict[str, float]]

    def reference(self, t: Array) -> tuple[Array, Array, Array]:
        """Decode the GMR at times ``t (n,)`` s: X_ref (n, 3) m, Q_ref (n, 4), F_ref (n, 6).

        Q_ref is renormalised and sign-continuous along ``t``.
        """
        x, q, f = self.pca.inverse_transform(self.gmm.predict(t))
        return x, continuous_quat_signs(q), f


def min_samples(n_components: int, latent_dim: int) -> int:
    """Least samples for K full-covariance components on ``[t, z]`` (d + 1 dims): K (d + 2)."""
    return n_components * (latent_dim + 2)


def fit_latent_reference(
    demos: DemoSet, params: FitParams, where: str, latent_dim: int | None = None
) -> LatentReference:
    """Fit PCA on the concatenated demos, then the GMM on ``[t, z]``.

    Parameters
    ----------
    demos : DemoSet
    params : FitParams
    where : str
        The input's name, for messages.
    latent_dim : int, optional
        Overrides ``params.latent_dim`` (the quality report's 1-D model).

    Raises
    ------
    FitError
        Too few samples for the requested components (saying how many are needed).
    """
    x = demos.x_world.reshape(-1, 3)
    q = demos.quat_wxyz.reshape(-1, 4)
    f = demos.wrench_flange.reshape(-1, 6)
    t = demos.t.reshape(-1)
    key = np.tile(np.arange(demos.n_samples, dtype=np.float64), demos.n_demos)  # aligned index
    n = len(t)
    want = params.latent_dim if latent_dim is None else latent_dim
    dim_trace: list[dict[str, float]] = []
    if want == "auto":
        d, dim_trace = choose_latent_dim(x, q, f, params.recon_tol_m, params.recon_tol_rad)
    else:
        d = int(want)
        if d > 12:
            raise FitError(f"{where}: latent dimension {d} exceeds the 12 features")
    pca = LatentPCA(d).fit(x, q, f)
    z = pca.transform(x, q, f)
    bic_trace: list[dict[str, float]] = []
    if params.components in ("bic", "auto"):
        ks = [k for k in range(params.bic_min, params.bic_max + 1) if min_samples(k, d) <= n]
        if not ks:
            raise FitError(
                f"{where}: {n} samples ({demos.n_demos} demos x {demos.n_samples}) are too few "
                f"for {params.bic_min} GMM components on [t, z] ({d + 1}-D): need at least "
                f"{min_samples(params.bic_min, d)}"
            )
        gmm = _search_k(demos, pca, (t, z, key), ks, params, bic_trace)
    else:
        k = PAPER_COMPONENTS if params.components == "paper" else int(params.components)
        if n < min_samples(k, d):
            raise FitError(
                f"{where}: {n} samples ({demos.n_demos} demos x {demos.n_samples}) are too few "
                f"for {k} GMM components on [t, z] ({d + 1}-D): need at least "
                f"{min_samples(k, d)} (K x (latent_dim + 2)); record more demos or lower "
                "--components / --latent-dim"
            )
        gmm = TimeGMM(k, params.reg_covar, params.random_state, params.gmm_method).fit(t, z, key)
    return LatentReference(pca, gmm, dim_trace, bic_trace)


def gmr_vs_mean_m(pca: LatentPCA, gmm: TimeGMM, demos: DemoSet) -> float:
    """Mean distance (m) of the decoded GMR reference to the pointwise mean of the demos."""
    x_ref, _, _ = pca.inverse_transform(gmm.predict(demos.t_common))
    return float(np.mean(np.linalg.norm(x_ref - demos.x_world.mean(axis=0), axis=-1)))


def _search_k(
    demos: DemoSet,
    pca: LatentPCA,
    samples: tuple[Array, Array, Array],
    ks: list[int],
    params: FitParams,
    trace: list[dict[str, float]],
) -> TimeGMM:
    """The GMM of ``"bic"`` (least BIC over ``ks``) or ``"auto"`` (smallest K within tolerance).

    ``samples`` are ``t (n,)`` s, ``z (n, d)`` and the aligned index ``key (n,)``.

    ``trace`` receives ``{"k", "bic", "gmr_vs_mean_m", "em"}`` for every GMM fitted;
    ``"auto"`` stops at the first K within ``params.gmr_tol_m`` and otherwise keeps the
    closest. With ``gmm = "slices_em"`` it first walks K on the time slices alone (no EM,
    milliseconds each, ``em`` 0) up to the first K they bring within the tolerance, and
    runs EM (``em`` 1) from that K on: EM moves components into the contact and needs
    at least as many as the slices; the K below are not worth its time.
    """
    t, z, key = samples
    method = params.gmm_method
    todo = list(ks)
    if params.components == "auto" and method == "slices_em":
        for i, k in enumerate(ks):
            g = TimeGMM(k, params.reg_covar, params.random_state, "slices").fit(t, z, key)
            err = gmr_vs_mean_m(pca, g, demos)
            trace.append({"k": k, "bic": g.bic_, "gmr_vs_mean_m": err, "em": 0.0})
            if err <= params.gmr_tol_m:
                todo = ks[i:]
                break
        else:
            todo = ks[-1:]
    fits, rows = [], []
    for k in todo:
        g = TimeGMM(k, params.reg_covar, params.random_state, method).fit(t, z, key)
        err = gmr_vs_mean_m(pca, g, demos)
        fits.append(g)
        rows.append({"k": k, "bic": g.bic_, "gmr_vs_mean_m": err, "em": float(method != "slices")})
        trace.append(rows[-1])
        if params.components == "auto" and err <= params.gmr_tol_m:
            return g
    rule = "bic" if params.components == "bic" else "gmr_vs_mean_m"
    return fits[int(np.argmin([row[rule] for row in rows]))]
