"""The summary of a skill artifact that ``cutpipe inspect SKILL --json`` prints."""

from __future__ import annotations

from typing import Any

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.fields import field, optional_field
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
    m, where = art.manifest, art.path

    def one(dotted: str) -> Any:  # a figure of the report: a number (or null) or a list
        value = field(m, f"report.{dotted}", object, where)
        if not isinstance(value, int | float | list | str | type(None)) or isinstance(value, bool):
            raise ArtifactError(f"{where}/manifest.json: report.{dotted} is no figure (edited?)")
        return value

    scalars = ("latent_dim", *QUALITY_SCALARS)
    out: dict[str, Any] = {k: one(f"quality.{k}") for k in (*scalars, "n_components")}
    # Skills fitted before the GMM method was selectable were all K = 10 k-means + EM.
    out["gmm_method"] = optional_field(m, "report.gmm.method", str, where, "kmeans_em")
    out["components_rule"] = optional_field(m, "report.gmm.components", object, where, 10)
    out.update(
        {k: one(f"dmp.{k}") for k in ("n_basis", "tau_s", "rollout_rmse_m", "rollout_rmse_rad")}
    )
    out["goal_error_m"] = one("dmp.goal_error_m")
    out["quality_1d"] = {k: one(f"quality_1d.{k}") for k in scalars}
    out["constant_features"] = field(m, "report.quality.constant_features", list, where)
    out["warnings"] = optional_field(m, "report.warnings", list, where, [])
    return out
