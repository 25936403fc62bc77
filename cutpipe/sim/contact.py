"""The tissue and the plate: a block of soft material on a rigid plate, cut by the knife's edge.

Geometry. The knife's edge is a segment ``a_E → b_E`` in the flange frame E.
The block is a box on the plate, axes ``û`` (horizontal, along the cut), ``ŵ``
(across it) and z; its footprint is centred at ``centre_world`` (x, y), its
bottom is the plate surface ``z_plate`` and its top ``z_plate + height``. The
blade is thin, so what it has cut is a kerf in its plane: a profile
``z_cut(u)`` on bins of ``kerf_bin_m`` along ``û`` (material at u is
separated from the top down to ``z_cut``; the block starts uncut,
``z_cut = z_top``).

Forces, per control step, from the edge's motion between two poses (after
Mu, Xue and Jia, fracture and friction along the edge in contact):

- fracture: the edge cuts new area ``ΔA = Σ_bins max(0, z_cut − max(z_edge,
  z_plate)) Δu`` (the part of the edge inside the block, in bins whose kerf is
  shallower than the edge); the work ``G ΔA`` (toughness G) is done by a force
  opposing the edge's displacement ``Δp`` (at the middle of the part in the
  block): ``F_c = −G ΔA / |Δp| Δp̂``, capped at ``G (ℓ + h)`` (ℓ: edge length
  in the block, h: block height). Pressing an edge of length ℓ straight down
  into fresh tissue gives ``G ℓ``; slicing along the edge at depth d gives
  ``G d``; moving in an existing kerf gives 0.
- friction along the edge: ``−μ |F_c| t̂ sgn(Δp · t̂)`` (t̂: the edge's unit
  direction; the tissue's load on the edge is the fracture force).
- the plate: the edge's tip (its lower end point) below ``z_plate`` by δ meets
  ``F_n = max(0, k δ + c δ̇)`` up, and ``plate_mu F_n`` against its horizontal
  velocity.

Every force acts at its point; the wrench is summed at the flange origin in E
(the frame and reference point of the skill's wrench: the force the
environment exerts on the tool). Not modelled: the blade's faces rubbing the
kerf walls, tissue elasticity before fracture, the spine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ContactModel", "ContactStep", "TissueBox", "clip_segment"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class TissueBox:
    """The block on the plate (m, W).

    Attributes
    ----------
    centre_xy : array, shape (2,), m in W
    u_axis : array, shape (2,), unit, horizontal direction of the cut in W
    size : (length along u, width along w, height), m
    z_plate : float, m in W
    """

    centre_xy: Array
    u_axis: Array
    size: tuple[float, float, float]
    z_plate: float

    @property
    def z_top(self) -> float:
        return self.z_plate + self.size[2]

    def local(self, p_world: Array) -> Array:
        """(u, w, z) of world points, shape (..., 3)."""
        d = p_world[..., :2] - self.centre_xy
        ux, uy = float(self.u_axis[0]), float(self.u_axis[1])
        out = np.empty(p_world.shape)
        out[..., 0] = d[..., 0] * ux + d[..., 1] * uy
        out[..., 1] = -d[..., 0] * uy + d[..., 1] * ux
        out[..., 2] = p_world[..., 2]
        return out


def _cross(a: Array, b: Array) -> Array:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def clip_segment(a: Array, b: Array, lo: Array, hi: Array) -> tuple[float, float] | None:
    """Parameters ``t0 < t1`` in [0, 1] of the part of ``a + t (b − a)`` inside a box, or None."""
    t0, t1 = 0.0, 1.0
    d = b - a
    for i in range(3):
        if abs(d[i]) < 1e-15:
            if a[i] < lo[i] or a[i] > hi[i]:
                return None
            continue
        ta, tb = (lo[i] - a[i]) / d[i], (hi[i] - a[i]) / d[i]
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 >= t1:
            return None
    return t0, t1


@dataclass(frozen=True)
class ContactStep:
    """One step's contact: wrench at E in E (6,), force in W (3,), plate N, edge in block m."""

    wrench_flange: Array
    force_world: Array
    plate_fn: float
    length_m: float
    new_area_m2: float
    # length_m: the edge's length within the block's footprint and below its top


