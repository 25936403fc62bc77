"""The blade: its edge β(u) and spine γ(q) as polynomials fitted to points (Mu, Xue & Jia §V).

Knife frame K, in the flange frame E: origin at the first point of
``[simulate] knife_edge_m`` (a), x' along the chord to the second (b), y' in
the blade's plane pointing from the edge to the spine (the part of the
flange origin's direction from the chord's middle orthogonal to x'), the
blade's normal x' × y'. The edge and the spine are curves in the blade's
plane, given as points (s, h) in K (s along x', h along y', m) and fitted as
parametric polynomials of degree d in the chord-length parameter τ ∈ [0, 1]:
``s(τ) = Σ c_k τ^k``, ``h(τ) = Σ e_k τ^k`` (least squares,
:func:`numpy.polynomial.polynomial.polyfit`). A straight edge from a to b is
``[[0, 0], [|b − a|, 0]]`` with d = 1 (the default); the paper fits the
height over s (``β(u) = (u, β_y(u))``), the special case of points whose s
increases.

Refused (one line naming the key): fewer points than d + 1, a fitted curve
that crosses itself, and an edge that turns back along x' (the kerf is a
height field over the cut's direction, so each s has one edge point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import NDArray

__all__ = ["Blade", "curve_problem", "fit_curve", "knife_frame"]

Array = NDArray[np.float64]

#: Samples along the fitted edge.
N_SAMPLES = 201


def _chord_param(pts: Array) -> Array:
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return d / d[-1] if d[-1] > 0 else np.linspace(0.0, 1.0, len(pts))


def fit_curve(points: Array, degree: int) -> Array:
    """Coefficients (degree + 1, 2) of ``(s(τ), h(τ))`` fitted to points (n, 2), lowest first."""
    pts = np.asarray(points, dtype=np.float64)
    tau = _chord_param(pts)
    out: Array = np.column_stack([P.polyfit(tau, pts[:, i], degree) for i in range(2)])
    return out


def _segments_cross(p: Array) -> bool:
    """Whether any two non-adjacent segments of the polyline ``p`` (n, 2) intersect."""
    a, b = p[:-1], p[1:]
    d = b - a
    n = len(a)
    for i in range(n - 2):
        j = np.arange(i + 2, n)
        if i == 0 and np.allclose(p[0], p[-1]):
            j = j[j != n - 1]
        r, s = d[i], d[j]
        den = r[0] * s[:, 1] - r[1] * s[:, 0]
        q = a[j] - a[i]
        ok = np.abs(den) > 1e-18
        t = np.where(ok, (q[:, 0] * s[:, 1] - q[:, 1] * s[:, 0]) / np.where(ok, den, 1.0), -1.0)
        u = np.where(ok, (q[:, 0] * r[1] - q[:, 1] * r[0]) / np.where(ok, den, 1.0), -1.0)
        if np.any(ok & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)):
            return True
    return False


def curve_problem(points: Array, degree: int, monotone: bool) -> str:
    """Why the points cannot make the curve (see the module docstring), or ""."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        return f"expected a list of [s, h] points, got shape {pts.shape}"
    if degree < 1:
        return f"degree {degree} < 1"
    if len(pts) < degree + 1:
        return f"{len(pts)} points are fewer than a degree-{degree} polynomial needs ({degree + 1})"
    if np.linalg.norm(pts[-1] - pts[0]) < 1e-3:
        return "the first and last points are less than 1 mm apart"
    c = fit_curve(pts, degree)
    curve = np.asarray(P.polyval(np.linspace(0.0, 1.0, N_SAMPLES), c).T, dtype=np.float64)
    if _segments_cross(curve):
        return f"the fitted degree-{degree} curve crosses itself"
    if monotone and np.any(np.diff(curve[:, 0]) <= 0.0):
        return f"the fitted degree-{degree} edge turns back along the blade (s must increase)"
    return ""


def knife_frame(chord: Array) -> tuple[Array, Array]:
    """Origin (3,) and axes (3, 3; rows x', y', normal) of K in E from the chord's end points.

    y' is the axis of E (±x, ±y, ±z) nearest to the direction from the chord's
    middle to the flange origin, made orthogonal to x': the blade hangs below
    the flange in its plane, whatever the edge's offset beside it.
    """
    a, b = np.asarray(chord[0], dtype=np.float64), np.asarray(chord[1], dtype=np.float64)
    x = (b - a) / np.linalg.norm(b - a)
    up = -0.5 * (a + b)
    up = up - (up @ x) * x
    axes6 = np.vstack([np.eye(3), -np.eye(3)])
    score = np.where(np.abs(axes6 @ x) < 0.9, axes6 @ up, -np.inf)  # never the chord's axis
    up = axes6[int(np.argmax(score))]
    up = up - (up @ x) * x
    y = up / np.linalg.norm(up)
    axes: Array = np.vstack([x, y, np.cross(x, y)])
    return a, axes


@dataclass(frozen=True, eq=False)
class Blade:
    """The fitted edge and spine, sampled in E.

    Attributes
    ----------
    points : array, shape (N, 3), m in E
        The edge at :data:`N_SAMPLES` values of τ, s increasing.
    s : array, shape (N,), m along x'
    spine_points : array, shape (N, 3), m in E
    up : array, shape (3,)
        y' in E (edge → spine).
    normal : array, shape (3,)
        The blade's normal in E.
    height_m : float
        Smallest edge-to-spine distance along y', m.
    """

    points: Array
    s: Array
    spine_points: Array
    up: Array
    normal: Array
    height_m: float

    @classmethod
    def fit(
        cls,
        chord: Array,
        edge: Array | None = None,
        edge_degree: int = 1,
        spine: Array | None = None,
        spine_degree: int = 1,
        height: float = 0.03,
    ) -> Blade:
        """The blade placed by ``chord`` (2, 3) in E; profiles (n, 2) in K (None: straight)."""
        origin, axes = knife_frame(chord)
        length = float(np.linalg.norm(np.subtract(chord[1], chord[0])))
        e_pts = np.array([[0.0, 0.0], [length, 0.0]]) if edge is None else np.asarray(edge)
        s_pts = np.array([[0.0, height], [length, height]]) if spine is None else np.asarray(spine)
        tau = np.linspace(0.0, 1.0, N_SAMPLES)
        e = np.asarray(P.polyval(tau, fit_curve(e_pts, edge_degree)).T, dtype=np.float64)
        g = np.asarray(P.polyval(tau, fit_curve(s_pts, spine_degree)).T, dtype=np.float64)

        def to_e(c: Array) -> Array:
            out: Array = origin + c[:, :1] * axes[0] + c[:, 1:] * axes[1]
            return out

        gap = np.interp(e[:, 0], g[:, 0], g[:, 1], left=np.nan, right=np.nan) - e[:, 1]
        h = float(np.nanmin(gap)) if np.isfinite(gap).any() else 0.0
        s_ = np.asarray(e[:, 0], dtype=np.float64).copy()
        return cls(to_e(e), s_, to_e(g), axes[1].copy(), axes[2].copy(), h)

    def tangents(self) -> Array:
        """Unit tangents (N, 3) in E along increasing s."""
        d = np.gradient(self.points, axis=0)
        out: Array = d / np.linalg.norm(d, axis=1, keepdims=True)
        return out
