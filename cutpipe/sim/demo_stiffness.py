"""The admittance's translational stiffness from the demos' spreads: force over position, per axis.

At rest the admittance ``D ė = F − F_ff − K e`` holds ``F − F_ff = K e``: K
is the rate at which the robot trades a force error for a position error.
Across L aligned demos at sample k, let ``σ_x,i(k)`` be the spread of the
flange position along the axis i of E (the deviations from the demos' mean
turned into the mean pose's axes) and ``σ_F,i(k)`` that of the force along
the same axis. The demonstrator traded them at

    K_i = Σ_k σ_F,i(k) / Σ_k σ_x,i(k)        (the contact samples k)              (S)

(the ratio of the mean spreads: a sample where the demos happen to agree in
position does not blow it up), clipped to ``[k_min, k_max]``. Where the demos
kept the position tight and let the force vary (position-led), K is stiff;
where they let the position vary and kept the force tight (force-led, e.g.
pressing a board whose height differed from demo to demo), it is compliant.

A limit of (S): from poses and forces alone the demonstrator's impedance and
the environment's are confounded. A position-led demonstrator on a spring
tissue ``F = k d`` gives ``σ_F = k σ_d``: (S) measures the tissue's stiffness
k (the closed form of ``tests/sim/test_demo_stiffness.py``). On a rigid board
IVAC then adds ``K o`` to the force over a board ``o`` too high, against the
feed-forward F_ff of the demos: the ratio of the peak forces at ``±o`` is
about ``(F_ff + K o) / (F_ff − K o)`` when the knife meets the board at both
(docs/simulation.md, Table 2).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import matrix_from_quat

__all__ = ["demo_stiffness", "spreads"]

Array = NDArray[np.float64]


def spreads(
    x_world: Array, quat_wxyz: Array, wrench_flange: Array, contact_n: float = 1.0
) -> tuple[Array, Array]:
    """Per contact sample, the demos' position and force spreads along E's axes.

    Parameters
    ----------
    x_world : (L, M, 3) m; quat_wxyz : (L, M, 4); wrench_flange : (L, M, 6) N, N·m in E
        L aligned demos of M samples (a :class:`cutpipe.learn.demos.DemoSet`'s arrays).
    contact_n : float, N
        A sample is in contact when every demo's force exceeds this.

    Returns
    -------
    sigma_x : (n, 3) m; sigma_f : (n, 3) N
        Standard deviations over the demos (ddof 1) at the n contact samples.
    """
    x = np.asarray(x_world, dtype=np.float64)
    f = np.asarray(wrench_flange, dtype=np.float64)[..., :3]
    if x.shape[0] < 2:
        return np.zeros((0, 3)), np.zeros((0, 3))
    q = np.asarray(quat_wxyz, dtype=np.float64)
    q_mean = q.mean(axis=0)
    q_mean /= np.linalg.norm(q_mean, axis=-1, keepdims=True)
    R = matrix_from_quat(q_mean)  # (M, 3, 3): the mean pose, E in W
    dev_e = np.einsum("mji,lmj->lmi", R, x - x.mean(axis=0))
    on = (np.linalg.norm(f, axis=-1) > contact_n).all(axis=0)
    sx = np.sqrt((dev_e[:, on] ** 2).sum(axis=0) / (x.shape[0] - 1))
    sf = f[:, on].std(axis=0, ddof=1)
    return sx, sf


def demo_stiffness(
    x_world: Array,
    quat_wxyz: Array,
    wrench_flange: Array,
    contact_n: float = 1.0,
    k_min: float = 10.0,
    k_max: float = 1.0e4,
) -> Array:
    """Eq. (S): the translational stiffness per axis x, y, z of E, N/m, shape (3,).

    Axes without contact samples (or demos that agree exactly in position) get ``k_max``.
    """
    sx, sf = spreads(x_world, quat_wxyz, wrench_flange, contact_n)
    num, den = sf.sum(axis=0), sx.sum(axis=0)
    k = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), k_max)
    out: Array = np.clip(k, k_min, k_max)
    return out
