"""Two measures of a trajectory against a demo: time-indexed and DTW-aligned.

* **time-indexed**: ``|a_k − b_k|``, sample for sample on one clock. It counts
  a difference of timing (running ahead of or behind the demo along the same
  path) as an error: a copy of a ramp delayed by ``s`` seconds at speed ``v``
  is ``v s`` off on the ramp.
* **DTW-aligned**: the demo is warped onto the trajectory's axis as the align
  stage warps every demo onto the medoid's (the warping path of
  ``dtaidistance.dtw_ndim``, :func:`cutpipe.align.dtw.correspondence`, linear
  interpolation at the fractional index), then ``|a_i − b(j(i))|``. This is
  how the DMP's PE_avg is measured (the GMR reference against the DTW-aligned
  demos, :func:`cutpipe.learn.quality.latent_quality`): the timing is taken
  out, the path error stays. The delayed ramp is ~0 off.

The align stage compares the low-passed tool point with its offsets removed;
here the positions are compared as they are (an offset is an error).
"""

from __future__ import annotations

import numpy as np
from dtaidistance import dtw_ndim
from numpy.typing import NDArray

from cutpipe.align.dtw import correspondence

__all__ = ["SMOOTH_SAMPLES", "dtw_aligned_error", "summary", "time_indexed_error"]

Array = NDArray[np.float64]

#: The align stage's smoothing of the correspondence (``dtw_align``'s default).
SMOOTH_SAMPLES = 9


def time_indexed_error(a: Array, b: Array) -> Array:
    """``|a_k − b_k|`` (n,), m, of two trajectories ``(n, 3)`` on one clock."""
    if a.shape != b.shape:
        raise ValueError(f"trajectories of shapes {a.shape} and {b.shape} are not on one clock")
    out: Array = np.linalg.norm(a - b, axis=1)
    return out


def dtw_aligned_error(a: Array, b: Array, smooth_samples: int = SMOOTH_SAMPLES) -> Array:
    """``|a_i − b(j(i))|`` (len(a),), m: ``b (n, 3)`` DTW-warped onto ``a (M, 3)``'s axis.

    ``smooth_samples`` is the width of :func:`cutpipe.align.dtw.correspondence`'s
    moving average (``1`` keeps the staircase of the path).
    """
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    path = np.asarray(dtw_ndim.warping_path(a, b, use_c=True), dtype=np.int64)
    j = correspondence(path, len(a), len(b), smooth_samples)
    idx = np.arange(len(b), dtype=np.float64)
    warped = np.column_stack([np.interp(j, idx, b[:, c]) for c in range(b.shape[1])])
    out: Array = np.linalg.norm(a - warped, axis=1)
    return out


def summary(distances: list[Array]) -> tuple[float, float]:
    """Mean and RMS, m, of the distances of every demo pooled."""
    d = np.concatenate(distances)
    return float(np.mean(d)), float(np.sqrt(np.mean(d**2)))
