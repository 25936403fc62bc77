"""Norm and cross product of 3-vectors without numpy's per-call overhead.

The torque loop calls them thousands of times a second on (3,) arrays, where
``np.linalg.norm`` and ``np.cross`` spend most of their time in argument
handling. Both give the same bits as numpy's (the same products, sums and
differences, in the same order); ``tests/core/test_vec3.py`` checks it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["cross3", "norm3"]

Array = NDArray[np.float64]


def norm3(a: Array) -> float:
    """``np.linalg.norm`` of a vector (it is ``sqrt(a.dot(a))``), without its overhead."""
    return math.sqrt(float(a.dot(a)))


def cross3(a: Array, b: Array) -> Array:
    """``np.cross`` of two 3-vectors (the same products and differences), without its overhead."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
