"""The quality report of a skill, in the form of the paper's Table 1, and its parts."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import quat_angle, quat_mean
from cutpipe.learn.demos import DemoSet
from cutpipe.learn.latent import FEATURES
from cutpipe.learn.model import LatentReference
from cutpipe.learn.names import QUALITY_SCALARS

__all__ = ["QUALITY_SCALARS", "latent_quality"]


Array = NDArray[np.float64]


def latent_quality(model: LatentReference, demos: DemoSet) -> dict[str, Any]:
    """Table-1 figures of one latent model against its demos.

    Returns
    -------
    dict
        ``latent_dim``; ``pca_weights`` (feature -> loading of each kept
        component, standardised units); ``explained_ratio`` (kept dims, total)
        and ``explained_ratio_per_dim``; ``pe_avg_m`` / ``oe_avg_rad``, the
        paper's PE_avg and OE_avg: mean distance / angle of the GMR reference
        at each sample time to every demo's sample (spread of the demos plus
        model loss); split apart: ``pca_recon_m`` / ``pca_recon_rad``, mean
        encode-decode error of the demos, and ``gmr_vs_mean_m`` /
        ``gmr_vs_mean_rad``, the GMR reference against the pointwise mean of
        the aligned demos (quaternion mean for orientation); ``n_components``;
        ``constant_features``.
    """
    pca = model.pca
    x_ref, q_ref, _ = model.reference(demos.t_common)
    x, q = demos.x_world, demos.quat_wxyz
    recon_m, recon_rad = pca.recon_errors(
        x.reshape(-1, 3), q.reshape(-1, 4), demos.wrench_flange.reshape(-1, 6)
    )
    x_mean = x.mean(axis=0)
    q_avg = quat_mean(q, axis=0)
    return {
        "latent_dim": int(pca.n_components),
        "pca_weights": {
            f: [float(c) for c in pca.components_[:, j]] for j, f in enumerate(FEATURES)
        },
        "explained_ratio": float(np.sum(pca.explained_variance_ratio_)),
        "explained_ratio_per_dim": [float(r) for r in pca.explained_variance_ratio_],
        "pe_avg_m": float(np.mean(np.linalg.norm(x - x_ref[None], axis=-1))),
        "oe_avg_rad": float(np.mean(quat_angle(q, q_ref[None]))),
        "pca_recon_m": recon_m,
        "pca_recon_rad": recon_rad,
        "gmr_vs_mean_m": float(np.mean(np.linalg.norm(x_ref - x_mean, axis=-1))),
        "gmr_vs_mean_rad": float(np.mean(quat_angle(q_ref, q_avg))),
        "n_components": int(model.gmm.n_components),
        "constant_features": list(pca.constant_features_),
    }
