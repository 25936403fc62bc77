"""Plausibility of sensor values: what a container without checksums may have garbled.

ROS 1 bags and sqlite3 ROS 2 bags carry no checksum, so a damaged byte gives a
value that decodes fine. A sample is *implausible* when it is

- ``subnormal``: a nonzero magnitude below the smallest normal float64
  (2.2e-308; no sensor measures that, a damaged exponent gives it);
- ``beyond_range``: a force or torque beyond the sensor's range (``[ingest]
  force_range_n``, ``torque_range_nm``), a position farther than
  ``position_range_m`` from the origin, or a quaternion whose norm is far from 1
  (more than ``quat_norm_tol``) before it is normalised;
- ``spike``: one sample that jumps away and straight back by more than
  ``spike_sigmas`` robust standard deviations of the sample-to-sample change
  (1.4826 times its median absolute deviation): a real contact rises and
  stays, a damaged value does not.

Implausible samples are dropped (their rows removed) and counted per reason
in the recording's report, never silently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Limits", "implausible"]

B = NDArray[np.bool_]
F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Limits:
    """The bounds of plausible values (defaults far beyond any cutting sensor's range)."""

    force_range_n: float = 2000.0
    torque_range_nm: float = 200.0
    position_range_m: float = 10.0
    quat_norm_tol: float = 0.1
    spike_sigmas: float = 30.0


def _spikes(x: F64, sigmas: float) -> B:
    """One-sample excursions of each column of ``x`` (n, k) that come straight back."""
    out = np.zeros(len(x), dtype=bool)
    if len(x) < 4:
        return out
    d = np.diff(x, axis=0)
    med = np.median(d, axis=0)
    sigma = 1.4826 * np.median(np.abs(d - med), axis=0)
    scale = np.maximum(np.median(np.abs(x), axis=0), 1.0)
    sigma = np.maximum(sigma, 1e-9 * scale)  # a constant column: any excursion is a spike
    limit = sigmas * sigma
    up, down = d[:-1], d[1:]
    big = (np.abs(up) > limit) & (np.abs(down) > limit) & (np.sign(up) != np.sign(down))
    back = np.abs(up + down) < 0.5 * np.minimum(np.abs(up), np.abs(down))
    out[1:-1] = np.any(big & back, axis=1)
    return out


def implausible(
    values: F64, ranges: F64, limits: Limits, quat_norm: F64 | None = None
) -> dict[str, B]:
    """The implausible rows of a stream, per reason.

    Parameters
    ----------
    values : array, shape (n, k), finite
    ranges : array, shape (k,), the largest plausible magnitude of each column
    limits : the spike threshold and quaternion tolerance
    quat_norm : array, shape (n,), the norms of the raw quaternions, optional

    Returns
    -------
    dict of reason -> boolean array, shape (n,)
        ``subnormal``, ``beyond_range``, ``spike`` (a row counts once, under
        the first reason that applies).
    """
    v = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
    a = np.abs(v)
    sub = np.any((a > 0) & (a < np.finfo(np.float64).tiny), axis=1)
    beyond = np.any(a > ranges, axis=1) & ~sub
    if quat_norm is not None:
        beyond |= (np.abs(quat_norm - 1.0) > limits.quat_norm_tol) & ~sub
    keep = ~(sub | beyond)
    spike = np.zeros(len(v), dtype=bool)
    idx = np.flatnonzero(keep)
    spike[idx] = _spikes(v[idx], limits.spike_sigmas)
    return {"subnormal": sub, "beyond_range": beyond, "spike": spike}
