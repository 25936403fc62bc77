"""Trimming of the idle head and tail of a demo by motion and force thresholds."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["active_span"]


def active_span(
    speed_m_s: NDArray[np.float64],
    force_n: NDArray[np.float64],
    rate_hz: float,
    speed_threshold: float,
    force_threshold: float,
    margin_s: float,
) -> tuple[int, int]:
    """The slice ``[start, stop)`` of a demo from its first to its last active sample.

    A sample is active when the flange speed exceeds ``speed_threshold`` (m/s)
    or the compensated force magnitude exceeds ``force_threshold`` (N);
    ``margin_s`` of idle time is kept on each side. A demo with no active
    sample is kept whole.

    Parameters
    ----------
    speed_m_s : array, shape (m,)
    force_n : array, shape (m,)
    rate_hz : float
    """
    active = (speed_m_s > speed_threshold) | (force_n > force_threshold)
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return 0, len(speed_m_s)
    margin = int(round(margin_s * rate_hz))
    return max(int(idx[0]) - margin, 0), min(int(idx[-1]) + 1 + margin, len(speed_m_s))
