"""``cutpipe fit``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cutpipe.cli.common import (
    ConfigOpt,
    JsonOpt,
    OutOpt,
    PrintPathOpt,
    emit,
    load_checked_config,
    progress_bar,
)


def fit(
    aligned: Annotated[
        Path,
        typer.Argument(help="An `aligned_set` artifact folder (cutpipe's or another program's)."),
    ],
    out: OutOpt,
    config: ConfigOpt = None,
    latent_dim: Annotated[
        str | None,
        typer.Option(
            "--latent-dim",
            help="PCA dimension: auto (default, [fit] tolerances) or N; 1 is the paper's.",
        ),
    ] = None,
    components: Annotated[
        str | None,
        typer.Option(
            "--components",
            help="GMM components on [t, z]: auto (default: the smallest K within [fit] "
            "gmr_tol_m of the demos' mean), K, bic, or paper (K = 10, k-means + EM).",
        ),
    ] = None,
    as_json: JsonOpt = False,
    print_path: PrintPathOpt = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Learn a skill from the aligned demos of one scenario.

    PCA latent model, GMM-GMR reference, quaternion DMP, feed-forward wrench
    and admittance gains, in one `skill` artifact.

    Example:

    \b
        cutpipe fit out/store/aligned_set-* --out out/store --components paper
    """
    from cutpipe.core.artifacts import Store
    from cutpipe.learn.run import run_fit
    from cutpipe.learn.summary import summarize

    cfg = load_checked_config(config)
    with progress_bar(quiet) as progress:
        art, skipped = run_fit(Store(out), aligned, cfg, latent_dim, components, progress)
    s = summarize(art)
    p = s["quality_1d"]
    lines = [
        f"{'reused' if skipped else 'wrote'} skill from {aligned}",
        f"  latent dim {s['latent_dim']} (explained {s['explained_ratio']:.1%}), "
        f"{s['n_components']} GMM components ({s['components_rule']}, {s['gmm_method']})",
        f"  PE_avg {s['pe_avg_m'] * 1e3:.2f} mm, OE_avg {s['oe_avg_rad']:.4f} rad "
        f"(1-D: {p['pe_avg_m'] * 1e3:.2f} mm, {p['oe_avg_rad']:.4f} rad, explained "
        f"{p['explained_ratio']:.1%})",
        f"  PCA encode-decode {s['pca_recon_m'] * 1e3:.3f} mm, {s['pca_recon_rad']:.4f} rad; "
        f"GMR vs mean {s['gmr_vs_mean_m'] * 1e3:.3f} mm, {s['gmr_vs_mean_rad']:.4f} rad",
        f"  DMP {s['n_basis']} basis, tau {s['tau_s']:.3f} s, rollout RMSE "
        f"{s['rollout_rmse_m'] * 1e3:.4f} mm, goal error {s['goal_error_m'] * 1e3:.4f} mm",
    ]
    lines += [f"  warning: {w}" for w in s["warnings"]]
    emit({"skipped": skipped, **s}, art.path, as_json, lines, print_path)
