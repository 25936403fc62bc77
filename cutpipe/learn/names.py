"""Names the skill's figures go by: light (no numerics), for summaries and the CLI."""

from __future__ import annotations

__all__ = ["QUALITY_SCALARS"]

#: The scalar figures of the quality report (the paper's Table 1 and their split).
QUALITY_SCALARS = (
    "explained_ratio",
    "pe_avg_m",
    "oe_avg_rad",
    "pca_recon_m",
    "pca_recon_rad",
    "gmr_vs_mean_m",
    "gmr_vs_mean_rad",
)
