"""Dynamic time warping of the demos of a scenario onto the axis of a reference demo.

Multi-dimensional DTW (``dtaidistance.dtw_ndim``, its C path) on standardised
features. Each *group* of columns (position, orientation, force, torque) is
divided by one scale, its RMS about the demo means pooled over all demos, so
that within a group the geometry is kept (a near-constant axis is not blown up
to unit variance, which would let tremor drive the warp) while metres and
newtons weigh the same. The scale never falls below the group's noise floor
(:data:`SCALE_FLOOR`): a group that hardly varies in this scenario (a tool held
at one tilt, a cut without torque) keeps its physical size instead of having
its noise standardised up to the weight of a real motion.

Quaternion signs. ``q`` and ``-q`` are one rotation, and each demo table is
only sign-continuous *within* itself: two demos may sit in opposite
hemispheres, and compared as they are their quaternion components run in
opposite directions. Every demo's quaternion columns are therefore flipped, as
a whole, into the hemisphere of the first demo before anything is compared.

Offsets. Demos of one scenario are made at slightly different places and tool
tilts; such a constant offset is not timing and must not drive the warp. The
per-demo mean is a poor estimate of it: a demo that dwells longer at the start
has its mean pulled there, which shifts the whole series and biases every
correspondence. So the offset of position and orientation is estimated *along
the warping path* — the mean of ``demo[j] − reference[i]`` over the matched
pairs — and the path is recomputed, until the offset settles (at most
``offset_iterations`` times). The
force and torque are compensated already and are compared as they are.

The tool point. DTW compares the path of the tool point ``x + R p``, not of
the flange: ``p`` is estimated from the matched pairs (:mod:`cutpipe.align.toolpoint`).

Low-pass. Tremor (6–12 Hz) and fusion noise carry no phase; the compared
features are smoothed with a Gaussian of ``lowpass_s`` (zero phase) first.
Speed and wrench do carry phase within a demo, but not across demos of
different speeds (the tissue's drag grows with speed): measured against the
generator's truth they spoil the alignment (docs/fit.md), so the default
features stay the position.

Reference: the *medoid*, the demo with the least summed DTW distance to the
others. It is a real demonstration — a trajectory a person actually made,
with its real timing — whereas a DBA barycentre is a synthetic average whose
time axis drifts with the iterations and whose sharp events (contact onset)
are smeared; the medoid also needs no iterations and is deterministic.

Correspondence. The path is a staircase: where the demo is faster than the
reference several reference samples share one demo index. The fractional
index ``j(i)`` is the mean ``j`` per ``i``, smoothed with a short centred
moving average (``smooth_samples``), kept monotone and end to end; each demo
is then sampled at ``j(i)`` (linear interpolation; quaternions renormalised).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from dtaidistance import dtw_ndim
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d

from cutpipe.align.toolpoint import POSITION, QUAT, tool_point
from cutpipe.core.frames import rotation_from_quat

__all__ = ["FEATURE_GROUPS", "WarpResult", "correspondence", "dtw_align", "warp_series"]

Array = NDArray[np.float64]

FEATURE_GROUPS = (("x", "y", "z"), ("qw", "qx", "qy", "qz"), ("fx", "fy", "fz"), ("tx", "ty", "tz"))
#: Groups whose per-demo constant offset is removed (place and tilt of the hand).
OFFSET_GROUPS = ("x", "y", "z", "qw", "qx", "qy", "qz")
#: Offset change (in units of the group RMS) below which the re-estimation stops.
OFFSET_TOL = 1e-3
#: Smallest scale of each group (position, orientation, force, torque), in its own
#: unit: a few times the tremor and noise of a fused demo table (1 mm; 0.01 of a
#: quaternion component, about 1.1°; 0.2 N; 0.02 N·m). Variation below it is noise.
SCALE_FLOOR = (1e-3, 1e-2, 0.2, 0.02)
#: Default Gaussian low-pass of the compared features, s (about 4 Hz at -3 dB).
LOWPASS_S = 0.04
#: Default re-estimations of the tool point.
TOOL_POINT_ITERATIONS = 3


@dataclass(frozen=True, eq=False)
class WarpResult:
    """DTW of L demos against a reference.

    Attributes
    ----------
    reference : int
        Index of the reference (medoid) demo.
    distances : array, shape (L, L)
        Pairwise DTW distances of the standardised features.
    paths : list of array, shape (n_path, 2), int
        Per demo: ``(i, j)`` pairs, ``i`` on the reference, ``j`` on the demo;
        monotone, from ``(0, 0)`` to ``(M - 1, n_j - 1)``.
    j_of_i : list of array, shape (M,)
        Per demo: the (fractional) demo index matched to each reference index.
    tool_point : array, shape (3,), m
        The tool point ``p`` in the flange frame whose path was compared
        (zeros: the flange itself).
    """

    reference: int
    distances: Array
    paths: list[NDArray[np.int64]]
    j_of_i: list[Array]
    tool_point: Array


def _scales(centred: Sequence[Array], features: Sequence[str]) -> Array:
    """One scale per feature group: its pooled RMS, never below the group's floor."""
    pooled = np.vstack(centred)
    scale = np.ones(len(features))
    for group, floor in zip(FEATURE_GROUPS, SCALE_FLOOR, strict=True):
        cols = [i for i, f in enumerate(features) if f in group]
        if cols:
            rms = float(np.sqrt(np.mean(pooled[:, cols] ** 2)))
            scale[cols] = max(rms, floor)
    return scale


