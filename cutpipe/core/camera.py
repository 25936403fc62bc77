"""Small value types shared by ingest, detection and the synthetic generator."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["CAMERAS", "CameraModel", "ImageJob", "MarkerSpec", "marker_corners"]

#: The camera names of the data contract, in table order.
CAMERAS: tuple[str, ...] = ("cam1", "cam2")


@dataclass(frozen=True)
class MarkerSpec:
    """The ArUco marker on the knife (docs/contract.md: id 123, side 0.060 m)."""

    dictionary: str = "DICT_6X6_250"
    marker_id: int = 123
    size_m: float = 0.060


def marker_corners(size_m: float) -> NDArray[np.float64]:
    """The one corner model: the black square's corners in the marker frame T, metres.

    OpenCV's ArUco frame (docs/contract.md): origin at the centre of the
    square, x right, y up in the printed image, z out of the face. Rows in
    ``detectMarkers`` order: top-left, top-right, bottom-right, bottom-left.

    Parameters
    ----------
    size_m : float
        Side of the black square, m.

    Returns
    -------
    corners : array, shape (4, 3), m
    """
    h = 0.5 * size_m
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True, eq=False)
class CameraModel:
    """A pinhole camera with OpenCV distortion, as in ``sensor_msgs/CameraInfo``.

    Attributes
    ----------
    K : array, shape (3, 3), pixels
        Intrinsic matrix.
    D : array, shape (n,)
        Distortion coefficients in OpenCV order (plumb_bob: k1, k2, p1, p2, k3).
    width, height : int, pixels
    distortion_model : str
        ``plumb_bob`` or ``rational_polynomial``.
    """

    K: NDArray[np.float64]
    D: NDArray[np.float64]
    width: int
    height: int
    distortion_model: str = "plumb_bob"


@dataclass(frozen=True)
class ImageJob:
    """One camera image, still encoded, on its way to marker detection.

    ``fmt`` is ``jpeg`` or ``png`` for ``CompressedImage`` and ``mono8``,
    ``bgr8`` or ``rgb8`` for raw ``Image`` (then ``width``, ``height`` and
    ``step`` describe the buffer).
    """

    camera: str
    t_ns: int
    fmt: str
    data: bytes = field(repr=False)
    width: int = 0
    height: int = 0
    step: int = 0
