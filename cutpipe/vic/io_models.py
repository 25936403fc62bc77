"""The interaction (IO) models of Wu & Billard, eqs. (7)–(9).

* position → force, ``F_d = f_gmrF(x_r)`` (GMR; inputs x in W, m; output the
  tissue's force on the knife in W, N; all three phases);
* force → damping, ``D_d = diag(f_gprD(F_r))`` (GPR; the force in W, N; the
  arm's damping semi-axes in W, N·s/m; all three phases);
* force → speed, ``v_d = f_gmrV(F_r)`` (GMR; phase 1 only; output the speed, m/s).

The damping comes from the optional ``/human/arm_damping`` topic when every demo
has it; otherwise it is *estimated* from the demos' force and velocity as
``d_i = d_min + |F_i| / (|v_i| + v0)`` per axis of W (``v0`` = 0.02 m/s),
clipped to ``d_max``: a resting arm's damping ``d_min`` (30 N·s/m by default,
the order of a relaxed human arm's) plus the damping that would turn the
measured speed into the measured force, a crude stand-in for an arm-impedance
identification; the report says which was used. Each model is fitted on 60 % of the samples and its
RMSE measured on the other 40 % (the paper's split).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import matrix_from_quat
from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.gmr_nd import GMRModel, fit_gmr
from cutpipe.vic.gpr import GPRModel, fit_gpr

__all__ = ["IOModels", "damping_estimate", "fit_io_models", "force_world"]

Array = NDArray[np.float64]

#: Speed added to |v| in the damping estimate, m/s.
V0 = 0.02


@dataclass(frozen=True, eq=False)
class IOModels:
    """The three IO models, where the damping came from, and their held-out RMSE."""

    force: GMRModel
    damping: GPRModel
    speed: GMRModel
    damping_source: str
    test_rmse: dict[str, float]


def force_world(pd: PhasedDemos) -> Array:
    """The tissue's force on the knife in W, shape (L, M, 3), N (from the wrench at E)."""
    R = matrix_from_quat(pd.demos.quat_wxyz.reshape(-1, 4)).reshape(
        *pd.demos.quat_wxyz.shape[:2], 3, 3
    )
    out: Array = np.einsum("lmij,lmj->lmi", R, pd.demos.wrench_flange[..., :3])
    return out


def damping_estimate(force: Array, velocity: Array, d_min: float, d_max: float) -> Array:
    """``min(d_min + |F_i| / (|v_i| + v0), d_max)`` per axis, N·s/m (see the module)."""
    out: Array = np.clip(d_min + np.abs(force) / (np.abs(velocity) + V0), d_min, d_max)
    return out


def _split(n: int, seed: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    perm = np.random.default_rng(seed).permutation(n)
    k = int(round(0.6 * n))
    return np.sort(perm[:k]), np.sort(perm[k:])


def _rmse(a: Array, b: Array) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=-1))))


def fit_io_models(
    pd: PhasedDemos,
    damping: Array | None,
    *,
    d_min: float = 30.0,
    d_max: float = 160.0,
    random_state: int = 0,
) -> IOModels:
    """Fit the three IO models on a phased demo set.

    Parameters
    ----------
    pd : PhasedDemos
    damping : array, shape (L, M, 3), N·s/m, or None
        The arm damping on the aligned axis (from ``/human/arm_damping``);
        None: estimated (see the module).
    """
    d = pd.demos
    f = force_world(pd)
    v = np.gradient(d.x_world, d.t_common, axis=1)
    source = "topic /human/arm_damping"
    if damping is None:
        damping = damping_estimate(f, v, d_min, d_max)
        source = f"estimate {d_min:g} + |F| / (|v| + 0.02 m/s) per axis (no damping topic)"
    X, F, D = d.x_world.reshape(-1, 3), f.reshape(-1, 3), damping.reshape(-1, 3)
    tr, te = _split(len(X), random_state)
    force = fit_gmr(X[tr], F[tr], "position -> force GMR", random_state=random_state)
    gpr = fit_gpr(F[tr], D[tr], "force -> damping GPR", random_state=random_state)
    p1 = np.zeros(d.x_world.shape[:2], dtype=bool)
    for i, ph in enumerate(pd.phases):
        p1[i, : ph.cut_start] = True
    F1, S1 = f[p1], np.linalg.norm(v[p1], axis=1)[:, None]
    tr1, te1 = _split(len(F1), random_state)
    speed = fit_gmr(F1[tr1], S1[tr1], "force -> speed GMR", random_state=random_state)
    gpr_te = te[np.linspace(0, len(te) - 1, min(len(te), 400)).astype(int)]
    rmse = {
        "force_n": _rmse(force.predict(X[te]), F[te]),
        "damping_n_s_m": _rmse(np.asarray(gpr.predict(F[gpr_te])), D[gpr_te]),
        "speed_m_s": _rmse(speed.predict(F1[te1]), S1[te1]),
    }
    return IOModels(force, gpr, speed, source, rmse)
