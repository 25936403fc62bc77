"""A demo written by another tool (rosbags, mcap_ros2) aligns as the generator's own."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from cutpipe.align import AlignParams, align_demo
from cutpipe.ingest.run import run_ingest
from tests.align.conftest import SMALL, Demos
from tests.align.foreign import rewrite_demo
from tests.align.truth import calibration_from_truth

SEED = 3


@pytest.fixture(scope="module")
def original(demos_of: Callable[..., Demos]):  # type: ignore[no-untyped-def]
    d = demos_of(SEED, 3, SMALL)
    cal = calibration_from_truth(d.recordings[0])
    return d, cal, align_demo(d.artifacts[0], cal, d.config, AlignParams()).tables["demo"]


@pytest.mark.parametrize("fmt", ["bag1", "mcap-ros2"])
def test_a_demo_in_another_container_gives_the_same_demo_table(original, fmt, tmp_path) -> None:  # type: ignore[no-untyped-def]
    d, cal, expected = original
    rec = rewrite_demo(d.recordings[0], tmp_path, fmt)
    art, _ = run_ingest(d.store, rec, d.config)
    got = align_demo(art, cal, d.config, AlignParams()).tables["demo"]
    assert got.column_names == expected.column_names
    assert got.num_rows == expected.num_rows
    np.testing.assert_array_equal(got.column("t_ns"), expected.column("t_ns"))
    for c in expected.column_names:
        a, b = got.column(c).to_numpy(), expected.column(c).to_numpy()
        if a.dtype == bool:
            np.testing.assert_array_equal(a, b, err_msg=c)
        else:
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=c)
