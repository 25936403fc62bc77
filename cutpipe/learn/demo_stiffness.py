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
k (the closed form of ``tests/learn/test_demo_stiffness.py``). On a rigid board
IVAC then adds ``K o`` to the force over a board ``o`` too high, against the
feed-forward F_ff of the demos: the ratio of the peak forces at ``±o`` is
about ``(F_ff + K o) / (F_ff − K o)`` when the knife meets the board at both
(docs/simulation.md, Table 2).

**The height rule along the cut's normal** (``[fit.admittance] K = "height"``).
(S) measures the demonstrator's trade over the height scatter of its own
demos, σ_x ≈ 2–3 mm on a board that did not move. The robot must cover a
stated uncertainty of the rigid medium's height, ``Δh`` (the paper's ±30 mm),
far larger. Asking that a board Δh off its demonstrated height moves the
normal force at rest by no more than the demos' own force spread gives

    K_n = mean_k σ_F,n(k) / Δh        (n: the axis of E nearest W's z, the board's normal)   (H)

i.e. (S) scaled by σ_x/Δh. Its other side: a board Δh lower is still reached,
the feed-forward driving the knife down by ``F_ff/K_n ≥ Δh``, as long as
σ_F,n ≤ F_ff (demos whose force varied less than its mean). The peak force
over ±Δh then grows by about ``(F_0 + σ_F)/F(−Δh)``, F_0 the peak at offset 0
and F(−Δh) ≈ F_ff. What the compliance costs (a flange that lags the reference
more and ends 1–5 mm off it: the deviation settles with D/K = 2√(M/K)) is
measured in bench/bench_mechanics.py §6 and docs/simulation.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.frames import matrix_from_quat

__all__ = [
    "K_MODES",
    "NO_CONTACT",
    "admittance_stiffness",
    "NormalStiffness",
    "demo_stiffness",
    "height_stiffness",
    "normal_axis",
    "spreads",
]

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


#: The words ``[fit.admittance] K`` takes besides numbers (docs/fit.md).
K_MODES = ("demos", "height")
#: Why a word fell back to the default stiffness.
NO_CONTACT = (
    "[fit.admittance] K: no sample where two or more demos are all in contact (> 1 N): "
    "the stiffness words kept the default numbers"
)


def normal_axis(quat_wxyz: Array, wrench_flange: Array, contact_n: float = 1.0) -> int:
    """The axis of E (0, 1, 2) nearest to the board's normal, W's z, over the contact samples.

    The mean over the demos' contact samples of ``|R[2, i]|`` (the vertical component of E's
    axis i); all samples when none is in contact.
    """
    q = np.asarray(quat_wxyz, dtype=np.float64)
    f = np.asarray(wrench_flange, dtype=np.float64)[..., :3]
    on = (np.linalg.norm(f, axis=-1) > contact_n).all(axis=0)
    R = matrix_from_quat(q[:, on] if on.any() else q)  # (L, n, 3, 3)
    return int(np.argmax(np.abs(R[..., 2, :]).reshape(-1, 3).mean(axis=0)))


@dataclass(frozen=True)
class NormalStiffness:
    """The height rule (H) on one axis of E: axis, K N/m, σ_F N, Δh m."""

    axis: int
    K: float
    sigma_f_n: float
    height_uncertainty_m: float


