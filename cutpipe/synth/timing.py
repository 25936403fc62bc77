"""Timing as real recorders have it: clock offsets, jitter, drops, reordering, late starts.

A :class:`TimingParams` says how the streams of a synthetic session depart
from ideal uniform sampling on one clock. Samples are drawn at their true
(robot-clock) times ``t0 + phase + j / rate + jitter``, a share is dropped,
streams may start late; each camera then *stamps* its frames ``offset`` late
(``stamp = true time + camera_offset_s[k]``). When written, a share of the
messages swap header stamps and payloads with their successor (transport
reordering: log times stay increasing, header stamps do not) and a share is
written twice (exact duplicates). Randomness comes from the session's key.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["TimingParams", "disorder", "sample_times"]

P = TypeVar("P")


@dataclass(frozen=True)
class TimingParams:
    """How a session's streams are timed and delivered.

    Attributes
    ----------
    camera_offset_s : (float, float), s
        cam1, cam2 stamp minus the robot-clock time of the image.
    jitter : float
        Each sample time moves uniformly within ``± jitter`` periods (< 0.5).
    drop_fraction : float
        Share of the samples of every stream that are never recorded.
    reorder_fraction : float
        Share of the messages written with their successor's stamp and payload
        and vice versa (out of stamp order).
    duplicate_fraction : float
        Share of the messages written twice.
    wrench_late_s, cameras_late_s : float, s
        The F/T stream / both camera streams start this late (and the F/T stream
        stops ``wrench_late_s`` early).
    """

    camera_offset_s: tuple[float, float] = (0.0, 0.0)
    jitter: float = 0.0
    drop_fraction: float = 0.0
    reorder_fraction: float = 0.0
    duplicate_fraction: float = 0.0
    wrench_late_s: float = 0.0
    cameras_late_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["camera_offset_s"] = list(self.camera_offset_s)
        return d

    @property
    def disordered(self) -> bool:
        return self.reorder_fraction > 0 or self.duplicate_fraction > 0


def sample_times(
    t0_ns: int,
    duration_s: float,
    rate_hz: float,
    phase_s: float,
    timing: TimingParams,
    rng: np.random.Generator,
    start_s: float = 0.0,
    stop_s: float = 0.0,
) -> NDArray[np.int64]:
    """True sample times of one stream, ns, increasing.

    ``t0 + phase + j / rate`` plus the jitter, without the dropped samples,
    inside ``[t0 + start_s, t0 + duration_s − stop_s]``.
    """
    n = int(np.floor((duration_s - phase_s) * rate_hz)) + 1
    t = phase_s + np.arange(max(n, 0)) / rate_hz
    if timing.jitter > 0:
        t = t + rng.uniform(-timing.jitter, timing.jitter, t.size) / rate_hz
    keep = (t >= start_s) & (t <= duration_s - stop_s)
    if timing.drop_fraction > 0:
        keep &= rng.random(t.size) >= timing.drop_fraction
    out: NDArray[np.int64] = t0_ns + np.round(t[keep] * 1e9).astype(np.int64)
    return np.sort(out)


def disorder(
    items: Iterable[tuple[int, P]], timing: TimingParams, rng: np.random.Generator
) -> Iterator[tuple[int, int, P]]:
    """``(log time, header stamp, payload)`` with swapped neighbours and duplicates.

    Log times stay those of the ordered stream; a swapped pair carries each
    other's stamp and payload. Lazy: holds one item back at most.
    """
    held: tuple[int, P] | None = None
    for t, payload in items:
        if held is not None:
            # The held message goes out with this one's log time, and this one with the
            # held log time: stamps and payloads swapped, log times increasing.
            yield from _emit(held[0], t, payload, timing, rng)
            yield from _emit(t, held[0], held[1], timing, rng)
            held = None
        elif rng.random() < timing.reorder_fraction:
            held = (t, payload)
        else:
            yield from _emit(t, t, payload, timing, rng)
    if held is not None:
        yield from _emit(held[0], held[0], held[1], timing, rng)


def _emit(
    log_ns: int, stamp_ns: int, payload: P, timing: TimingParams, rng: np.random.Generator
) -> Iterator[tuple[int, int, P]]:
    yield log_ns, stamp_ns, payload
    if timing.duplicate_fraction > 0 and rng.random() < timing.duplicate_fraction:
        yield log_ns, stamp_ns, payload
