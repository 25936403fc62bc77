"""3-vectors without numpy's per-call overhead.

The torque loop calls these thousands of times a second on 3-vectors, where
``np.linalg.norm``, ``np.cross`` and numpy's arithmetic spend most of their
time in argument handling.

* :func:`norm3` and :func:`cross3` take arrays and give the same bits as numpy's (the
  same products, sums and differences, in the same order); ``tests/core/test_vec3.py``
  checks it.
* The rest work on plain tuples of floats (:data:`Vec3`): the controller's and the
  tank's per-step arithmetic (:mod:`cutpipe.sim.vic_controller`). A dot product is
  ``a0 b0 + a1 b1 + a2 b2`` in that order, as numpy's for three terms; sums of
  products may round differently from a numpy expression of the same formula.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Vec3",
    "Vec3Like",
    "add",
    "cross",
    "cross3",
    "dot",
    "norm",
    "norm3",
    "scale",
    "sub",
    "vec3",
]

Array = NDArray[np.float64]
Vec3 = tuple[float, float, float]
#: What :func:`vec3` takes: an array (3,) or a sequence of 3 floats.
Vec3Like = Array | Sequence[float]


def norm3(a: Array) -> float:
    """``np.linalg.norm`` of a vector (it is ``sqrt(a.dot(a))``), without its overhead."""
    return math.sqrt(float(a.dot(a)))


def cross3(a: Array, b: Array) -> Array:
    """``np.cross`` of two 3-vectors (the same products and differences), without its overhead."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def vec3(a: Vec3Like) -> Vec3:
    """A 3-vector (array or sequence) as a tuple of floats."""
    if type(a) is tuple:
        return a
    if isinstance(a, np.ndarray):
        a0, a1, a2 = a.tolist()
        return (a0, a1, a2)
    return (float(a[0]), float(a[1]), float(a[2]))


def add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec3, s: float) -> Vec3:
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
