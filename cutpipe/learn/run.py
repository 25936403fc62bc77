"""The runner of the fit stage: open the aligned set, fit, write the skill into the store."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store, open_artifact
from cutpipe.core.config import Config
from cutpipe.core.progress import Progress
from cutpipe.learn.params import FitParams, fit_params
from cutpipe.learn.stage import calibration_hash, fit
from cutpipe.vic.params import VicParams, vic_params

__all__ = ["FIT_VERSION", "fit_stage_params", "run_fit"]

#: Bumped when the stage's output changes for the same inputs and parameters.
FIT_VERSION = 2


def fit_stage_params(params: FitParams, vic: VicParams | None = None) -> dict[str, Any]:
    """Everything that determines the skill artifact (hashed into its key)."""
    out: dict[str, Any] = {"fit": {**params.as_dict(), "version": FIT_VERSION}}
    if vic is not None and vic.enabled:
        out["vic"] = asdict(vic)
    return out


def run_fit(
    store: Store,
    aligned: Path,
    config: Config,
    latent_dim: str | int | None = None,
    components: str | int | None = None,
    progress: Progress | None = None,
) -> tuple[Artifact, bool]:
    """Fit a skill from an ``aligned_set`` artifact folder.

    Parameters
    ----------
    store : Store
    aligned : Path
        An ``aligned_set`` artifact folder (or its manifest).
    config : Config
        Its ``[fit]`` table is used.
    latent_dim, components : optional
        Overrides of ``[fit] latent_dim`` ("auto" or N) and ``components``
        (K, "auto", "bic" or "paper").
    progress : Progress, optional

    Returns
    -------
    artifact, skipped : skipped is True when an identical skill was reused
    """
    params = fit_params(config, latent_dim, components)
    vic = vic_params(config)
    art = open_artifact(Path(aligned), "aligned_set")
    inputs = {"aligned_set": InputRef(str(aligned), art.content_hash)}
    cal = calibration_hash(art)
    if cal is not None:
        ref = art.manifest["inputs"]["calibration"]
        inputs["calibration"] = InputRef(str(ref.get("path", "")), cal)
    prog = progress or Progress()

    def compute() -> ArtifactData:
        prog.start("fit", 1)
        data = fit(art, params, vic)
        prog.advance(1)
        return data

    return store.run("skill", fit_stage_params(params, vic), inputs, compute)
