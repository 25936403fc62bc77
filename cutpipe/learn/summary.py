"""The summary of a skill artifact that ``cutpipe inspect SKILL --json`` prints."""

from __future__ import annotations

from typing import Any

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.learn.names import QUALITY_SCALARS

__all__ = ["SUMMARY_KEYS", "summarize"]

#: The keys of the summary, as the issue names them.
SUMMARY_KEYS = (
    "latent_dim",
    *QUALITY_SCALARS,
    "n_components",
    "n_basis",
    "tau_s",
    "rollout_rmse_m",
)


def summarize(art: Artifact) -> dict[str, Any]:
    """Quality and DMP figures of a skill (metres, radians, seconds).

    Returns
    -------
    dict
        :data:`SUMMARY_KEYS`, plus ``gmm_method`` (how the GMM was built) and
        ``components_rule`` (``[fit] components``: K, ``"auto"``, ``"bic"`` or
        ``"paper"``), ``rollout_rmse_rad``, ``goal_error_m``,
        ``quality_1d`` (the paper's 1-D setting: ``latent_dim``,
        ``explained_ratio``, ``pe_avg_m``, ``oe_avg_rad``, ``pca_recon_m``,
        ``pca_recon_rad``, ``gmr_vs_mean_m``, ``gmr_vs_mean_rad``),
        ``constant_features`` and ``warnings``.
    """
    if art.kind != "skill":
        raise ArtifactError(f"{art.path}: expected a skill artifact, got {art.kind}")
    report = art.report
    if not isinstance(report, dict) or not {"quality", "dmp", "quality_1d"} <= set(report):
        raise ArtifactError(
            f"{art.path / 'manifest.json'}: its report has no quality figures "
            "(a skill of another program?); refit it with cutpipe fit for them"
        )
    q, dmp = report["quality"], report["dmp"]
    out: dict[str, Any] = {k: q[k] for k in ("latent_dim", *QUALITY_SCALARS, "n_components")}
    # Skills fitted before the GMM method was selectable were all K = 10 k-means + EM.
    gmm = report.get("gmm", {})
    out["gmm_method"] = gmm.get("method", "kmeans_em")
    out["components_rule"] = gmm.get("components", 10)
    out.update(
        n_basis=dmp["n_basis"],
        tau_s=dmp["tau_s"],
        rollout_rmse_m=dmp["rollout_rmse_m"],
        rollout_rmse_rad=dmp["rollout_rmse_rad"],
        goal_error_m=dmp["goal_error_m"],
    )
    out["quality_1d"] = {k: report["quality_1d"][k] for k in ("latent_dim", *QUALITY_SCALARS)}
    out["constant_features"] = q["constant_features"]
    out["warnings"] = report.get("warnings", [])
    return out
