"""The SEDS fit's choices from the data (``[vic] seds_select = "data"`` or ``"cv"``).

* The onset window (``seds_onset_s``): the shortest Savitzky–Golay window (order 2, odd
  samples) under which the demos' tremor no longer passes the onset test of
  :func:`cutpipe.vic.motion.moving_start` (5 % of the phase's peak speed). The tremor
  band is found in the acceleration periodogram of every demo's positions (second
  differences on the aligned axis, summed over demos and axes): from the lowest
  frequency whose power reaches half the peak's, to Nyquist. The tremor's speed after the
  window is the plain gradient's velocity periodogram over that band through the
  filter's gain against the exact derivative; the window is the first whose 3 σ of it
  (the speed a Gaussian tremor stays under 99.7 % of the time) is below 5 % of the
  slowest phase peak (the peak plain-gradient speed of each demo's phase, the least).
* The components of each phase's SEDS, K in 1..4, with ``"data"``: by the mean held-out
  BIC of a full GMM over that phase's ``[ξ, ξ̇]`` (:func:`cutpipe.vic.gmr_nd.cv_bic`, the
  paper's criterion for its GMRs), the samples the SEDS is then fitted to; with ``"cv"``:
  by leave-one-demo-out ``pos_rmse_m`` (a SEDS of K fitted to the other demos, rolled out
  from the held-out demo's onset on its steps, to its end), K × demos fits per phase.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.signal import freqz, periodogram, savgol_coeffs
from threadpoolctl import threadpool_limits

from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.errors import VicError
from cutpipe.vic.gmr_nd import cv_bic

__all__ = [
    "K_RANGE",
    "SedsChoice",
    "choose_k",
    "choose_k_cv",
    "onset_window_s",
    "select_seds",
    "tremor_band_hz",
]

Array = NDArray[np.float64]

#: The components tried per phase.
K_RANGE = (1, 4)


@dataclass(frozen=True)
class SedsChoice:
    """What :func:`select_seds` chose, and from what."""

    components: tuple[int, int, int]
    onset_s: float
    tremor_hz: tuple[float, float]
    bic_by_k: dict[int, dict[int, float]]  # per phase: each K's BIC ("data") or CV RMSE, m


def tremor_band_hz(t: Array, x: Array) -> tuple[float, float]:
    """``(lowest, peak)`` frequency, Hz, of the tremor band of positions ``x (L, M, 3)``
    on the common axis ``t (M,)`` (see the module)."""
    dt = float(np.median(np.diff(t)))
    acc = np.diff(x, 2, axis=1) / dt**2
    f, p = periodogram(acc, fs=1.0 / dt, axis=1, detrend="linear")
    power = np.asarray(p, dtype=np.float64).sum(axis=(0, 2))
    power[0] = 0.0
    peak = int(np.argmax(power))
    low = int(np.argmax(power >= 0.5 * power[peak]))
    return float(f[low]), float(f[peak])


def onset_window_s(pd: PhasedDemos) -> tuple[float, tuple[float, float]]:
    """The onset window, s, and the tremor band ``(lowest, peak)``, Hz (see the module);
    0 s when no window up to the demos' length suppresses the tremor enough."""
    t, x = pd.demos.t_common, pd.demos.x_world
    dt = float(np.median(np.diff(t)))
    band_hz = tremor_band_hz(t, x)
    v = np.gradient(x, t, axis=1)
    f, p = periodogram(v, fs=1.0 / dt, axis=1, detrend="linear")
    power = np.asarray(p, dtype=np.float64).sum(axis=2).mean(axis=0)
    band = f >= band_hz[0]
    peak = min(
        float(np.linalg.norm(np.gradient(xs, ts, axis=0), axis=1).max())
        for phase in (1, 2, 3)
        for ts, xs, _w in pd.segment(phase)
        if len(ts) >= 3
    )
    omega = 2.0 * np.pi * f[band]
    for w in range(5, len(t) + 1, 2):
        _f, h = freqz(savgol_coeffs(w, 2, deriv=1, delta=dt, use="conv"), worN=omega * dt)
        sigma = float(np.sqrt(np.sum(power[band] * np.abs(h / omega) ** 2) * (f[1] - f[0])))
        if 3.0 * sigma < 0.05 * peak:
            return w * dt, band_hz
    return 0.0, band_hz


