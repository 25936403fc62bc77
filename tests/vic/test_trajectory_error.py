"""The time-indexed and DTW-aligned measures, and the like-for-like table, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.learn.demos import DemoSet
from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.like_for_like import RawDemo, like_for_like
from cutpipe.vic.motion import PhaseDS
from cutpipe.vic.phases import Phases
from cutpipe.vic.trajectory_error import dtw_aligned_error, summary, time_indexed_error

DT, V = 0.01, 0.05  # s, m/s


def _ramp(t: np.ndarray, t0: float, dur: float = 1.0) -> np.ndarray:
    """At rest, then along x at V for ``dur`` from ``t0``, then at rest: (n, 3) m."""
    s = V * np.clip(t - t0, 0.0, dur)
    return np.column_stack([s, 0.2 * s, np.zeros_like(t)])


def test_a_time_shifted_copy_is_off_by_shift_times_speed_in_time_and_not_after_dtw() -> None:
    t = np.arange(0.0, 3.0, DT)
    shift = 0.3
    a, b = _ramp(t, 0.8), _ramp(t, 0.8 + shift)
    speed = V * np.hypot(1.0, 0.2)
    d = time_indexed_error(a, b)
    on = (t >= 0.8 + shift) & (t <= 1.8)  # both on the ramp... a ahead by the shift
    np.testing.assert_allclose(d[on], speed * shift, rtol=1e-9)
    assert d.max() == pytest.approx(speed * shift, rel=1e-9)
    # the staircase of the DTW path matches every sample to its twin exactly
    assert dtw_aligned_error(a, b, smooth_samples=1).max() < 1e-12
    assert dtw_aligned_error(b, a, smooth_samples=1).max() < 1e-12
    # the align stage's smoothed correspondence: off only at the ramp's two corners
    mean, _rmse = summary([dtw_aligned_error(a, b)])
    assert mean < 0.01 * speed * shift


def test_an_offset_is_an_error_both_ways() -> None:
    t = np.arange(0.0, 3.0, DT)
    a = _ramp(t, 0.8)
    off = np.array([0.0, 0.0, 0.004])
    np.testing.assert_allclose(time_indexed_error(a, a + off), 0.004, rtol=1e-9)
    np.testing.assert_allclose(dtw_aligned_error(a, a + off), 0.004, rtol=1e-9)
    with pytest.raises(ValueError, match="not on one clock"):
        time_indexed_error(a, a[1:])


def _linear_ds(gain: float) -> PhaseDS:
    """``ξ̇ = −gain ξ`` as a one-component SEDS."""
    A = -gain * np.eye(3)
    cov = np.block([[np.eye(3), A.T], [A, A @ A.T + 1e-6 * np.eye(3)]])
    return PhaseDS(np.ones(1), np.zeros((1, 6)), cov[None], np.zeros(3), A[None], 0.0)


def test_like_for_like_measures_the_reference_and_the_rollout_on_the_same_samples() -> None:
    # phase 1 = [0, 2) s: at rest 0.5 s, a 1 s ramp at V, at rest; the raw demo is the
    # same motion 0.3 s later (a longer idle head), its phases 30 samples later
    t = np.arange(0.0, 6.0, DT)
    n, lag = len(t), 30
    x = _ramp(t, 0.5)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (1, n, 1))
    demos = DemoSet(("d",), t[None], x[None], quat, np.zeros((1, n, 6)))
    pd = PhasedDemos(demos, (Phases(200, 400, n, np.eye(3)[0]),), "table")
    t_raw = np.arange(0.0, 6.0 + lag * DT - DT / 2, DT)
    ph_raw = Phases(230, 430, len(t_raw), np.eye(3)[0])
    raw = (RawDemo("d", t_raw, _ramp(t_raw, 0.5 + lag * DT), ph_raw),)
    ds = _linear_ds(2.0)
    speed, shift = V * np.hypot(1.0, 0.2), 0.2

    exact = like_for_like(pd, {1: ds}, x, raw)["ds2"]
    for way in ("aligned_time", "raw_time"):
        assert exact[f"ref_{way}_mean_m"] < 1e-12, way
    for way in ("aligned_dtw", "raw_dtw"):  # the smoothed correspondence at the corners
        assert exact[f"ref_{way}_mean_m"] < 1e-5, way
    # the rollout from the motion onset (0.5 s) to the phase's end on the demo's steps,
    # in closed form: Euler steps of ξ̇ = −2ξ from the start towards the end
    seg = x[50:200]
    k = np.arange(len(seg))[:, None]
    roll = seg[-1] + (seg[0] - seg[-1]) * (1.0 - 2.0 * DT) ** k
    want = np.sqrt(np.mean(np.sum((roll - seg) ** 2, axis=1)))
    assert exact["seds_aligned_time_rmse_m"] == pytest.approx(want, rel=1e-9)
    assert exact["seds_raw_time_rmse_m"] == pytest.approx(want, rel=1e-9)

    # the reference 0.2 s late: 0.2 s ramping up to V * 0.2 off, 0.8 s at it, 0.2 s down,
    # 0.3 s on time, from the onset; after DTW, on time
    late = like_for_like(pd, {1: ds}, _ramp(t, 0.5 + shift), raw)["ds2"]
    for way in ("aligned_time", "raw_time"):
        assert late[f"ref_{way}_mean_m"] == pytest.approx(100 / 150 * speed * shift, rel=0.03)
        rms = np.sqrt((2 * 20 / 3 + 80) / 150) * speed * shift
        assert late[f"ref_{way}_rmse_m"] == pytest.approx(rms, rel=0.03)
    for way in ("aligned_dtw", "raw_dtw"):
        assert late[f"ref_{way}_mean_m"] < 0.02 * speed * shift
    # the rollouts do not depend on the reference
    assert late["seds_raw_dtw_rmse_m"] == exact["seds_raw_dtw_rmse_m"]


def test_the_va_approach_runs_along_ds2_at_the_learned_speed_and_holds_at_the_target() -> None:
    from cutpipe.vic.gmr_nd import GMRModel
    from cutpipe.vic.like_for_like import va_pos_rmse, va_rollout

    # a speed GMR of one component whose speed does not depend on the force: 0.04 m/s
    cov = np.diag([1.0, 1.0, 1.0, 1e-6])
    speed = GMRModel(np.ones(1), np.array([[0.0, 0.0, 0.0, 0.04]]), cov[None], 3, {})
    ds2 = _linear_ds(2.0)  # slow near its target: no VA would crawl there
    x0, end = np.array([0.096, 0.0, 0.072]), np.zeros(3)  # 0.12 m: 300 steps of 0.4 mm
    n = 400
    roll = va_rollout(ds2, speed, x0, end, np.zeros((n, 3)), DT, 0.0021, 0.2)
    # straight to the target at 0.04 m/s, then held within reach
    want = np.maximum(0.12 - 0.04 * DT * np.arange(n), 0.0)[:, None] * x0 / 0.12
    arrive = int(np.argmax(np.linalg.norm(want, axis=1) < 0.0021))
    assert arrive == 295
    np.testing.assert_allclose(roll[: arrive + 1], want[: arrive + 1], atol=1e-12)
    assert np.all(roll[arrive:] == roll[arrive])
    # capped at v_max
    slow = va_rollout(ds2, speed, x0, end, np.zeros((n, 3)), DT, 0.002, 0.01)
    assert np.linalg.norm(slow[1] - slow[0]) == pytest.approx(0.01 * DT, rel=1e-12)
    # a demo that moves so, to its phase-1 end at the target, is reproduced
    t = np.arange(0.0, 6.0, DT)
    x = np.zeros((len(t), 3))
    x[:n] = want
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (1, len(t), 1))
    demos = DemoSet(("d",), t[None], x[None], quat, np.zeros((1, len(t), 6)))
    pd = PhasedDemos(demos, (Phases(350, 500, len(t), np.eye(3)[0]),), "table")
    assert va_pos_rmse(pd, ds2, speed, 1e-9, 0.2) < 1e-9
    # ... and DS2 at its own speed is not (it slows down towards the target)
    assert va_pos_rmse(pd, ds2, speed, 1e-9, 0.2) < 1e-3 * np.sqrt(
        np.mean(np.sum((ds2.rollout(x0, DT, 349) - x[:350]) ** 2, axis=1))
    )
