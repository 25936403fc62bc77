"""The motion model: three SEDS models, one per phase (DS2 approach, DS1 cut, DS3 leave).

Each phase's samples of every demo are moved into that demo's own attractor
frame (``ξ = x − x_end``, the phase's last sample) and their velocities taken
by ``numpy.gradient`` (or a Savitzky–Golay derivative, ``[vic] seds_smooth_s``)
over the common time axis; one SEDS is fitted per
phase, its attractor the mean of the demos' ends. The paper's naming: DS2 runs
phase 1 (and the return to a disturbance), DS1 phase 2, DS3 phase 3.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
from dtaidistance import dtw_ndim
from numpy.typing import NDArray
from scipy.signal import savgol_filter

from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.errors import VicError
from cutpipe.vic.seds import SEDS, SedsVelocity, fit_auto
from cutpipe.vic.trajectory_error import dtw_aligned_error, summary

__all__ = [
    "DS_OF_PHASE",
    "PhaseDS",
    "ds_accuracy",
    "fit_motion_model",
    "moving_part",
    "moving_start",
    "phase_samples",
    "stability_margin",
]

Array = NDArray[np.float64]

#: The paper's name of the DS of each phase.
DS_OF_PHASE = {1: "ds2", 2: "ds1", 3: "ds3"}


@dataclass(frozen=True, eq=False)
class PhaseDS:
    """One SEDS model and its attractor.

    Attributes
    ----------
    priors : array, shape (K,)
    means : array, shape (K, 6), m and m/s (attractor frame)
    covariances : array, shape (K, 6, 6)
    attractor : array, shape (3,), m, W
    A : array, shape (K, 3, 3), 1/s
    fit_s : float, s
        Wall time of the fit.
    """

    priors: Array
    means: Array
    covariances: Array
    attractor: Array
    A: Array
    fit_s: float

    @functools.cached_property
    def field(self) -> SedsVelocity:
        """The model's ``f(ξ)`` with its factors computed once."""
        return SedsVelocity(self.priors, self.means, self.covariances)

    def velocity(self, x_world: Array, attractor: Array | None = None) -> Array:
        """Desired velocity (n, 3) m/s at ``x_world (n, 3)`` (optionally another attractor)."""
        target = self.attractor if attractor is None else attractor
        return self.field(np.atleast_2d(x_world) - target)

    def rollout(self, x0: Array, dt: float, n_steps: int, attractor: Array | None = None) -> Array:
        """Euler rollouts from ``x0 (3,)`` or ``(m, 3)`` (attractor (3,) or (m, 3)).

        Returns
        -------
        x : array, shape (n_steps + 1, 3) or (n_steps + 1, m, 3), m
        """
        x = np.atleast_2d(np.asarray(x0, dtype=np.float64))
        out = np.empty((n_steps + 1, *x.shape))
        out[0] = x
        for i in range(n_steps):
            out[i + 1] = out[i] + dt * self.velocity(out[i], attractor)
        return out[:, 0] if np.ndim(x0) == 1 else out


def velocity(t: Array, x: Array, smooth_s: float = 0.0) -> Array:
    """``ẋ`` (n, 3) of ``x (n, 3)``: ``numpy.gradient``, or with ``smooth_s`` > 0 s a
    Savitzky–Golay derivative (order 2) over that window.

    The plain gradient of the demos carries their tremor (±20 mm/s on the
    generator's demos), which is no motion a DS can fit.
    """
    dt = float(np.median(np.diff(t)))
    w = min(max(3, int(round(smooth_s / dt)) | 1), len(t) if len(t) % 2 else len(t) - 1)
    if smooth_s <= 0.0 or w < 3:
        out: Array = np.gradient(x, t, axis=0)
        return out
    return np.asarray(savgol_filter(x, w, 2, deriv=1, delta=dt, axis=0), dtype=np.float64)


def moving_start(
    t: Array, x: Array, smooth_s: float = 0.0, onset_s: float = 0.0
) -> tuple[int, Array]:
    """The first sample of the motion of a phase ``(t (n,), x (n, 3))`` and ``ẋ`` (n, 3).

    ``ẋ`` is :func:`velocity` with ``smooth_s``. The onset: with ``onset_s`` > 0 or
    ``smooth_s`` > 0, where the motion to the phase's fastest sample starts, the run of
    speed ≥ 5 % of the peak that holds the peak (a first-order DS cannot wait in place),
    on the speed of :func:`velocity` with ``onset_s`` (or ``smooth_s`` when ``onset_s`` is
    0). With both 0, the first sample of speed ≥ 5 % of the peak of the plain gradient,
    which a tremor of a few mm/s passes at once (the demo's idle head is kept).
    """
    v = velocity(t, x, smooth_s)
    window = onset_s if onset_s > 0.0 else smooth_s
    speed = np.linalg.norm(v if window == smooth_s else velocity(t, x, window), axis=1)
    peak = int(np.argmax(speed))
    if window > 0.0:
        a = peak
        while a > 0 and speed[a - 1] >= 0.05 * speed[peak]:
            a -= 1
    else:
        a = int(np.argmax(speed >= 0.05 * speed[peak]))
    return a, v