class ContactModel:
    """Knife edge against the block and the plate; holds the kerf and the previous pose.

    Parameters
    ----------
    edge_flange : array, shape (2, 3), m in E
    box : TissueBox
    toughness, mu : float
        G (N/m) and the knife-tissue friction coefficient.
    plate_k, plate_c, plate_mu : float
        Plate stiffness (N/m), damping (N·s/m) and friction coefficient.
    bin_m : float
        Kerf bin along u, m.
    """

    def __init__(
        self,
        edge_flange: Array,
        box: TissueBox,
        toughness: float,
        mu: float,
        plate_k: float,
        plate_c: float,
        plate_mu: float,
        bin_m: float = 1e-4,
    ) -> None:
        self.edge_flange = np.asarray(edge_flange, dtype=np.float64)
        self.box = box
        self.G, self.mu = toughness, mu
        self.k, self.c, self.plate_mu = plate_k, plate_c, plate_mu
        self.du = bin_m
        self.n_bins = max(1, int(round(box.size[0] / bin_m)))
        self.z_cut: Array = np.full(self.n_bins, box.z_top)
        L, W, H = box.size
        # No floor: a part of the edge pushed below the plate still cuts down to it.
        self.lo = np.array([-L / 2, -W / 2, -np.inf])
        self.hi = np.array([L / 2, W / 2, box.z_plate + H])
        self.prev: Array | None = None

    def edge_world(self, R: Array, p: Array) -> Array:
        """The edge's end points in W, shape (2, 3), for the flange pose (R, p)."""
        out: Array = self.edge_flange @ R.T + p
        return out

    def _cut(self, e_loc: Array, t0: float, t1: float) -> float:
        """Lower the kerf under the part [t0, t1] of the edge; the new area, m²."""
        pa = e_loc[0] + t0 * (e_loc[1] - e_loc[0])
        pb = e_loc[0] + t1 * (e_loc[1] - e_loc[0])
        if pa[0] > pb[0]:
            pa, pb = pb, pa
        half = self.box.size[0] / 2
        j0 = max(0, int(np.ceil((pa[0] + half) / self.du - 0.5)))
        j1 = min(self.n_bins - 1, int(np.floor((pb[0] + half) / self.du - 0.5)))
        if j1 < j0:  # the part spans less than a bin: the bin under its middle
            j0 = j1 = min(self.n_bins - 1, max(0, int((0.5 * (pa[0] + pb[0]) + half) / self.du)))
            z_edge: Array = np.array([min(pa[2], pb[2])])
        else:
            uc = -half + (np.arange(j0, j1 + 1) + 0.5) * self.du
            span = pb[0] - pa[0]
            z_edge = pa[2] + (uc - pa[0]) * ((pb[2] - pa[2]) / span if span > 0 else 0.0)
        floor = np.maximum(z_edge, self.box.z_plate)
        old = self.z_cut[j0 : j1 + 1]
        area = float(np.sum(np.maximum(old - floor, 0.0))) * self.du
        self.z_cut[j0 : j1 + 1] = np.minimum(old, floor)
        return area

    def step(self, R: Array, p: Array, dt: float) -> ContactStep:
        """Move the knife to flange pose (R, p) (rotation in W, m) and return the contact."""
        e = self.edge_world(R, p)
        prev = e if self.prev is None else self.prev
        self.prev = e
        forces: list[tuple[Array, Array]] = []
        length, area = 0.0, 0.0
        e_loc = self.box.local(e)
        clip = clip_segment(e_loc[0], e_loc[1], self.lo, self.hi)
        if clip is not None:
            t0, t1 = clip
            tangent = e[1] - e[0]
            full = float(np.sqrt(tangent @ tangent))
            length = (t1 - t0) * full
            area = self._cut(e_loc, t0, t1)
            tm = 0.5 * (t0 + t1)
            x_mid = e[0] + tm * tangent
            dp = x_mid - (prev[0] + tm * (prev[1] - prev[0]))
            step = float(np.sqrt(dp @ dp))
            if area > 0.0 and step > 1e-12:
                mag = min(self.G * area / step, self.G * (length + self.box.size[2]))
                f = -mag * dp / step
                t_hat = tangent / full
                vt = float(dp @ t_hat)
                f = f - self.mu * mag * t_hat * (vt / np.sqrt(vt * vt + 1e-12))
                forces.append((f, x_mid))
        plate_fn = 0.0
        i = 0 if e[0, 2] <= e[1, 2] else 1
        depth = self.box.z_plate - e[i, 2]
        if depth > 0.0:
            rate = (prev[i, 2] - e[i, 2]) / dt
            plate_fn = max(0.0, self.k * depth + self.c * rate)
            if plate_fn > 0.0:
                vh = (e[i, :2] - prev[i, :2]) / dt
                fh = -self.plate_mu * plate_fn * vh / np.sqrt(float(vh @ vh) + 1e-6)
                forces.append((np.array([fh[0], fh[1], plate_fn]), e[i]))
        f_w = np.zeros(3)
        wrench = np.zeros(6)
        for f, x in forces:
            f_w += f
            f_e = R.T @ f
            r = R.T @ (x - p)
            wrench[:3] += f_e
            wrench[3:] += _cross(r, f_e)
        return ContactStep(wrench, f_w, plate_fn, length, area)

    def through_cut(self, tol: float) -> NDArray[np.bool_]:
        """Per kerf bin: cut down to within ``tol`` of the plate."""
        out: NDArray[np.bool_] = self.z_cut <= self.box.z_plate + tol
        return out
