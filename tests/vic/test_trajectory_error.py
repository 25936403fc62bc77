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