def moving_part(
    pd: PhasedDemos, phase: int, smooth_s: float = 0.0, onset_s: float = 0.0
) -> list[tuple[Array, Array, Array]]:
    """Per demo ``(t, x, v)`` of a phase without its idle head (see :func:`moving_start`)."""
    out = []
    for t, x, _w in pd.segment(phase):
        if len(t) < 3:
            continue
        a, v = moving_start(t, x, smooth_s, onset_s)
        if len(t) - a >= 3:
            out.append((t[a:], x[a:], v[a:]))
    return out


def phase_samples(
    pd: PhasedDemos, phase: int, smooth_s: float = 0.0, onset_s: float = 0.0
) -> tuple[Array, Array, Array, list[float]]:
    """A phase's ``ξ`` (n, 3), ``ξ̇`` (n, 3), its mean end and each demo's duration, s."""
    xs, vs, ends, durations = [], [], [], []
    for t, x, v in moving_part(pd, phase, smooth_s, onset_s):
        xs.append(x - x[-1])
        vs.append(v)
        ends.append(x[-1])
        durations.append(float(t[-1] - t[0]))
    if not xs:
        raise VicError(f"phase {phase}: no demo has samples in it")
    return np.concatenate(xs), np.concatenate(vs), np.mean(ends, axis=0), durations


def stability_margin(durations: list[float]) -> float:
    """SEDS's ``A_k + A_kᵀ ≼ −margin I`` for a phase whose demos last ``durations`` (s): 1/s.

    ``margin = 1 / T``, ``T`` the longest demo's duration. Then ``d‖ξ‖²/dt ≤ −margin ‖ξ‖²``
    everywhere, so ``‖ξ‖`` shrinks at least as ``exp(−t / 2T)``: by ``e⁻¹⁰`` within the 20
    phase durations :func:`ds_accuracy` rolls out for, from any start. A fixed margin is no
    such guarantee: at 10⁻³ /s a fit on the constraint's edge takes 20 min to halve its
    distance to the attractor, and where the optimum lies on that edge depends on the solver.
    """
    return 1.0 / max(max(durations, default=0.0), 1e-3)


def fit_motion_model(
    pd: PhasedDemos,
    n_components: int | str | tuple[int, int, int],
    objective: str,
    random_state: int = 0,
    smooth_s: float = 0.0,
    onset_s: float = 0.0,
) -> dict[int, PhaseDS]:
    """One SEDS per phase, keyed by phase (1, 2, 3), on :func:`moving_part` (``smooth_s``,
    ``onset_s``), of ``n_components`` each, or of ``n_components[phase - 1]``; ``"auto"``
    (the ``"convex"`` objective): :func:`cutpipe.vic.seds.fit_auto`'s K per phase.

    Raises
    ------
    VicError
        A phase too short for a DS of ``n_components`` (naming the phase and its DS).
    """
    out = {}
    for phase in (1, 2, 3):
        xi, xi_dot, attractor, durations = phase_samples(pd, phase, smooth_s, onset_s)
        t0 = time.perf_counter()
        name, margin = f"phase {phase} ({DS_OF_PHASE[phase]})", stability_margin(durations)
        if n_components == "auto":
            if objective != "convex":
                raise VicError(f'{name}: seds_components = "auto" needs the "convex" objective')
            m, _scores = fit_auto(xi, xi_dot, margin, random_state, name)
        else:
            k = n_components if isinstance(n_components, int) else n_components[phase - 1]
            m = SEDS(int(k), objective, margin=margin, random_state=random_state).fit(
                xi, xi_dot, name=name
            )
        out[phase] = PhaseDS(
            m.priors_, m.means_, m.covariances_, attractor, m.A_, time.perf_counter() - t0
        )
    return out


