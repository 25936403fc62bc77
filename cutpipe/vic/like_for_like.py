"""The SEDS rollouts and the DMP's reference measured the same way, per phase.

The DMP's PE_avg (:func:`cutpipe.learn.quality.latent_quality`) is the mean
distance of the GMR reference to the *aligned* demos: every demo warped by DTW
onto the medoid's time axis, the axis the reference is a function of. Its
timing error is taken out by the alignment. A SEDS rollout, by contrast, runs
on its own clock (a DS is time-invariant). :func:`like_for_like` measures both,
per phase and on the same samples, four ways:

* ``aligned_time``: time-indexed against the aligned demos (the reference at
  the sample's common time; the rollout from the demo's motion onset on its
  steps). This is how ``pos_rmse_m`` measures the SEDS. It favours the
  reference: the demos were warped onto its clock;
* ``raw_time``: time-indexed against the demos as recorded, each from its
  phase's motion onset: the rollout from the raw demo's onset on its steps; the
  reference from that demo's onset carried onto the common axis (the aligned
  set's phases, :func:`cutpipe.vic.phases.warp_phases`), at the same elapsed
  time. Both run on their own clocks: the like-for-like time-indexed measure;
* ``aligned_dtw`` and ``raw_dtw``: DTW-aligned
  (:func:`cutpipe.vic.trajectory_error.dtw_aligned_error`), every demo sample
  against the point of the model's trajectory DTW matches it to (the reference
  over the phase's span on the common axis; the rollout run to convergence).
  This is PE_avg's construction, per phase: the like-for-like path measure.

Every SEDS rollout starts at its demo's start and ends at its demo's end
(``pos_rmse_m``'s convention); the reference is one trajectory for all demos.

:func:`va_pos_rmse` measures the approach as ``ffbvi+dsmod+va`` moves it: with the
VA (eqs. (9)–(10)) the approach's speed is not DS2's but the force → speed GMR's
``v_d = f_gmrV(F_r)``, along DS2's direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.gmr_nd import GMRModel
from cutpipe.vic.io_models import force_world
from cutpipe.vic.motion import DS_OF_PHASE, PhaseDS, moving_start
from cutpipe.vic.phases import Phases
from cutpipe.vic.trajectory_error import dtw_aligned_error, summary, time_indexed_error

__all__ = ["MEASURES", "RawDemo", "like_for_like", "va_pos_rmse", "va_rollout"]

Array = NDArray[np.float64]

#: The four ways, in the keys ``{model}_{way}_{mean|rmse}_m`` (model ``ref`` or ``seds``).
MEASURES = ("aligned_time", "raw_time", "aligned_dtw", "raw_dtw")


@dataclass(frozen=True, eq=False)
class RawDemo:
    """A demo as recorded (before the alignment) and its phases on its own axis.

    Attributes
    ----------
    name : str
        As in the aligned set.
    t : array, shape (n,), s
    x : array, shape (n, 3), m, W
    phases : Phases
    """

    name: str
    t: Array
    x: Array
    phases: Phases


def _span(ph: Phases, phase: int) -> tuple[int, int]:
    return {1: (0, ph.cut_start), 2: (ph.cut_start, ph.cut_end), 3: (ph.cut_end, ph.n)}[phase]


def _moving(
    t: Array, x: Array, phase: int, ph: Phases, smooth_s: float, onset_s: float
) -> tuple[int, int]:
    """``[k_a, k_b)``: the phase's samples from its motion onset (``moving_part``'s rule)."""
    k0, k1 = _span(ph, phase)
    a, _v = moving_start(t[k0:k1], x[k0:k1], smooth_s, onset_s)
    return k0 + a, k1


def _rollouts(m: PhaseDS, t: Array, x: Array) -> tuple[Array, Array]:
    """From the demo's start to its end: on its steps, and run to convergence (20 × as long)."""
    dt = float(np.median(np.diff(t)))
    return m.rollout(x[0], dt, len(t) - 1, x[-1]), m.rollout(x[0], dt, 20 * len(t), x[-1])


def _interp(t_common: Array, x_ref: Array, t: Array) -> Array:
    return np.column_stack([np.interp(t, t_common, x_ref[:, c]) for c in range(3)])