def _same_hemisphere(series: Sequence[dict[str, Array]]) -> list[dict[str, Array]]:
    """The demos with their quaternion columns flipped towards the first demo's."""
    if not series or not all(q in series[0] for q in QUAT):
        return list(series)
    mean = [np.mean(np.column_stack([s[q] for q in QUAT]), axis=0) for s in series]
    out = []
    for s, m in zip(series, mean, strict=True):
        if float(np.dot(m, mean[0])) < 0:
            s = {k: (-v if k in QUAT else v) for k, v in s.items()}
        out.append(s)
    return out


def _path(ref: Array, demo: Array) -> NDArray[np.int64]:
    return np.asarray(dtw_ndim.warping_path(ref, demo, use_c=True), dtype=np.int64)


def correspondence(path: NDArray[np.int64], M: int, n: int, smooth_samples: int) -> Array:
    """The fractional demo index of every reference index from a warping path.

    Parameters
    ----------
    path : array, shape (n_path, 2), int
        ``(i, j)`` pairs, monotone, end to end.
    M, n : int
        Lengths of the reference and of the demo.
    smooth_samples : int
        Width of the centred moving average; ``1`` keeps the staircase.

    Returns
    -------
    j_of_i : array, shape (M,)
        Non-decreasing, ``j_of_i[0] = 0`` and ``j_of_i[-1] = n - 1``.
    """
    sums = np.bincount(path[:, 0], weights=path[:, 1].astype(np.float64), minlength=M)
    j: Array = sums / np.bincount(path[:, 0], minlength=M)
    w = int(smooth_samples)
    if w > 1 and M > w:
        padded = np.concatenate([np.full(w, j[0]), j, np.full(w, j[-1])])
        j = np.convolve(padded, np.ones(w) / w, mode="same")[w:-w]
    j = np.clip(np.maximum.accumulate(j), 0.0, n - 1.0)
    j[0], j[-1] = 0.0, n - 1.0
    return j


def _rates(series: Sequence[dict[str, Array]]) -> list[float]:
    """Samples per second of each demo (from its ``t`` column; 0 when it has none)."""
    out = []
    for s in series:
        t = s.get("t")
        dt = float(np.median(np.diff(t))) if t is not None and len(t) > 1 else 0.0
        out.append(1.0 / dt if dt > 0 else 0.0)
    return out


