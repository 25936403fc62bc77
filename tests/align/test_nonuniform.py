"""The wrench filter on non-uniform sampling: drops, jitter and any F/T rate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from cutpipe.align.wrench import lowpass_wrench


def _series(rate_hz: float, jitter: float, drop: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(3.0 * rate_hz)
    t = np.arange(n) / rate_hz + rng.uniform(-jitter, jitter, n) / rate_hz
    keep = rng.random(n) >= drop
    return np.round(np.sort(t[keep]) * 1e9).astype(np.int64)


@pytest.mark.parametrize(
    ("rate_hz", "jitter", "drop"), [(100.0, 0.2, 0.05), (1000.0, 0.2, 0.1), (250.0, 0.0, 0.3)]
)
def test_lowpass_follows_the_signal_on_jittered_and_dropped_stamps(
    rate_hz: float, jitter: float, drop: float
) -> None:
    t_ns = _series(rate_hz, jitter, drop)
    t = (t_ns - t_ns[0]) * 1e-9
    slow = np.sin(2 * np.pi * 1.0 * t)
    noise = np.random.default_rng(2).normal(0.0, 0.05, size=(t.size, 6))
    out = lowpass_wrench(t_ns, slow[:, None] + noise, 10.0, 4)
    core = (t > 0.3) & (t < t[-1] - 0.3)
    err = out[core] - slow[core, None]
    # White noise of 0.05 through a 10 Hz low-pass: ~0.05 sqrt(2 * 10 / rate) RMS left.
    assert np.sqrt(np.mean(err**2)) < 0.05 * np.sqrt(20.0 / rate_hz) * 1.5 + 0.003


def test_lowpass_on_uniform_stamps_is_sosfiltfilt() -> None:
    t_ns = np.arange(2000, dtype=np.int64) * 1_000_000
    rng = np.random.default_rng(1)
    w = rng.normal(size=(2000, 6))
    sos = butter(4, 80.0, fs=1000.0, output="sos")
    want = sosfiltfilt(sos, w, axis=0, padlen=min(3 * (2 * len(sos) + 1) * 2, 1999))
    np.testing.assert_allclose(lowpass_wrench(t_ns, w, 80.0, 4), want, atol=1e-9)