def like_for_like(
    pd: PhasedDemos,
    models: dict[int, PhaseDS],
    x_ref: Array,
    raw: tuple[RawDemo, ...] = (),
    smooth_s: float = 0.0,
    onset_s: float = 0.0,
) -> dict[str, dict[str, float]]:
    """Per DS (``ds2``, ``ds1``, ``ds3``): ``{ref|seds}_{way}_{mean|rmse}_m`` for each way of
    :data:`MEASURES` (the ``raw_`` ones only with ``raw``), m.

    Parameters
    ----------
    pd : PhasedDemos
        The aligned demos and their phases on the common axis ``pd.demos.t_common``.
    models : dict of phase -> PhaseDS
    x_ref : array, shape (M, 3), m, W
        The DMP's (GMR) reference at ``pd.demos.t_common``.
    raw : tuple of RawDemo
        The same demos as recorded (matched by name; a name not in ``pd`` is skipped).
    smooth_s, onset_s : float, s
        The motion onset's windows (``[vic] seds_smooth_s``, ``seds_onset_s``).
    """
    d = pd.demos
    tc = d.t_common
    index = {name: i for i, name in enumerate(d.names)}
    res = {}
    for phase, m in models.items():
        e: dict[str, list[Array]] = {}

        def add(key: str, dist: Array, e: dict[str, list[Array]] = e) -> None:
            e.setdefault(key, []).append(dist)

        for i, ph in enumerate(pd.phases):
            t, x = d.t[i], d.x_world[i]
            ka, kb = _moving(t, x, phase, ph, smooth_s, onset_s)
            if kb - ka < 3:
                continue
            tt, xx = t[ka:kb], x[ka:kb]
            ref = _interp(tc, x_ref, tt)
            on_steps, full = _rollouts(m, tt, xx)
            add("ref_aligned_time", time_indexed_error(ref, xx))
            add("seds_aligned_time", time_indexed_error(on_steps, xx))
            add("ref_aligned_dtw", dtw_aligned_error(xx, ref))
            add("seds_aligned_dtw", dtw_aligned_error(xx, full))
        for r in raw:
            if r.name not in index:
                continue
            i = index[r.name]
            ka, kb = _moving(r.t, r.x, phase, r.phases, smooth_s, onset_s)
            ca, cb = _moving(d.t[i], d.x_world[i], phase, pd.phases[i], smooth_s, onset_s)
            if kb - ka < 3 or cb - ca < 3:
                continue
            tt, xx = r.t[ka:kb], r.x[ka:kb]
            on_steps, full = _rollouts(m, tt, xx)
            # the reference from this demo's onset on the common axis, the same time elapsed
            add("ref_raw_time", time_indexed_error(_interp(tc, x_ref, d.t[i][ca] + tt - tt[0]), xx))
            add("seds_raw_time", time_indexed_error(on_steps, xx))
            add("ref_raw_dtw", dtw_aligned_error(xx, _interp(tc, x_ref, d.t[i][ca:cb])))
            add("seds_raw_dtw", dtw_aligned_error(xx, full))
        out = {}
        for key, dists in e.items():
            mean, rmse = summary(dists)
            out[f"{key}_mean_m"], out[f"{key}_rmse_m"] = mean, rmse
        res[DS_OF_PHASE[phase]] = out
    return res


def va_rollout(
    ds2: PhaseDS,
    speed: GMRModel,
    x0: Array,
    end: Array,
    force: Array,
    dt: float,
    reach_m: float,
    v_max: float,
) -> Array:
    """The approach under the VA (eq. (10), ``γ < 0``): DS2's direction at ``v_d(F_k)``.

    ``force (n, 3)`` N, W, is the force felt at each step (the demo's, on its clock);
    the knife holds once within ``reach_m`` of ``end`` (where the cut begins).

    Returns
    -------
    x : array, shape (n, 3), m
    """
    v_d = np.clip(speed.predict(force)[:, 0], 0.0, v_max)
    out = np.empty((len(force), 3))
    out[0] = x0
    for k in range(len(force) - 1):
        f = ds2.velocity(out[k], end)[0]
        nf = float(np.linalg.norm(f))
        near = np.linalg.norm(out[k] - end) < reach_m
        out[k + 1] = out[k] if near or nf < 1e-12 else out[k] + dt * v_d[k] * f / nf
    return out


def va_pos_rmse(
    pd: PhasedDemos,
    ds2: PhaseDS,
    speed: GMRModel,
    reach_m: float,
    v_max: float,
    smooth_s: float = 0.0,
    onset_s: float = 0.0,
) -> float:
    """``pos_rmse_m`` of the approach (phase 1) as the VA runs it (:func:`va_rollout`), m:
    from each demo's motion onset, on its steps and with its force, against the demo."""
    f = force_world(pd)
    d = pd.demos
    err = []
    for i, ph in enumerate(pd.phases):
        ka, kb = _moving(d.t[i], d.x_world[i], 1, ph, smooth_s, onset_s)
        if kb - ka < 3:
            continue
        tt, xx = d.t[i, ka:kb], d.x_world[i, ka:kb]
        dt = float(np.median(np.diff(tt)))
        roll = va_rollout(ds2, speed, xx[0], xx[-1], f[i, ka:kb], dt, reach_m, v_max)
        err.append(time_indexed_error(roll, xx))
    return summary(err)[1]
