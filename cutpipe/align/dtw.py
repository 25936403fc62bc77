"""Dynamic time warping of the demos of a scenario onto the axis of a reference demo.

Multi-dimensional DTW (``dtaidistance.dtw_ndim``, its C path) on standardised
features. Standardisation is per *group* of columns (position, orientation,
force, torque): each demo's mean is removed (offsets between demos are not
timing), and each group is divided by its RMS pooled over all demos, so that
within a group the geometry is kept (a near-constant axis is not blown up to
unit variance, which would let tremor drive the warp) while metres and
newtons weigh the same.

Reference: the *medoid*, the demo with the least summed DTW distance to the
others. It is a real demonstration — a trajectory a person actually made,
with its real timing — whereas a DBA barycentre is a synthetic average whose
time axis drifts with the iterations and whose sharp events (contact onset)
are smeared; the medoid also needs no iterations and gives a deterministic
result. Each demo is warped onto the reference axis: reference sample ``i``
takes the demo at the mean of the indices ``j`` the path matches to ``i``,
interpolated linearly (quaternions: normalised after interpolation).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from dtaidistance import dtw_ndim
from numpy.typing import NDArray

__all__ = ["FEATURE_GROUPS", "WarpResult", "dtw_align", "standardised_features", "warp_series"]

Array = NDArray[np.float64]

FEATURE_GROUPS = (("x", "y", "z"), ("qw", "qx", "qy", "qz"), ("fx", "fy", "fz"), ("tx", "ty", "tz"))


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
    """

    reference: int
    distances: Array
    paths: list[NDArray[np.int64]]
    j_of_i: list[Array]


def standardised_features(
    series: Sequence[dict[str, Array]], features: Sequence[str]
) -> list[Array]:
    """Per-demo mean removed, per-group pooled RMS divided out.

    Parameters
    ----------
    series : list of dict of column name to array (n_l,)
    features : column names

    Returns
    -------
    list of array, shape (n_l, len(features)), C-contiguous float64
    """
    centred = [np.column_stack([s[f] - np.mean(s[f]) for f in features]) for s in series]
    pooled = np.vstack(centred)
    scale = np.ones(len(features))
    for group in FEATURE_GROUPS:
        cols = [i for i, f in enumerate(features) if f in group]
        if cols:
            rms = float(np.sqrt(np.mean(pooled[:, cols] ** 2)))
            scale[cols] = rms if rms > 0 else 1.0
    return [np.ascontiguousarray(c / scale) for c in centred]


def dtw_align(feats: Sequence[Array]) -> WarpResult:
    """Medoid reference and the warping path of every demo against it.

    Parameters
    ----------
    feats : list of array, shape (n_l, d)
        Standardised features (at least one demo).
    """
    n = len(feats)
    if n == 1:
        D = np.zeros((1, 1))
    else:
        D = np.asarray(dtw_ndim.distance_matrix(list(feats), use_c=True), dtype=np.float64)
        D = np.where(np.isfinite(D), D, 0.0)
        D = np.maximum(D, D.T)
    ref = int(np.argmin(D.sum(axis=1)))
    paths: list[NDArray[np.int64]] = []
    j_of_i: list[Array] = []
    M = len(feats[ref])
    for k in range(n):
        if k == ref:
            path = np.column_stack([np.arange(M), np.arange(M)]).astype(np.int64)
        else:
            path = np.asarray(dtw_ndim.warping_path(feats[ref], feats[k], use_c=True), np.int64)
        paths.append(path)
        sums = np.bincount(path[:, 0], weights=path[:, 1].astype(np.float64), minlength=M)
        counts = np.bincount(path[:, 0], minlength=M)
        j_of_i.append(sums / counts)
    return WarpResult(ref, D, paths, j_of_i)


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
