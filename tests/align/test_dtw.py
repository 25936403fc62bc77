"""DTW: path properties (hypothesis) and recovered correspondences against the truth."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cutpipe.align import AlignParams, align_demo
from cutpipe.align.dtw import QUAT, dtw_align
from cutpipe.align.stage import POSE, WRENCH, _columns
from tests.align.conftest import SMALL, Demos
from tests.align.truth import calibration_from_truth, correspondence_error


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
    d = demos_of(3, 3, SMALL)
    demo_tables = [
        align_demo(a, calibration_from_truth(r), d.config, AlignParams())
        for r, a in zip(d.recordings, d.artifacts, strict=True)
    ]
    return d, demo_tables


def _errors(aligned, features) -> np.ndarray:  # type: ignore[no-untyped-def]
    """|recovered - true| correspondence (samples) of every demo against the reference."""
    d, datas = aligned
    series = [_columns(x.tables["demo"], ("t", *POSE, *WRENCH)) for x in datas]
    res = dtw_align(series, features)
    ref = res.reference
    t_ref = datas[ref].tables["demo"].column("t_ns").to_numpy()
    return np.concatenate([
        correspondence_error(t_ref, d.recordings[ref], x.tables["demo"].column("t_ns").to_numpy(),
                             d.recordings[k], res.j_of_i[k])
        for k, x in enumerate(datas) if k != ref
    ])  # fmt: skip


def test_dtw_recovers_the_true_correspondence(aligned) -> None:  # type: ignore[no-untyped-def]
    errs = _errors(aligned, AlignParams().dtw_features)
    assert np.median(errs) <= 2.0
    assert np.percentile(errs, 90) <= 6.0


@pytest.mark.parametrize(
    "orientation", [("qx", "qy", "qz"), ("qw", "qx", "qy", "qz"), ("qx",)], ids=["xyz", "wxyz", "x"]
)
def test_dtw_orientation_features_do_not_spoil_the_correspondence(aligned, orientation) -> None:  # type: ignore[no-untyped-def]
    # The demos' quaternions lie in different hemispheres (each table is only sign
    # continuous in itself) and qx alone barely varies: neither may drive the warp.
    position = _errors(aligned, ("x", "y", "z"))
    both = _errors(aligned, ("x", "y", "z", *orientation))
    assert np.median(both) <= np.median(position) + 1.0
    assert np.percentile(both, 90) <= 6.0


def test_dtw_ignores_the_sign_of_a_demo_quaternion(aligned) -> None:  # type: ignore[no-untyped-def]
    _, datas = aligned
    series = [_columns(x.tables["demo"], ("t", *POSE, *WRENCH)) for x in datas]
    flipped = [{k: (-v if k in QUAT else v) for k, v in s.items()} if i == 1 else s
               for i, s in enumerate(series)]  # fmt: skip
    features = ("x", "y", "z", "qw", "qx", "qy", "qz")
    a, b = dtw_align(series, features), dtw_align(flipped, features)
    assert a.reference == b.reference
    for pa_, pb in zip(a.paths, b.paths, strict=True):
        np.testing.assert_array_equal(pa_, pb)


def test_dtw_does_not_blow_up_a_constant_feature() -> None:
    rng = np.random.default_rng(0)
    u = np.linspace(0, 1, 120)
    warped = u + 0.15 * np.sin(2 * np.pi * u) / (2 * np.pi)
    series = []
    for phase in (u, warped):
        s = {c: np.sin(np.pi * (k + 1) * phase) * 0.05 for k, c in enumerate("xyz")}
        # A force that is zero up to sensor noise (no contact): not a signal.
        s |= {c: rng.normal(0.0, 0.02, size=len(u)) for c in ("fx", "fy", "fz")}
        series.append(s)
    plain = dtw_align(series, ("x", "y", "z"))
    noisy = dtw_align(series, ("x", "y", "z", "fx", "fy", "fz"))
    k = 1 - plain.reference
    assert np.median(np.abs(plain.j_of_i[k] - noisy.j_of_i[k])) <= 1.0
