"""The skill file's arrays, and a skill loaded back for rollout inside cutpipe."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.artifacts import Artifact
from cutpipe.learn.dmp import ALPHA_S, PhaseDMP
from cutpipe.learn.model import LatentReference
from cutpipe.learn.params import FitParams

__all__ = ["Rollout", "Skill", "load_skill", "skill_arrays"]

Array = NDArray[np.float64]


def _f(v: float) -> Array:
    return np.array(v, dtype=np.float64)


def skill_arrays(
    dmp: PhaseDMP,
    model: LatentReference,
    ref: dict[str, Array],
    params: FitParams,
    quality: dict[str, float],
) -> dict[str, Array]:
    """Every array of the ``skill`` npz (see ``schemas/skill.v1.json``).

    Parameters
    ----------
    ref : dict
        ``t`` (n,) s, ``s`` (n,), ``x`` (n, 3) m, ``q`` (n, 4), ``f`` (n, 6) N, N·m.
    quality : dict
        ``quality_*`` scalars by name without the prefix.
    """
    pca, gmm = model.pca, model.gmm
    arrays: dict[str, Array] = {
        "dmp_weights_pos": dmp.weights_pos_,
        "dmp_weights_rot": dmp.weights_rot_,
        "dmp_centers": dmp.centers_,
        "dmp_widths": dmp.widths_,
        "alpha_s": _f(ALPHA_S),
        "dmp_stiffness": _f(dmp.stiffness),
        "dmp_damping": _f(dmp.damping),
        "tau_s": _f(dmp.tau_),
        "dt_s": _f(dmp.dt_),
        "x0": dmp.x0_,
        "x_goal": dmp.x_goal_,
        "q0_wxyz": dmp.q0_,
        "q_goal_wxyz": dmp.q_goal_,
        "ref_t": ref["t"],
        "ref_s": ref["s"],
        "ref_x": ref["x"],
        "ref_quat_wxyz": ref["q"],
        "ref_wrench": ref["f"],
        "admittance_M": np.array(params.admittance_M, dtype=np.float64),
        "admittance_K": np.array(params.admittance_K, dtype=np.float64),
        "admittance_Gamma": np.array(params.admittance_Gamma, dtype=np.float64),
        "pca_components": pca.components_,
        "pca_mean": pca.mean_,
        "feature_mean": pca.feature_mean_,
        "feature_scale": pca.feature_scale_,
        "pca_explained_variance_ratio": pca.explained_variance_ratio_,
        "quat_mean_wxyz": pca.quat_mean_,
        "gmm_weights": gmm.weights_,
        "gmm_means": gmm.means_,
        "gmm_covariances": gmm.covariances_,
    }
    arrays.update({f"quality_{k}": _f(v) for k, v in quality.items()})
    return {k: np.array(v, dtype=np.float64) for k, v in arrays.items()}


@dataclass(frozen=True)
class Rollout:
    """A rolled-out skill: t (n,) s, x_world (n, 3) m, quat_wxyz (n, 4), s (n,), wrench (n, 6)."""

    t: Array
    x_world: Array
    quat_wxyz: Array
    s: Array
    wrench: Array


@dataclass(frozen=True, eq=False)
class Skill:
    """A skill artifact's DMP and feed-forward wrench."""

    dmp: PhaseDMP
    ref_s: Array
    ref_wrench: Array
    ref_x: Array | None = None

    def goal_outside_m(self, x_goal: Array, margin_m: float) -> float:
        """How far ``x_goal`` lies outside the demonstrated workspace grown by ``margin_m``, m.

        The workspace is the axis-aligned box of the skill's reference positions
        (the demos' mean motion) in W; 0 when the goal is inside the grown box.
        """
        if self.ref_x is None or not len(self.ref_x):
            return 0.0
        lo, hi = self.ref_x.min(axis=0) - margin_m, self.ref_x.max(axis=0) + margin_m
        gap = np.maximum(lo - x_goal, 0.0) + np.maximum(x_goal - hi, 0.0)
        return float(np.linalg.norm(gap))

    def feedforward(self, s: Array) -> Array:
        """F_ref at phases ``s`` (linear in s), shape (n, 6), N and N·m."""
        order = np.argsort(self.ref_s)
        xs, fs = self.ref_s[order], self.ref_wrench[order]
        return np.column_stack([np.interp(s, xs, fs[:, j]) for j in range(6)])

    def rollout(
        self,
        tau: float | None = None,
        x_goal: Array | None = None,
        q_goal: Array | None = None,
        n_steps: int | None = None,
    ) -> Rollout:
        """Roll the DMP out (see :meth:`PhaseDMP.rollout`) with its feed-forward wrench."""
        t, x, q, s = self.dmp.rollout(tau, x_goal, q_goal, n_steps)
        return Rollout(t, x, q, s, self.feedforward(s))


def load_skill(art: Artifact) -> Skill:
    """The skill of a ``skill`` artifact."""
    a = art.arrays("skill")
    dmp = PhaseDMP(
        n_basis=len(a["dmp_centers"]),
        stiffness=float(a["dmp_stiffness"]),
        damping=float(a["dmp_damping"]),
    )
    dmp.tau_, dmp.dt_ = float(a["tau_s"]), float(a["dt_s"])
    dmp.x0_, dmp.x_goal_ = a["x0"], a["x_goal"]
    dmp.q0_, dmp.q_goal_ = a["q0_wxyz"], a["q_goal_wxyz"]
    dmp.centers_, dmp.widths_ = a["dmp_centers"], a["dmp_widths"]
    dmp.weights_pos_, dmp.weights_rot_ = a["dmp_weights_pos"], a["dmp_weights_rot"]
    return Skill(dmp, a["ref_s"], a["ref_wrench"], a.get("ref_x"))
