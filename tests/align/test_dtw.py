"""DTW: path properties (hypothesis) and recovered correspondences against the truth."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cutpipe.align import AlignParams, align_demo
from cutpipe.align.dtw import dtw_align
from cutpipe.synth import DemoParams
from tests.align.conftest import Demos
from tests.align.truth import calibration_from_truth, correspondence_error

DTW_DEMOS = DemoParams(duration_s=4.0, pad_s=0.4, scale=0.5, camera_rate_hz=20.0,
                       wrench_rate_hz=250.0)  # fmt: skip


@settings(max_examples=30, deadline=None)
@given(
    n=st.lists(st.integers(3, 60), min_size=2, max_size=4),
    seed=st.integers(0, 2**31 - 1),
)
def test_dtw_path_is_monotone_and_end_to_end(n: list[int], seed: int) -> None:
    rng = np.random.default_rng(seed)
    series = [{c: rng.normal(size=k).cumsum() for c in ("x", "y", "z")} for k in n]
    res = dtw_align(series, ("x", "y", "z"))
    M = n[res.reference]
    for k, (path, j) in enumerate(zip(res.paths, res.j_of_i, strict=True)):
        assert tuple(path[0]) == (0, 0)
        assert tuple(path[-1]) == (M - 1, n[k] - 1)
        steps = np.diff(path, axis=0)
        assert np.all(steps >= 0) and np.all(steps.sum(axis=1) >= 1)
        assert np.all(np.diff(j) >= 0) and j[0] == 0 and j[-1] == n[k] - 1


@pytest.fixture(scope="module")
def aligned(demos_of: Callable[..., Demos]):  # type: ignore[no-untyped-def]
    d = demos_of(3, 3, DTW_DEMOS)
    demo_tables = [
        align_demo(a, calibration_from_truth(r), d.config, AlignParams())
        for r, a in zip(d.recordings, d.artifacts, strict=True)
    ]
    return d, demo_tables


def test_dtw_recovers_the_true_correspondence(aligned, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from cutpipe.align.stage import POSE, WRENCH, _columns

    d, datas = aligned
    series = [_columns(x.tables["demo"], ("t", *POSE, *WRENCH)) for x in datas]
    res = dtw_align(series, AlignParams().dtw_features)
    ref = res.reference
    t_ref = datas[ref].tables["demo"].column("t_ns").to_numpy()
    errs = np.concatenate([
        correspondence_error(t_ref, d.recordings[ref], x.tables["demo"].column("t_ns").to_numpy(),
                             d.recordings[k], res.j_of_i[k])
        for k, x in enumerate(datas) if k != ref
    ])  # fmt: skip
    assert np.median(errs) <= 2.0
    assert np.percentile(errs, 90) <= 6.0