def height_stiffness(
    x_world: Array,
    quat_wxyz: Array,
    wrench_flange: Array,
    height_uncertainty_m: float,
    axis: int | None = None,
    contact_n: float = 1.0,
    k_min: float = 10.0,
    k_max: float = 1.0e4,
) -> NormalStiffness:
    """Eq. (H): ``K_n = mean_k σ_F,n(k) / Δh``, N/m, along the cut's normal n.

    A rigid medium up to Δh off its demonstrated height then moves the force at rest by one
    demonstrated spread σ_F: the robot's normal force stays within the band the demonstrator's
    own varied in (the module docstring). n is :func:`normal_axis` unless ``axis`` is given;
    clipped to ``[k_min, k_max]`` (``k_max`` without contact samples).
    """
    if not height_uncertainty_m > 0.0:
        raise ValueError(f"height_uncertainty_m must be > 0, got {height_uncertainty_m!r}")
    n = normal_axis(quat_wxyz, wrench_flange, contact_n) if axis is None else axis
    _, sf = spreads(x_world, quat_wxyz, wrench_flange, contact_n)
    sigma = float(sf[:, n].mean()) if len(sf) else 0.0
    k = sigma / height_uncertainty_m if len(sf) else k_max
    return NormalStiffness(n, float(np.clip(k, k_min, k_max)), sigma, height_uncertainty_m)


def admittance_stiffness(
    spec: Sequence[float | str],
    x_world: Array,
    quat_wxyz: Array,
    wrench_flange: Array,
    default: Sequence[float],
    height_uncertainty_m: float,
) -> tuple[Array, dict[str, Any]]:
    """The six stiffnesses of ``[fit.admittance] K``, its numbers and words resolved on the demos.

    Parameters
    ----------
    spec : six numbers or words
        A number is taken as it is; ``"demos"`` is (S) on that axis (x, y or z of E),
        ``"height"`` (H) on that axis. Six times the same word (the config's scalar word):
        ``"demos"`` on x, y, z, ``"height"`` on the cut's normal (:func:`normal_axis`) only;
        the other axes take ``default``.
    x_world, quat_wxyz, wrench_flange : (L, M, 3), (L, M, 4), (L, M, 6)
        The aligned demos (m, wxyz, N and N·m in E).
    default : six floats
        The stiffnesses of the axes a scalar word does not set, N/m and N·m/rad.
    height_uncertainty_m : float, m
        Δh of (H).

    Returns
    -------
    K : (6,) N/m, N·m/rad
    info : dict
        ``spec`` and ``K``; with (H) also ``normal_axis``, ``sigma_f_n``, ``height_uncertainty_m``;
        ``warning`` (:data:`NO_CONTACT`) when the demos give no contact sample (fewer than two
        demos, or none pressing at once): the words then keep ``default``.

    Raises
    ------
    ValueError
        A word other than :data:`K_MODES`, or a word on a rotational axis.
    """
    info: dict[str, Any] = {"spec": list(spec)}
    if len(spec) == 6 and len(set(map(str, spec))) == 1 and isinstance(spec[0], str):
        word = info["spec"] = spec[0]  # a scalar word: "demos" on x, y, z; "height" on n only
        spec = [word] * 3 + list(default[3:]) if word == "demos" else list(default)
        if word == "height":
            spec[normal_axis(quat_wxyz, wrench_flange)] = word
    bad = [v for i, v in enumerate(spec) if isinstance(v, str) and (v not in K_MODES or i > 2)]
    if len(spec) != 6 or bad:
        raise ValueError(f"expected 6 stiffnesses, words {K_MODES} on x, y, z only: {list(spec)}")
    K = np.array([d if isinstance(v, str) else v for v, d in zip(spec, default, strict=True)])
    K = K.astype(np.float64)
    if any(isinstance(v, str) for v in spec) and not len(
        spreads(x_world, quat_wxyz, wrench_flange)[0]
    ):
        info.update(K=K.tolist(), warning=NO_CONTACT)
        return K, info
    if "demos" in spec:
        k_demo = demo_stiffness(x_world, quat_wxyz, wrench_flange)
        K[:3] = np.where([v == "demos" for v in spec[:3]], k_demo, K[:3])
    for i in [i for i, v in enumerate(spec) if v == "height"]:
        h = height_stiffness(x_world, quat_wxyz, wrench_flange, height_uncertainty_m, i)
        K[i] = h.K
        info.update(
            normal_axis=i, sigma_f_n=h.sigma_f_n, height_uncertainty_m=h.height_uncertainty_m
        )
    info["K"] = K.tolist()
    return K, info
