"""The variable-impedance skill from an aligned set: phases, coupled DS, IO models → arrays.

Pure: reads the artifact's tables, no writing. The arrays go into the skill
artifact's ``vic.npz`` (schema ``skill`` v2, beside the unchanged DMP ``skill.npz``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.vic.demos import PhasedDemos, aligned_damping, phased_demos
from cutpipe.vic.gmr_nd import GMRModel
from cutpipe.vic.io_models import fit_io_models
from cutpipe.vic.like_for_like import va_pos_rmse
from cutpipe.vic.motion import DS_OF_PHASE, ds_accuracy, fit_motion_model
from cutpipe.vic.params import VicParams
from cutpipe.vic.seds_select import onset_window_s, select_seds

__all__ = ["fit_vic"]

Array = NDArray[np.float64]


def _f(v: float) -> Array:
    return np.array(v, dtype=np.float64)


def _gmr(prefix: str, m: GMRModel) -> dict[str, Array]:
    return {
        f"{prefix}_priors": m.priors,
        f"{prefix}_means": m.means,
        f"{prefix}_covariances": m.covariances,
    }


def _first_contact(pd: PhasedDemos, threshold: float) -> Array:
    """Mean flange position at the first sample with ``|F| > threshold``, m in W."""
    pts = []
    for i in range(pd.demos.n_demos):
        f = np.linalg.norm(pd.demos.wrench_flange[i, :, :3], axis=1)
        k = int(np.argmax(f > threshold))
        pts.append(pd.demos.x_world[i, k])
    out: Array = np.mean(pts, axis=0)
    return out


def onset_seconds(pd: PhasedDemos, params: VicParams) -> tuple[float, dict[str, Any]]:
    """The onset window ``[vic] seds_onset_s`` asks for, s, and how it was chosen (report).

    ``"auto"``: :func:`cutpipe.vic.seds_select.onset_window_s`, the shortest
    Savitzky–Golay window that hides the demos' tremor from the onset test.
    """
    if params.seds_onset_s != "auto":
        return float(params.seds_onset_s), {"onset_s": float(params.seds_onset_s), "how": "set"}
    onset, band = onset_window_s(pd)
    return onset, {"onset_s": onset, "how": "auto", "tremor_hz": list(band)}


def fit_vic(aligned: Artifact, params: VicParams) -> tuple[dict[str, Array], dict[str, Any]]:
    """The ``vic`` npz arrays and the report section of the variable-impedance skill.

    Raises
    ------
    VicError
        Demos without contact, a phase too short for a DS, too few points for the GPR.
    """
    pd = phased_demos(aligned, params.phase_params())
    damping = aligned_damping(aligned, pd.demos)
    components, selected = params.components(), None
    if params.seds_select:  # its own onset window, the same rule as "auto"
        choice = select_seds(pd, params.random_state, params.seds_select)
        components, onset_s = choice.components, choice.onset_s
        onset_report = {"onset_s": onset_s, "how": f"seds_select = {params.seds_select}"}
        selected = {
            "components": list(choice.components),
            "onset_s": choice.onset_s,
            "tremor_hz": list(choice.tremor_hz),
            "how": params.seds_select,
            "score_by_k": {DS_OF_PHASE[p]: s for p, s in choice.bic_by_k.items()},
        }
    else:
        onset_s, onset_report = onset_seconds(pd, params)
    models = fit_motion_model(
        pd, components, params.seds_objective, params.random_state,
        params.seds_smooth_s, onset_s,
    )  # fmt: skip
    io = fit_io_models(
        pd,
        damping,
        d_min=params.damping_min_n_s_m,
        d_max=params.damping_max_n_s_m,
        random_state=params.random_state,
    )
    arrays: dict[str, Array] = {}
    for phase, m in models.items():
        name = DS_OF_PHASE[phase]
        arrays.update(
            {
                f"{name}_priors": m.priors,
                f"{name}_means": m.means,
                f"{name}_covariances": m.covariances,
                f"{name}_attractor": m.attractor,
            }
        )
    arrays.update(_gmr("force_gmr", io.force))
    arrays.update(_gmr("speed_gmr", io.speed))
    g = io.damping
    arrays.update(g.arrays("gpr"))
    arrays.update(
        cut_dir=pd.cut_dir_world,
        surface_normal=np.array([0.0, 0.0, -1.0]),
        start=pd.demos.x_world[:, 0].mean(axis=0),
        contact=_first_contact(pd, params.contact_force_n),
    )
    lam0 = float(np.linalg.norm(np.asarray(g.predict(np.zeros((1, 3))))[0] * pd.cut_dir_world))
    arrays.update(
        {
            "gain_a": _f(params.gain_a),
            "v_max_m_s": _f(params.v_max_m_s),
            "damping_max_n_s_m": _f(params.damping_max_n_s_m),
            "damping_min_n_s_m": _f(params.damping_min_n_s_m),
            "lambda_1c_n_s_m": _f(min(params.gain_a * lam0, params.damping_max_n_s_m)),
            "phi_m": _f(params.phi_m),
            "reach_m": _f(params.reach_m),
            "return_tol_m": _f(params.return_tol_m),
            "follow_tau_s": _f(params.follow_tau_s),
            "va_epsilon_m": _f(params.va_epsilon_m),
            "tank_max_j": _f(params.tank_max_j),
            "tank_threshold_j": _f(params.tank_threshold_j),
            "tank_s0_j": _f(params.tank_s0_j),
        }
    )
    onset = (params.seds_smooth_s, onset_s)
    accuracy = ds_accuracy(pd, models, *onset)
    accuracy["ds2"]["va_pos_rmse_m"] = va_pos_rmse(
        pd, models[1], io.speed, params.reach_m, params.v_max_m_s, *onset
    )
    report = {
        "phases_source": pd.source,
        "phases": {
            n: {"cut_start": p.cut_start, "cut_end": p.cut_end, "n": p.n}
            for n, p in zip(pd.demos.names, pd.phases, strict=True)
        },
        "ds_accuracy": accuracy,
        "seds_selected": selected,
        "seds_onset": onset_report,
        "damping_source": io.damping_source,
        "io_test_rmse": io.test_rmse,
        "gmr_components": {"force": len(io.force.priors), "speed": len(io.speed.priors)},
        "gpr_points": len(g.x_train),
        # wall-clock seconds: moved into the manifest's unhashed timing by the stage
        "seds_fit_s": {DS_OF_PHASE[p]: m.fit_s for p, m in models.items()},
    }
    return {k: np.asarray(v, dtype=np.float64) for k, v in arrays.items()}, report