def dtw_align(
    series: Sequence[dict[str, Array]],
    features: Sequence[str],
    offset_iterations: int = 20,
    smooth_samples: int = 9,
    lowpass_s: float = LOWPASS_S,
    tool_point_iterations: int = TOOL_POINT_ITERATIONS,
) -> WarpResult:
    """Medoid reference and the warping path of every demo against it.

    Parameters
    ----------
    series : list of dict of column name to array (n_l,)
        The demos (at least one), columns of the demo table; when they carry
        all of ``qw, qx, qy, qz`` the quaternions are brought into one
        hemisphere first (see the module doc).
    features : sequence of str
        The columns compared.
    offset_iterations : int
        Most re-estimations of each demo's position/orientation offset along its
        path (it stops earlier once the offset moves by less than ``OFFSET_TOL``).
    smooth_samples : int
        See :func:`correspondence`.
    lowpass_s : float, s
        Standard deviation of the Gaussian low-pass of the compared features
        (needs a ``t`` column; ``0`` compares them as they are).
    tool_point_iterations : int
        Re-estimations of the tool point whose path is compared (needs the
        quaternion columns and a position feature; ``0`` compares the flange).
    """
    series = _same_hemisphere(series)
    n = len(series)
    rates = _rates(series)
    pos_cols = np.array([f in POSITION for f in features])
    can_tool = n > 1 and pos_cols.any() and all(q in series[0] for q in QUAT)
    point = np.zeros(3)

    def raw_of(p: Array) -> list[Array]:
        out = []
        for s, rate in zip(series, rates, strict=True):
            r = np.column_stack([s[f] for f in features]).astype(np.float64)
            if np.any(p != 0):
                q = np.column_stack([s[c] for c in QUAT])
                tip = rotation_from_quat(q).apply(p)
                r[:, pos_cols] += tip[:, [POSITION.index(f) for f in features if f in POSITION]]
            if lowpass_s > 0 and rate > 0:
                r = gaussian_filter1d(r, lowpass_s * rate, axis=0, mode="nearest")
            out.append(r)
        return out

    raw = raw_of(point)
    ref, D, paths = _warp(raw, features, offset_iterations, None)
    for _ in range(tool_point_iterations if can_tool else 0):
        point = tool_point(series, ref, paths)
        raw = raw_of(point)
        _, _, paths = _warp(raw, features, offset_iterations, ref)
    M = len(raw[ref])
    j_of_i = [
        correspondence(path, M, len(r), smooth_samples) for path, r in zip(paths, raw, strict=True)
    ]
    return WarpResult(ref, D, paths, j_of_i, point)


def _warp(
    raw: list[Array], features: Sequence[str], offset_iterations: int, ref: int | None
) -> tuple[int, Array, list[NDArray[np.int64]]]:
    """Reference (the medoid unless given), distances and paths of the feature series ``raw``."""
    off_cols = np.array([f in OFFSET_GROUPS for f in features])
    offsets = [np.where(off_cols, r.mean(axis=0), 0.0) for r in raw]
    scale = _scales([r - np.mean(r, axis=0) for r in raw], features)

    def feats(k: int) -> Array:
        return np.ascontiguousarray((raw[k] - offsets[k]) / scale)

    n = len(raw)
    D = np.zeros((n, n))
    if ref is None:
        if n > 1:
            D = np.asarray(
                dtw_ndim.distance_matrix([feats(k) for k in range(n)], use_c=True),
                dtype=np.float64,
            )
            D = np.where(np.isfinite(D), D, 0.0)
            D = np.maximum(D, D.T)
        ref = int(np.argmin(D.sum(axis=1)))
    M = len(raw[ref])
    paths: list[NDArray[np.int64]] = []
    for k in range(n):
        if k == ref:
            path = np.column_stack([np.arange(M), np.arange(M)]).astype(np.int64)
        else:
            path = _path(feats(ref), feats(k))
            for _ in range(offset_iterations):
                diff = raw[k][path[:, 1]] - (raw[ref][path[:, 0]] - offsets[ref])
                new = np.where(off_cols, diff.mean(axis=0), 0.0)
                change = float(np.max(np.abs(new - offsets[k]) / scale))
                offsets[k] = new
                if change < OFFSET_TOL:
                    break
                path = _path(feats(ref), feats(k))
        paths.append(path)
    return ref, D, paths


def warp_series(columns: dict[str, Array], j_of_i: Array) -> dict[str, Array]:
    """A demo's columns sampled at fractional indices ``j_of_i`` (M,).

    Quaternion columns ``qw, qx, qy, qz`` (sign continuous) are renormalised.
    """
    idx = np.arange(len(next(iter(columns.values()))), dtype=np.float64)
    out = {name: np.interp(j_of_i, idx, col) for name, col in columns.items()}
    if all(q in out for q in ("qw", "qx", "qy", "qz")):
        q = np.column_stack([out[c] for c in ("qw", "qx", "qy", "qz")])
        q /= np.linalg.norm(q, axis=1)[:, None]
        for i, c in enumerate(("qw", "qx", "qy", "qz")):
            out[c] = q[:, i]
    return out
