"""The 3-vector helpers give numpy's own bits."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cutpipe.core.vec3 import add, cross, cross3, dot, norm, norm3, scale, sub, vec3

vec = arrays(np.float64, 3, elements=st.floats(-1e6, 1e6, allow_nan=False))


@given(vec, vec)
def test_norm3_and_cross3_equal_numpy(a: np.ndarray, b: np.ndarray) -> None:
    assert norm3(a) == float(np.linalg.norm(a))
    assert np.array_equal(cross3(a, b), np.cross(a, b))


@given(vec, vec, st.floats(-1e3, 1e3, allow_nan=False))
def test_the_tuple_helpers_equal_numpy_to_rounding(a: np.ndarray, b: np.ndarray, s: float) -> None:
    ta, tb = vec3(a), vec3(b)
    assert vec3(ta) is ta and vec3(list(a)) == ta
    assert np.array_equal(add(ta, tb), a + b) and np.array_equal(sub(ta, tb), a - b)
    assert np.array_equal(scale(ta, s), a * s)
    big = float(np.linalg.norm(a) * np.linalg.norm(b))  # the scale of a product's rounding
    assert abs(dot(ta, tb) - float(a @ b)) <= 1e-15 * big + 1e-300
    np.testing.assert_allclose(cross(ta, tb), np.cross(a, b), rtol=0, atol=1e-15 * big + 1e-300)
    assert norm(ta) == float(np.linalg.norm(a)) or abs(
        norm(ta) - np.linalg.norm(a)
    ) <= 1e-15 * norm(ta)
