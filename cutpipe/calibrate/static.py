"""Static windows of a calibration session: where the robot holds the tool still.

The flange speed and angular speed are measured by differences over
``speed_window_s`` of the flange pose stream (default: five flange periods).
A sample is still below both speed thresholds; by default these come from the
session's own noise floor: ``NOISE_FACTOR`` times a robust estimate of the
speed noise of the quietest samples (the median of the lowest quartile of the
speeds), bounded below by :data:`SPEED_FLOOR` (noise-free streams) and above by
:data:`SPEED_CAP` (a session that never stands still must not make its own
slow moves still). A run of still samples is a candidate; its ends are
trimmed where the pose has not yet settled (it is further from the window's
median pose than ``SETTLE_FACTOR`` times the position / rotation noise) and
by ``TRIM_FRACTION`` of the remaining length at each end. A window must then
hold enough samples to average: ``MIN_CAMERA_FRAMES`` camera frames and
``MIN_FLANGE_SAMPLES`` flange samples (``min_static_s`` from the stream
rates). Each config key, when set, overrides its estimate.

Runs of samples below ``SLOW_FACTOR`` times the thresholds that contain no
still core long enough are reported as *moving*, with their speed against the
threshold. Per window: the mean flange pose (chordal L2 rotation mean), the
marker detections of each camera inside it, and the mean wrench.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from cutpipe.calibrate.params import CalibrateParams
from cutpipe.calibrate.windows import (
    Observations,
    StaticSearch,
    StaticWindow,
    mean_transform,
    median_period_s,
)
from cutpipe.core.camera import CAMERAS

__all__ = [
    "Observations",
    "StaticSearch",
    "StaticWindow",
    "find_static_windows",
    "mean_transform",
    "median_period_s",
]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Still threshold per robust speed-noise estimate.
NOISE_FACTOR = 4.0
#: Least and largest automatic thresholds: (m/s, deg/s).
SPEED_FLOOR = (1e-4, 0.05)
SPEED_CAP = (0.005, 2.0)
#: Candidate (slow) runs are below this multiple of the thresholds.
SLOW_FACTOR = 3.0
#: A sample has settled within this multiple of the pose noise of its window.
SETTLE_FACTOR = 4.0
#: Least settling tolerances: (m, rad), for noise-free streams.
SETTLE_FLOOR = (2e-5, np.deg2rad(0.002))
#: Cut from each end of a settled window, as a share of its length.
TRIM_FRACTION = 0.1
#: Least camera frames and flange samples a window must hold.
MIN_CAMERA_FRAMES = 3
MIN_FLANGE_SAMPLES = 5
#: Least wrench samples a window must hold to be used by gravity.
MIN_WRENCH_SAMPLES = 5


def _speeds(t_ns: IntArray, T_world_flange: Array, span_s: float) -> tuple[Array, Array]:
    """Linear (m/s) and angular (rad/s) speed per sample, differences over ``span_s``."""
    t = (t_ns - t_ns[0]) * 1e-9
    idx = np.arange(t.size)
    lo = np.minimum(np.searchsorted(t, t - 0.5 * span_s, side="left"), idx)
    hi = np.maximum(np.searchsorted(t, t + 0.5 * span_s, side="right") - 1, idx)
    same = hi == lo
    hi = np.where(same & (hi < t.size - 1), hi + 1, hi)
    lo = np.where(same & (hi == lo) & (lo > 0), lo - 1, lo)
    dt = np.maximum(t[hi] - t[lo], 1e-9)
    p = T_world_flange[:, :3, 3]
    speed = np.linalg.norm(p[hi] - p[lo], axis=1) / dt
    R = T_world_flange[:, :3, :3]
    R_rel = np.einsum("nji,njk->nik", R[lo], R[hi])
    ang = Rotation.from_matrix(R_rel).magnitude() / dt
    return speed, np.asarray(ang, dtype=np.float64)


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Inclusive index ranges of the True runs of ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _noise(x: Array) -> float:
    """Robust noise level of a speed series: the median of its lowest quartile."""
    low = x[x <= np.quantile(x, 0.25)]
    return float(np.median(low)) if low.size else 0.0


def _threshold(user: float | None, noise: float, bounds: tuple[float, float]) -> float:
    if user is not None:
        return float(user)
    return float(np.clip(NOISE_FACTOR * noise, bounds[0], bounds[1]))


def _pose_noise(T: Array, still: NDArray[np.bool_]) -> tuple[float, float]:
    """Per-sample position (m) and rotation (rad) noise from consecutive still samples."""
    both = still[1:] & still[:-1]
    if both.sum() < 4:
        return SETTLE_FLOOR
    dp = np.linalg.norm(np.diff(T[:, :3, 3], axis=0)[both], axis=1)
    R_rel = np.einsum("nji,njk->nik", T[:-1, :3, :3][both], T[1:, :3, :3][both])
    dr = Rotation.from_matrix(R_rel).magnitude()
    return float(np.median(dp)) / np.sqrt(2.0), float(np.median(dr)) / np.sqrt(2.0)


def _settled(T: Array, tol: tuple[float, float]) -> tuple[int, int] | None:
    """First and last sample of a run within ``tol`` of the run's median pose."""
    n = len(T)
    mid = T[n // 4 : max(n // 4 + 1, 3 * n // 4)]
    p_ref = np.median(mid[:, :3, 3], axis=0)
    R_ref = Rotation.from_matrix(mid[:, :3, :3]).mean().as_matrix()
    dp = np.linalg.norm(T[:, :3, 3] - p_ref, axis=1)
    dr = Rotation.from_matrix(np.einsum("ji,njk->nik", R_ref, T[:, :3, :3])).magnitude()
    ok = np.flatnonzero((dp <= tol[0]) & (dr <= tol[1]))
    return (int(ok[0]), int(ok[-1])) if ok.size else None


def find_static_windows(
    t_ns: IntArray,
    T_world_flange: Array,
    params: CalibrateParams,
    observations: Mapping[str, Observations] | None = None,
    wrench_t_ns: IntArray | None = None,
    wrench_sensor: Array | None = None,
) -> StaticSearch:
    """Find the static windows of a flange pose stream.

    Parameters
    ----------
    t_ns : array, shape (n,), int64 ns, increasing
    T_world_flange : array, shape (n, 4, 4)
    params : CalibrateParams
        ``None`` thresholds are estimated from the data.
    observations : dict camera -> Observations, optional
        Stamps on the robot clock (camera time offsets already removed).
    wrench_t_ns : array, shape (m,), int64 ns, optional
    wrench_sensor : array, shape (m, 6), N and N·m in S, optional

    Returns
    -------
    StaticSearch
    """
    period = median_period_s(t_ns) if t_ns.size > 1 else 0.01
    span = params.speed_window_s or float(np.clip(5 * period, 0.02, 0.1))
    if t_ns.size < 2:
        return StaticSearch([], np.nan, np.nan, span, np.nan, np.nan, np.nan)
    speed, ang = _speeds(t_ns, T_world_flange, span)
    v_noise, w_noise = _noise(speed), float(np.rad2deg(_noise(ang)))
    v_max = _threshold(params.max_speed_m_s, v_noise, (SPEED_FLOOR[0], SPEED_CAP[0]))
    w_max = _threshold(params.max_angular_speed_deg_s, w_noise, (SPEED_FLOOR[1], SPEED_CAP[1]))
    obs_t = [o.t_ns for o in (observations or {}).values() if o.t_ns.size > 1]
    cam_periods = [median_period_s(t) for t in obs_t]
    min_s = params.min_static_s
    if min_s is None:
        min_s = max([MIN_FLANGE_SAMPLES * period, *(MIN_CAMERA_FRAMES * p for p in cam_periods)])
    still = (speed < v_max) & (ang < np.deg2rad(w_max))
    slow = (speed < SLOW_FACTOR * v_max) & (ang < np.deg2rad(SLOW_FACTOR * w_max))
    sp, sr = _pose_noise(T_world_flange, still)
    tol = (max(SETTLE_FACTOR * sp, SETTLE_FLOOR[0]), max(SETTLE_FACTOR * sr, SETTLE_FLOOR[1]))
    windows: list[StaticWindow] = []
    for j0, j1 in _runs(slow):
        sel = slice(j0, j1 + 1)
        dur = (t_ns[j1] - t_ns[j0]) * 1e-9
        cores = [(a + j0, b + j0) for a, b in _runs(still[sel])]
        found = [_window(t_ns, T_world_flange, a, b, tol, params.trim_s, min_s) for a, b in cores]
        good = [w for w in found if not w.reject]
        if good:
            windows.extend(good)
        elif not found and dur < min_s:
            continue  # a slow-down inside a move, not a hold
        elif found and (dur < min_s or still[sel].mean() >= 0.5):
            windows.append(max(found, key=lambda w: w.duration_s))
            continue
        # Slow but not still for long: a drift, reported as moving.
        for a, b in _runs(~still[sel]) if good else [(0, j1 - j0)]:
            a, b = a + j0, b + j0
            if (t_ns[b] - t_ns[a]) * 1e-9 < min_s:
                continue
            part = slice(a, b + 1)
            reject = (
                f"moving (median speed {np.median(speed[part]) * 1e3:.2f} mm/s, "
                f"{np.rad2deg(np.median(ang[part])):.2f} deg/s; max_speed_m_s "
                f"{v_max * 1e3:.2f} mm/s, max_angular_speed_deg_s {w_max:.2f} deg/s)"
            )
            T_mean = mean_transform(T_world_flange[part])
            windows.append(StaticWindow(int(t_ns[a]), int(t_ns[b]), T_mean, reject=reject))
    windows.sort(key=lambda w: w.t_start_ns)
    windows = [_contents(w, observations, wrench_t_ns, wrench_sensor) for w in windows]
    return StaticSearch(windows, v_max, w_max, span, float(min_s), v_noise, w_noise)


def _window(
    t_ns: IntArray,
    T: Array,
    i0: int,
    i1: int,
    tol: tuple[float, float],
    trim_s: float | None,
    min_s: float,
) -> StaticWindow:
    """Trim one still run and check its length."""
    if trim_s is not None:
        trim_ns = int(round(trim_s * 1e9))
        t0, t1 = int(t_ns[i0]) + trim_ns, int(t_ns[i1]) - trim_ns
    else:
        s = _settled(T[i0 : i1 + 1], tol)
        a, b = (i0, i1) if s is None else (i0 + s[0], i0 + s[1])
        cut = int(round(TRIM_FRACTION * (int(t_ns[b]) - int(t_ns[a]))))
        t0, t1 = int(t_ns[a]) + cut, int(t_ns[b]) - cut
    inside = (t_ns >= t0) & (t_ns <= t1)
    if not inside.any():
        sel = slice(i0, i1 + 1)
        dur = (t_ns[i1] - t_ns[i0]) * 1e-9
        reject = f"too short ({dur:.2f} s before trimming, 0 s after; min_static_s {min_s:.2f} s)"
        return StaticWindow(int(t_ns[i0]), int(t_ns[i1]), mean_transform(T[sel]), reject=reject)
    dur = (t1 - t0) * 1e-9
    reject = f"too short ({dur:.2f} s < min_static_s {min_s:.2f} s)" if dur < min_s else ""
    return StaticWindow(t0, t1, mean_transform(T[inside]), reject=reject)


def _contents(
    w: StaticWindow,
    observations: Mapping[str, Observations] | None,
    wrench_t_ns: IntArray | None,
    wrench_sensor: Array | None,
) -> StaticWindow:
    """The detections and the mean wrench inside a window."""
    t0, t1 = w.t_start_ns, w.t_end_ns
    dets: dict[str, IntArray] = {}
    for cam in CAMERAS:
        obs = (observations or {}).get(cam)
        if obs is not None:
            dets[cam] = np.flatnonzero((obs.t_ns >= t0) & (obs.t_ns <= t1)).astype(np.int64)
    w_mean: Array | None = None
    n_w = 0
    if wrench_t_ns is not None and wrench_sensor is not None:
        in_w = (wrench_t_ns >= t0) & (wrench_t_ns <= t1)
        n_w = int(in_w.sum())
        if n_w:
            w_mean = wrench_sensor[in_w].mean(axis=0)
    return StaticWindow(t0, t1, w.T_world_flange, dets, w_mean, n_w, w.reject)
