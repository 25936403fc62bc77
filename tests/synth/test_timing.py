"""The generator's timing: sample times and the transport's reordering and duplicates."""

from __future__ import annotations

import numpy as np

from cutpipe.ingest.checks import order_stamps
from cutpipe.synth.timing import TimingParams, disorder, sample_times


def test_sample_times_jitter_drop_and_late_start() -> None:
    tm = TimingParams(jitter=0.2, drop_fraction=0.1)
    rng = np.random.default_rng(0)
    t = sample_times(0, 10.0, 100.0, 0.0, tm, rng, start_s=0.5)
    d = np.diff(t) * 1e-9
    assert np.all(d > 0) and d.min() >= 0.006 - 1e-9  # jitter bounded: 0.6 of a period at least
    assert abs(t.size - 0.9 * 950) < 60  # ~10 % of 950 samples dropped
    assert t[0] >= 0.5e9


def test_disorder_keeps_log_times_and_sorting_undoes_it() -> None:
    tm = TimingParams(reorder_fraction=0.1, duplicate_fraction=0.05)
    items = [(i * 1000, i) for i in range(2000)]
    out = list(disorder(iter(items), tm, np.random.default_rng(1)))
    log = np.array([o[0] for o in out])
    stamp = np.array([o[1] for o in out])
    payload = np.array([o[2] for o in out])
    assert np.all(np.diff(log) >= 0)
    assert np.all(stamp == payload * 1000)  # a stamp travels with its payload
    n_swapped = int(np.count_nonzero(np.diff(stamp) < 0))
    order = order_stamps(stamp, payload, "/t", "r.mcap")
    assert order.out_of_order == n_swapped > 50
    assert order.duplicates == len(out) - 2000 > 30
    np.testing.assert_array_equal(payload[order.index], np.arange(2000))
