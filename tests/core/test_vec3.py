"""The 3-vector helpers give numpy's own bits."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cutpipe.core.vec3 import cross3, norm3

vec = arrays(np.float64, 3, elements=st.floats(-1e6, 1e6, allow_nan=False))


@given(vec, vec)
def test_norm3_and_cross3_equal_numpy(a: np.ndarray, b: np.ndarray) -> None:
    assert norm3(a) == float(np.linalg.norm(a))
    assert np.array_equal(cross3(a, b), np.cross(a, b))