def choose_k(
    xi: Array, xi_dot: Array, name: str, random_state: int = 0
) -> tuple[int, dict[int, float]]:
    """K in :data:`K_RANGE` of the least mean held-out BIC of a GMM over ``[ξ, ξ̇]`` (each
    column standardised), and every K's score.

    Raises
    ------
    VicError
        Too few samples for the smallest K.
    """
    z = np.column_stack([xi, xi_dot])
    scale = z.std(axis=0)
    scale[scale == 0] = 1.0
    with threadpool_limits(limits=1):
        s = cv_bic(z / scale, K_RANGE, random_state=random_state)
    if not s:
        raise VicError(f"{name}: {len(z)} samples, too few to choose its SEDS components")
    return min(s, key=lambda k: s[k]), s


def choose_k_cv(
    parts: list[tuple[Array, Array, Array]], name: str, random_state: int = 0
) -> tuple[int, dict[int, float]]:
    """K in :data:`K_RANGE` of the least leave-one-demo-out position RMSE, m, over the
    demos' ``(t, x, v)`` (:func:`cutpipe.vic.motion.moving_part`), and every K's RMSE."""
    from cutpipe.vic.motion import stability_margin
    from cutpipe.vic.seds import SEDS

    if len(parts) < 2:
        raise VicError(f"{name}: {len(parts)} demo, too few to cross-validate its SEDS")
    scores: dict[int, float] = {}
    for k in range(K_RANGE[0], K_RANGE[1] + 1):
        err = []
        for hold, (t, x, _v) in enumerate(parts):
            rest = [p for i, p in enumerate(parts) if i != hold]
            xi = np.concatenate([xs - xs[-1] for _t, xs, _vs in rest])
            if len(xi) < 10 * k:
                break
            margin = stability_margin([float(ts[-1] - ts[0]) for ts, _xs, _vs in rest])
            m = SEDS(k, "convex", margin=margin, random_state=random_state).fit(
                xi, np.concatenate([vs for _t, _xs, vs in rest]), name=name
            )
            roll = m.rollout(x[0] - x[-1], float(np.median(np.diff(t))), len(t) - 1) + x[-1]
            err.append(np.sum((roll - x) ** 2, axis=1))
        if len(err) == len(parts):
            scores[k] = float(np.sqrt(np.mean(np.concatenate(err))))
    if not scores:
        raise VicError(f"{name}: too few samples to cross-validate its SEDS")
    return min(scores, key=lambda k: scores[k]), scores


def select_seds(pd: PhasedDemos, random_state: int = 0, how: str = "data") -> SedsChoice:
    """The onset window and each phase's K (see the module).

    Raises
    ------
    VicError
        A phase with too few samples for the smallest K.
    """
    from cutpipe.vic.motion import DS_OF_PHASE, moving_part, phase_samples

    onset, band_hz = onset_window_s(pd)
    ks, scores = [], {}
    for phase in (1, 2, 3):
        name = f"phase {phase} ({DS_OF_PHASE[phase]})"
        if how == "cv":
            k, scores[phase] = choose_k_cv(moving_part(pd, phase, 0.0, onset), name, random_state)
        else:
            xi, xi_dot, _att, _durations = phase_samples(pd, phase, 0.0, onset)
            k, scores[phase] = choose_k(xi, xi_dot, name, random_state)
        ks.append(k)
    return SedsChoice((ks[0], ks[1], ks[2]), onset, band_hz, scores)