def phase_start_errors(
    pd: PhasedDemos, phase: int, m: PhaseDS, smooth_s: float = 0.0, onset_s: float = 0.0
) -> tuple[float, float]:
    """``pos_rmse_m`` over the whole phase, the idle head included: the rollout from the
    phase's first sample (the DS started there), and the rollout that holds the onset's
    position (:func:`moving_start`) until the onset and starts there then (the DS started
    at the onset). RMS over every sample of the phase."""
    whole, held = [], []
    for t, x, _w in pd.segment(phase):
        if len(t) < 3:
            continue
        a, _v = moving_start(t, x, smooth_s, onset_s)
        dt = float(np.median(np.diff(t)))
        end = x[-1]
        whole.append(np.sum((m.rollout(x[0], dt, len(t) - 1, attractor=end) - x) ** 2, axis=1))
        roll = m.rollout(x[a], dt, len(t) - 1 - a, attractor=end)
        wait = np.repeat(x[a][None], a, axis=0)
        held.append(np.sum((np.concatenate([wait, roll]) - x) ** 2, axis=1))
    return float(np.sqrt(np.mean(np.concatenate(whole)))), float(
        np.sqrt(np.mean(np.concatenate(held)))
    )


def ds_accuracy(
    pd: PhasedDemos, models: dict[int, PhaseDS], smooth_s: float = 0.0, onset_s: float = 0.0
) -> dict[str, dict[str, float]]:
    """The ds-opt toolbox's measures per phase, against every demo's :func:`moving_part`.

    Per phase: ``pos_rmse_m`` (rollout from the demo's first sample, in the
    demo's own attractor frame, on the demo's time steps, against the demo),
    ``vel_rmse_m_s`` (``f(x)`` at the demo's samples against its velocity),
    ``dtw_m`` (``dtaidistance.dtw_ndim`` distance between rollout and demo,
    mean over demos), ``converged_max_m`` (largest distance to the attractor
    after rolling out from each demo's start for 20 phase durations); and ``path_m``,
    the time-free counterpart of ``pos_rmse_m``: the mean distance of each demo sample
    to the nearest point of the rollout from the demo's
    start run to convergence (20 phase durations; a SEDS is time-invariant, and a
    time-indexed error also counts how far the rollout runs ahead of or behind the demo);
    ``aligned_mean_m`` and ``aligned_rmse_m``, the DTW-aligned counterparts (mean and RMS
    over the demo samples of the distance to the point of that converged rollout DTW
    matches them to, :func:`cutpipe.vic.trajectory_error.dtw_aligned_error`), measured as
    the DMP's PE_avg is (with the timing taken out, the path's order kept).
    """
    from scipy.spatial import cKDTree

    res = {}
    for phase, m in models.items():
        pos, vel, dtw, starts, ends, path, aligned = [], [], [], [], [], [], []
        whole, held = phase_start_errors(pd, phase, m, smooth_s, onset_s)
        steps, step_dt = 0, 0.0
        for t, x, v in moving_part(pd, phase, smooth_s, onset_s):
            dt = float(np.median(np.diff(t)))
            end = x[-1]
            roll = m.rollout(x[0], dt, len(t) - 1, attractor=end)
            pos.append(np.mean(np.sum((roll - x) ** 2, axis=1)))
            vel.append(np.mean(np.sum((m.velocity(x, end) - v) ** 2, axis=1)))
            dtw.append(
                dtw_ndim.distance(np.ascontiguousarray(roll), np.ascontiguousarray(x), use_c=True)
            )
            full = m.rollout(x[0], dt, 20 * len(t), attractor=end)
            path.append(cKDTree(full).query(x)[0])
            aligned.append(dtw_aligned_error(x, full))
            starts.append(x[0])
            ends.append(end)
            steps = max(steps, 20 * len(t))
            step_dt = dt
        far = m.rollout(np.array(starts), step_dt, steps, attractor=np.array(ends))[-1]
        conv = np.linalg.norm(far - np.array(ends), axis=1)
        aligned_mean, aligned_rmse = summary(aligned)
        res[DS_OF_PHASE[phase]] = {
            "pos_rmse_m": float(np.sqrt(np.mean(pos))),
            "pos_rmse_start_m": whole,
            "pos_rmse_held_m": held,
            "vel_rmse_m_s": float(np.sqrt(np.mean(vel))),
            "dtw_m": float(np.mean(dtw)),
            "converged_max_m": float(np.max(conv)),
            "path_m": float(np.mean(np.concatenate(path))),
            "aligned_mean_m": aligned_mean,
            "aligned_rmse_m": aligned_rmse,
        }
    return res
