"""The block on the board: a cross-section contour in the cutting plane, extruded across it.

The block's axes are ``û`` (horizontal, along the cut), ``ŵ`` (across it) and
z; its footprint is centred at ``centre_xy`` (W) and it rests on the board at
``z_plate``. Its cross-section in the (u, z) plane is a closed polygon
``[simulate] tissue_contour_m`` (points (u, z), u from the centre, z above the
board, the last point equal to the first); by default the box
``tissue_size_m`` (length × height). The block spans ``|w| ≤ width / 2``.

On the kerf's bins along u, the material lies between ``z_bot(u)`` and
``z_top(u)``: the lowest and highest crossings of the vertical line at the
bin's centre with the contour (a contour whose vertical lines cross it more
than twice is taken by its hull along z). Bins outside the contour hold none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["TissueBox", "box_contour", "contour_problem", "section"]

Array = NDArray[np.float64]


def box_contour(length: float, height: float) -> Array:
    """The closed contour of a box section, shape (5, 2)."""
    h = length / 2
    out: Array = np.array([[-h, 0.0], [h, 0.0], [h, height], [-h, height], [-h, 0.0]])
    return out


def contour_problem(points: Array) -> str:
    """Why the points are not a closed contour of positive area, or ""."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 4:
        return "expected at least 4 points [u, z] (3 corners and the first again)"
    if np.linalg.norm(p[0] - p[-1]) > 1e-9:
        return (
            f"the contour is not closed: it ends at {p[-1].tolist()}, not at its first point "
            f"{p[0].tolist()}; repeat the first point last"
        )
    area = 0.5 * float(np.sum(p[:-1, 0] * p[1:, 1] - p[1:, 0] * p[:-1, 1]))
    if abs(area) < 1e-8:
        return "the contour encloses no area"
    if float(p[:, 1].min()) < -1e-9:
        return f"the contour goes {-float(p[:, 1].min()):.4f} m below the board (z < 0)"
    return ""


def section(contour: Array, u: Array) -> tuple[Array, Array]:
    """``z_bot, z_top`` (above the board) at the u's; NaN where the line misses the contour."""
    p = np.asarray(contour, dtype=np.float64)
    a, b = p[:-1], p[1:]
    lo_u, hi_u = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    du = b[:, 0] - a[:, 0]
    inside = (u[:, None] >= lo_u) & (u[:, None] <= hi_u) & (np.abs(du) > 1e-15)
    f = np.where(inside, (u[:, None] - a[:, 0]) / np.where(np.abs(du) > 1e-15, du, 1.0), 0.0)
    z = a[:, 1] + f * (b[:, 1] - a[:, 1])
    top = np.where(inside, z, -np.inf).max(axis=1)
    bot = np.where(inside, z, np.inf).min(axis=1)
    miss = ~inside.any(axis=1) | (top - bot < 1e-9)
    return np.where(miss, np.nan, bot), np.where(miss, np.nan, top)


@dataclass(frozen=True, eq=False)
class TissueBox:
    """The block on the board (m, W).

    Attributes
    ----------
    centre_xy : array, shape (2,), m in W
    u_axis : array, shape (2,), unit, horizontal direction of the cut in W
    size : (length along u, width along w, height), m
    z_plate : float, m in W
    contour : array (n, 2) or None
        The cross-section (u, z above the board); None: the box ``size``.
    """

    centre_xy: Array
    u_axis: Array
    size: tuple[float, float, float]
    z_plate: float
    contour: Array | None = None

    @property
    def z_top(self) -> float:
        """The highest point of the block, m in W."""
        if self.contour is None:
            return self.z_plate + self.size[2]
        return self.z_plate + float(np.max(self.contour[:, 1]))

    @property
    def u_range(self) -> tuple[float, float]:
        """The block's extent along u, m."""
        if self.contour is None:
            return -self.size[0] / 2, self.size[0] / 2
        return float(self.contour[:, 0].min()), float(self.contour[:, 0].max())

    def moved(self, dz: float) -> TissueBox:
        """The same block on a board ``dz`` higher."""
        return TissueBox(self.centre_xy, self.u_axis, self.size, self.z_plate + dz, self.contour)

    def shape(self) -> Array:
        """The cross-section contour, (n, 2)."""
        return box_contour(self.size[0], self.size[2]) if self.contour is None else self.contour

    def local(self, p_world: Array) -> Array:
        """(u, w, z) of world points, shape (..., 3)."""
        d = p_world[..., :2] - self.centre_xy
        ux, uy = float(self.u_axis[0]), float(self.u_axis[1])
        out = np.empty(p_world.shape)
        out[..., 0] = d[..., 0] * ux + d[..., 1] * uy
        out[..., 1] = -d[..., 0] * uy + d[..., 1] * ux
        out[..., 2] = p_world[..., 2]
        return out

    def world_dir(self, d_local: Array) -> Array:
        """World directions of local (u, w, z) directions, shape (..., 3)."""
        ux, uy = float(self.u_axis[0]), float(self.u_axis[1])
        out = np.empty(d_local.shape)
        out[..., 0] = d_local[..., 0] * ux - d_local[..., 1] * uy
        out[..., 1] = d_local[..., 0] * uy + d_local[..., 1] * ux
        out[..., 2] = d_local[..., 2]
        return out
