"""LeRobot's feature statistics: ``min max mean std count q01 q10 q50 q90 q99`` (pure).

The keys, shapes and conventions are LeRobot's (``compute_stats.py``): per
dimension for vectors, ``count`` the number of frames as a 1-element array,
``std`` the population standard deviation; for a video feature per RGB channel,
shape ``(3, 1, 1)``, pixel values divided by 255, over frames sampled evenly
through the episode and strided down to about 150 px as LeRobot does.

Two choices differ from LeRobot's recorder, both toward exactness: the
quantiles are exact (``numpy.quantile``, linear) where LeRobot estimates them
from a 5000-bin histogram, and the dataset's ``stats.json`` is computed over
all frames at once where LeRobot merges per-episode summaries (its quantiles
are then an envelope of the episodes'). Pixel values are integers 0–255, so a
256-bin histogram per channel holds the same information as the pixels and
gives exact image quantiles too.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "QUANTILES",
    "histogram_stats",
    "pixel_histogram",
    "quantile_from_counts",
    "sample_frame_indices",
    "vector_stats",
]

Stats = dict[str, NDArray[np.float64] | NDArray[np.int64]]
#: LeRobot's DEFAULT_QUANTILES with their keys.
QUANTILES: Mapping[str, float] = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}


def vector_stats(values: NDArray[np.floating] | NDArray[np.integer]) -> Stats:
    """Statistics of a feature over frames.

    Parameters
    ----------
    values : array, shape (n,) or (n, d)

    Returns
    -------
    dict : ``min max mean std`` and the quantiles of shape (d,) (``(1,)`` for a
    scalar feature), ``count`` = ``[n]``.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x.reshape(len(x), -1)
    out: Stats = {
        "min": x.min(axis=0),
        "max": x.max(axis=0),
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
        "count": np.array([len(x)], dtype=np.int64),
    }
    for key, q in QUANTILES.items():
        out[key] = np.quantile(x, q, axis=0)
    return out


def sample_frame_indices(n: int) -> NDArray[np.int64]:
    """LeRobot's ``sample_indices``: evenly spaced frames, 100 up to 10 000 (``n^0.75``)."""
    num = max(min(n, 100), min(int(n**0.75), 10_000))
    return np.round(np.linspace(0, n - 1, num)).astype(np.int64)


def pixel_histogram(frame_rgb: NDArray[np.uint8]) -> NDArray[np.int64]:
    """Counts of each value 0–255 per channel, shape (3, 256), of a frame strided down
    as LeRobot's ``auto_downsample_height_width`` does (to about 150 px, frames under
    300 px kept whole).

    Parameters
    ----------
    frame_rgb : array, shape (h, w, 3), uint8
    """
    h, w = frame_rgb.shape[:2]
    if max(h, w) >= 300:
        f = int(w / 150) if w > h else int(h / 150)
        frame_rgb = frame_rgb[::f, ::f]
    return np.stack(
        [np.bincount(frame_rgb[:, :, c].reshape(-1), minlength=256) for c in range(3)]
    ).astype(np.int64)


def quantile_from_counts(counts: NDArray[np.int64], q: float) -> float:
    """``numpy.quantile(values, q)`` (linear) of the integers 0..255 with these counts."""
    total = int(counts.sum())
    pos = q * (total - 1)
    lo, hi = int(np.floor(pos)), int(np.ceil(pos))
    cum = np.cumsum(counts)
    v_lo = int(np.searchsorted(cum, lo, side="right"))
    v_hi = int(np.searchsorted(cum, hi, side="right"))
    return float(v_lo + (pos - lo) * (v_hi - v_lo))


def histogram_stats(counts: NDArray[np.int64], frames: int) -> Stats:
    """Per-channel statistics, shape (3, 1, 1), of pixel counts (3, 256), in [0, 1].

    Parameters
    ----------
    counts : array, shape (3, 256), int64
    frames : int
        The number of sampled frames the counts come from (``count``).
    """
    v = np.arange(256, dtype=np.float64)
    n = counts.sum(axis=1).astype(np.float64)
    mean = (counts * v).sum(axis=1) / n
    var = (counts * (v - mean[:, None]) ** 2).sum(axis=1) / n
    nz = [np.flatnonzero(c) for c in counts]

    def shaped(a: list[float] | NDArray[np.float64]) -> NDArray[np.float64]:
        return (np.asarray(a, dtype=np.float64) / 255.0).reshape(3, 1, 1)

    out: Stats = {
        "min": shaped([float(z[0]) for z in nz]),
        "max": shaped([float(z[-1]) for z in nz]),
        "mean": shaped(mean),
        "std": shaped(np.sqrt(var)),
        "count": np.array([frames], dtype=np.int64),
    }
    for key, q in QUANTILES.items():
        out[key] = shaped([quantile_from_counts(c, q) for c in counts])
    return out
