"""The ``fit`` stage: an ``aligned_set`` artifact in, a ``skill`` artifact out.

Pure apart from reading its input artifact: no writing, no printing.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from cutpipe.core.artifacts import Artifact, ArtifactData
from cutpipe.core.config import MAX_SAMPLES
from cutpipe.core.errors import ConfigError
from cutpipe.core.fields import inputs
from cutpipe.core.frames import quat_angle
from cutpipe.learn.demos import DemoSet, demo_set_from_table
from cutpipe.learn.dmp import PhaseDMP, phase
from cutpipe.learn.model import fit_latent_reference
from cutpipe.learn.params import K_NUMBERS, FitParams
from cutpipe.learn.quality import QUALITY_SCALARS, latent_quality
from cutpipe.learn.skill import skill_arrays
from cutpipe.vic.errors import VicError
from cutpipe.vic.fit import fit_vic
from cutpipe.vic.params import VicParams

__all__ = ["admittance_stiffness", "calibration_hash", "fit"]


def calibration_hash(aligned: Artifact) -> str | None:
    """The calibration content hash the aligned set's manifest names, if any."""
    ref = inputs(aligned.manifest, aligned.path).get("calibration")
    if ref is not None and isinstance(ref.get("content_hash"), str):
        return str(ref["content_hash"])
    return None


def admittance_stiffness(demos: DemoSet, params: FitParams) -> dict[str, Any]:
    """``[fit.admittance] K`` with its words resolved on the demos (cutpipe.learn.demo_stiffness).

    Returns the report's ``admittance``: ``K`` (six numbers), ``spec`` (as configured) and,
    for ``"height"``, ``normal_axis``, ``sigma_f_n``, ``height_uncertainty_m``.
    """
    from cutpipe.learn.demo_stiffness import admittance_stiffness as resolve  # numpy only

    default = K_NUMBERS
    _, info = resolve(
        params.admittance_K,
        demos.x_world,
        demos.quat_wxyz,
        demos.wrench_flange,
        [float(v) for v in default],
        params.admittance_height_uncertainty_m,
    )
    return info


def fit(aligned: Artifact, params: FitParams, vic: VicParams | None = None) -> ArtifactData:
    """Learn a skill from the aligned demos of one scenario.

    Parameters
    ----------
    aligned : Artifact
        Of kind ``aligned_set`` (cutpipe's or another program's).
    params : FitParams
    vic : VicParams, optional
        When given and enabled, the variable-impedance skill is fitted too
        (``vic.npz``, report ``vic``); demos that cannot give it leave it out
        with a warning, or are refused when ``vic.required``.

    Returns
    -------
    ArtifactData
        Kind ``skill``: npz ``skill``; the report holds ``quality`` (chosen
        latent dim), ``quality_1d`` (the paper's setting), the DMP figures,
        ``provenance`` and ``warnings``.

    Raises
    ------
    FitError
        Bad input (NaNs, too few samples, inconsistent demos), with the file.
    """
    where = str(aligned.path)
    demos = demo_set_from_table(aligned.table("aligned"), where)
    warnings: list[str] = []
    timing: dict[str, Any] = {}
    if demos.n_demos == 1:
        warnings.append(
            f"a single demo ({demos.names[0]}): the reference is that demo, smoothed; "
            "PE_avg and GMR-vs-mean measure model loss only"
        )
    model = fit_latent_reference(demos, params, where)
    quality = latent_quality(model, demos)
    if model.pca.n_components == 1:
        quality_1d = quality
    else:
        quality_1d = latent_quality(fit_latent_reference(demos, params, where, 1), demos)
    if quality["constant_features"]:
        warnings.append(
            "constant features (not scaled): " + ", ".join(quality["constant_features"])
        )

    tc = demos.t_common
    n = max(3, int(round((tc[-1] - tc[0]) / params.ref_dt_s)) + 1)
    if n * params.n_basis > MAX_SAMPLES:
        fine = (tc[-1] - tc[0]) * params.n_basis / MAX_SAMPLES
        raise ConfigError(
            f"{where}: [fit] ref_dt_s = {params.ref_dt_s:g} gives {n} reference samples x "
            f"{params.n_basis} basis functions (more than {MAX_SAMPLES:.0e}); use >= {fine:.2g}"
        )
    t_ref = np.linspace(tc[0], tc[-1], n)
    x_ref, q_ref, f_ref = model.reference(t_ref)
    dmp = PhaseDMP(params.n_basis, params.stiffness, params.damping, params.width_factor).fit(
        t_ref, x_ref, q_ref
    )
    _, x_roll, q_roll, s = dmp.rollout()
    rmse_m = float(np.sqrt(np.mean(np.sum((x_roll - x_ref) ** 2, axis=1))))
    rmse_rad = float(np.sqrt(np.mean(quat_angle(q_roll, q_ref) ** 2)))
    goal_m = float(np.linalg.norm(x_roll[-1] - dmp.x_goal_))
    scalars: dict[str, float] = {k: float(quality[k]) for k in QUALITY_SCALARS}
    scalars.update(rollout_rmse_m=rmse_m, rollout_rmse_rad=rmse_rad, goal_error_m=goal_m)
    ref = {"t": t_ref - t_ref[0], "s": phase(t_ref - t_ref[0], dmp.tau_), "x": x_ref}
    ref.update(q=q_ref, f=f_ref)
    adm = admittance_stiffness(demos, params)
    if "warning" in adm:
        warnings.append(adm.pop("warning"))
    k6 = tuple(adm["K"])
    arrays = skill_arrays(dmp, model, ref, replace(params, admittance_K=k6), scalars)
    report: dict[str, Any] = {
        "demos": list(demos.names),
        "n_demos": demos.n_demos,
        "n_samples_per_demo": demos.n_samples,
        "quality": quality,
        "quality_1d": quality_1d,
        "latent_dim_trace": model.dim_trace,
        "bic_trace": model.bic_trace,
        "gmm_converged": model.gmm.converged_,
        "gmm": {
            "method": model.gmm.method,
            "components": params.components,
            "n_components": model.gmm.n_components,
        },
        "dmp": {
            "n_basis": params.n_basis,
            "tau_s": dmp.tau_,
            "dt_s": dmp.dt_,
            "rollout_rmse_m": rmse_m,
            "rollout_rmse_rad": rmse_rad,
            "goal_error_m": goal_m,
        },
        "admittance": adm,
        "feature_order": ["x", "y", "z", "rx", "ry", "rz", "fx", "fy", "fz", "tx", "ty", "tz"],
        "provenance": {
            "aligned_set": aligned.content_hash,
            "calibration": calibration_hash(aligned),
        },
        "warnings": warnings,
    }
    npz = {"skill": arrays}
    if vic is not None and vic.enabled:
        try:
            npz["vic"], report["vic"] = fit_vic(aligned, vic)
            timing["seds_fit_s"] = report["vic"].pop("seds_fit_s")
        except VicError as err:
            if vic.required:
                raise
            warnings.append(f"no variable-impedance skill: {err}")
    return ArtifactData("skill", {}, npz, report, timing)
