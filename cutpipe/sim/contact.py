"""The tissue and the plate: a block of soft material on a rigid plate, cut by the knife's edge.

Geometry. The knife's edge is a segment ``a_E → b_E`` in the flange frame E.
The block is a box on the plate, axes ``û`` (horizontal, along the cut), ``ŵ``
(across it) and z; its footprint is centred at ``centre_world`` (x, y), its
bottom is the plate surface ``z_plate`` and its top ``z_plate + height``. The
blade is thin, so what it has cut is a kerf in its plane: the crack front
``z_cut(u)`` on bins of ``kerf_bin_m`` along ``û`` (material at u is
separated from the top down to ``z_cut``; the block starts uncut, ``z_cut =
z_top``).

Tissue: an elastic layer in series with fracture (Mu, Xue and Jia's press
phase: the material deforms before it fractures). Per bin under the edge, at
edge height ``z_e``, the tissue below the crack front is indented by
``δ = z_cut − z_e`` and pushes the edge up (world z) with ``(G / δ_y) min(δ,
δ_y) Δu``: a spring of ``G / δ_y`` per metre of edge (toughness G, N/m, and
the indentation at fracture δ_y, ``tissue_yield_m``) up to the fracture load
G per metre. Beyond δ_y the material yields: the crack front follows the
edge, ``z_cut ← z_e + δ_y``, the force stays at G Δu and the work done is the
fracture energy ``G ΔA``. Moving back, the layer unloads elastically (the
force falls to 0 as the edge rises to the crack front). The crack is through
(``z_cut = z_plate``, no tissue left to push) once the edge reaches the
plate. Pressing an edge of length ℓ into fresh tissue: the force rises as
``G ℓ δ / δ_y``, then stays at ``G ℓ``; the old rigid-plastic law is the
limit δ_y → 0, a discontinuous, infinitely stiff force law that a sampled
admittance cannot hold (it chatters between contact and none).

Along the edge (unit direction t̂), the same series structure: a tangential
pre-slip spring of travel δ_y in series with a slider whose strength is
friction and the crack front ahead of the edge's leading end,
``Y = μ F_n + G d_front`` (F_n the tissue's normal load on the edge; d_front
the depth of that end below the crack front ahead of it, less δ_y, averaged
over the bins within δ_y ahead, so that it ramps in over δ_y). The force ``−Y s / δ_y t̂`` with the
pre-slip ``s ∈ [−δ_y, δ_y]`` accumulating the edge's displacement along t̂:
slicing at depth d with the edge pressed in gives ``μ G ℓ + G d``.

The plate (:class:`cutpipe.sim.plate.PlateContact`): the edge's tip (its
lower end point) below ``z_plate`` by δ meets ``F_n = max(0, k δ + c δ̇)`` up,
and friction through a horizontal pre-slip spring in series with a slider of
strength ``plate_mu F_n``.

Cut through. The crack front follows the edge δ_y above it, so it reaches
the plate only where the edge does (or enters it): a bin is *cut through*
when its ligament ``z_cut − z_plate`` is at most ``δ_y + tol``, i.e. the edge
came within ``tol`` of the plate there and pinched the last, compressed layer
(at most δ_y thick) against it. The depth fraction of a bin is its crack depth
``z_top − z_cut`` over that of a through cut, ``height − δ_y − tol`` (1 when
through).

Every force acts at its point; the wrench is summed at the flange origin in E
(the frame and reference point of the skill's wrench: the force the
environment exerts on the tool). Each step also lists the springs and dampers
engaged (stiffness, damping, point, direction in W) so that the controller
can check its discrete stability against them. Not modelled: the blade's
faces rubbing the kerf walls (motion across the blade meets no tissue force),
the spine, visco-elastic relaxation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cutpipe.sim.plate import PlateContact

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


@dataclass(frozen=True, eq=False)
class ContactStep:
    """One step's contact.

    Attributes
    ----------
    wrench_flange : array, shape (6,)
        At the flange origin, in E (N, N·m).
    force_world : array, shape (3,), N in W
    plate_fn, tissue_fn : float
        The plate's normal force and the tissue's normal load on the edge, N.
    length_m : float
        The edge's length within the block's footprint and below its top, m.
    new_area_m2 : float
        Crack area advanced in the step, m².
    springs : array, shape (m, 8)
        The springs and dampers engaged in their elastic range: k (N/m),
        c (N·s/m), point (3, W), unit direction (3, W).
    board_row : int
        The row of ``springs`` that is the board's normal spring, −1 off the board.
    """

    wrench_flange: Array
    force_world: Array
    plate_fn: float
    tissue_fn: float
    length_m: float
    new_area_m2: float
    springs: Array
    board_row: int = -1


_Z = np.array([0.0, 0.0, 1.0])


class ContactModel:
    """Knife edge against the block and the plate; holds the kerf, the pre-slip and the pose.

    Parameters
    ----------
    edge_flange : array, shape (2, 3), m in E
    box : TissueBox
    toughness, mu : float
        G (N/m) and the knife-tissue friction coefficient.
    plate_k, plate_c, plate_mu : float
        Plate stiffness (N/m), damping (N·s/m) and friction coefficient.
    plate_kt : float
        Stiffness of the plate friction's pre-slip spring, N/m.
    bin_m : float
        Kerf bin along u, m.
    yield_m : float
        δ_y: the tissue's indentation (and pre-slip travel) at fracture, m.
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
        yield_m: float = 0.004,
        plate_kt: float = 200.0,
    ) -> None:
        self.edge_flange = np.asarray(edge_flange, dtype=np.float64)
        self.box = box
        self.G, self.mu, self.dy = toughness, mu, yield_m
        self.kb = toughness / yield_m  # N/m per metre of edge
        self.plate = PlateContact(box.z_plate, plate_k, plate_c, plate_mu, plate_kt)
        self.du = bin_m
        self.n_bins = max(1, int(round(box.size[0] / bin_m)))
        self.n_window = max(1, int(round(yield_m / bin_m)))
        self.z_cut: Array = np.full(self.n_bins, box.z_top)
        L, W, H = box.size
        # No floor: a part of the edge pushed below the plate still cuts down to it.
        self.lo = np.array([-L / 2, -W / 2, -np.inf])
        self.hi = np.array([L / 2, W / 2, box.z_plate + H])
        self.prev: Array | None = None
        self.slip = 0.0

    def board_point(self, R: Array, p: Array) -> Array:
        """The point of the edge that meets the board (its lower end), W, m."""
        e = self.edge_world(R, p)
        out: Array = e[0] if e[0, 2] <= e[1, 2] else e[1]
        return out

    def edge_world(self, R: Array, p: Array) -> Array:
        """The edge's end points in W, shape (2, 3), for the flange pose (R, p)."""
        out: Array = self.edge_flange @ R.T + p
        return out

    def _bins(self, e_loc: Array, t0: float, t1: float) -> tuple[int, int, Array, Array, Array]:
        """Bins j0..j1 under the part [t0, t1] of the edge: edge height, length along u, t."""
        ta, tb = t0, t1
        pa = e_loc[0] + t0 * (e_loc[1] - e_loc[0])
        pb = e_loc[0] + t1 * (e_loc[1] - e_loc[0])
        if pa[0] > pb[0]:
            pa, pb, ta, tb = pb, pa, tb, ta
        half = self.box.size[0] / 2
        j0 = max(0, int(np.ceil((pa[0] + half) / self.du - 0.5)))
        j1 = min(self.n_bins - 1, int(np.floor((pb[0] + half) / self.du - 0.5)))
        span = pb[0] - pa[0]
        if j1 < j0:  # the part spans less than a bin: the bin under its middle
            j0 = j1 = min(self.n_bins - 1, max(0, int((0.5 * (pa[0] + pb[0]) + half) / self.du)))
            low = pa[2] <= pb[2]
            z = np.array([pa[2] if low else pb[2]])
            return j0, j1, z, np.array([span]), np.array([ta if low else tb])
        uc = -half + (np.arange(j0, j1 + 1) + 0.5) * self.du
        f = (uc - pa[0]) / span
        z = pa[2] + f * (pb[2] - pa[2])
        return j0, j1, z, np.full(len(uc), self.du), ta + f * (tb - ta)

    def _front(self, e_loc: Array, end: int) -> float:
        """Depth of the crack front ahead of the edge's end ``end`` (less δ_y), m.

        Averaged over the bins within δ_y ahead of the end (0 outside the
        block): the front's resistance ramps in over δ_y as the end nears the
        uncut material, instead of jumping at a bin's border.
        """
        q = e_loc[end]
        if abs(q[1]) > self.box.size[1] / 2:
            return 0.0
        ahead = 1 if q[0] >= e_loc[1 - end][0] else -1
        j = int(np.floor((q[0] + self.box.size[0] / 2) / self.du)) + ahead
        idx = j + ahead * np.arange(self.n_window)
        idx = idx[(idx >= 0) & (idx < self.n_bins)]
        floor = max(float(q[2]), self.box.z_plate) + self.dy
        return float(np.maximum(self.z_cut[idx] - floor, 0.0).sum()) / self.n_window

    def step(self, R: Array, p: Array, dt: float) -> ContactStep:
        """Move the knife to flange pose (R, p) (rotation in W, m) and return the contact."""
        e = self.edge_world(R, p)
        prev = e if self.prev is None else self.prev
        self.prev = e
        forces: list[tuple[Array, Array]] = []
        springs: list[list[float]] = []
        length, area, fn = 0.0, 0.0, 0.0
        e_loc = self.box.local(e)
        clip = clip_segment(e_loc[0], e_loc[1], self.lo, self.hi)
        if clip is None:
            self.slip = 0.0
        else:
            t0, t1 = clip
            tangent = e[1] - e[0]
            full = float(np.sqrt(tangent @ tangent))
            t_hat = tangent / full
            length = (t1 - t0) * full
            j0, j1, z_e, w, tb = self._bins(e_loc, t0, t1)
            zp = self.box.z_plate
            old = self.z_cut[j0 : j1 + 1]
            new = np.minimum(old, np.where(z_e <= zp, zp, z_e + self.dy))
            area = float(np.sum(old - new)) * self.du
            self.z_cut[j0 : j1 + 1] = new
            delta = np.where(new > zp, np.clip(new - z_e, 0.0, self.dy), 0.0)
            f_b = self.kb * delta * w
            fn = float(f_b.sum())
            if fn > 0.0:
                x_n = e[0] + (float(f_b @ tb) / fn) * tangent
                forces.append((fn * _Z, x_n))
                k_el = self.kb * float(w[(delta > 0.0) & (delta < self.dy * (1.0 - 1e-9))].sum())
                if k_el > 0.0:
                    springs.append([k_el, 0.0, *x_n, *_Z])
            tm = 0.5 * (t0 + t1)
            x_mid = e[0] + tm * tangent
            ds = float((x_mid - (prev[0] + tm * (prev[1] - prev[0]))) @ t_hat)
            trial = self.slip + ds
            strength = self.mu * fn + self.G * self._front(e_loc, 1 if trial > 0.0 else 0)
            if strength <= 0.0:
                self.slip = 0.0
            else:
                self.slip = min(self.dy, max(-self.dy, trial))
                forces.append((-strength * self.slip / self.dy * t_hat, x_mid))
                if abs(trial) < self.dy:
                    springs.append([strength / self.dy, 0.0, *x_mid, *t_hat])
        i = 0 if e[0, 2] <= e[1, 2] else 1
        plate_fn, f_plate, plate_springs = self.plate.step(e[i], prev[i], dt)
        board_row = -1
        if plate_fn > 0.0:
            forces.append((f_plate, e[i]))
            board_row = len(springs)
            springs.extend(plate_springs)
        f_w = np.zeros(3)
        wrench = np.zeros(6)
        for f, x in forces:
            f_w += f
            f_e = R.T @ f
            r = R.T @ (x - p)
            wrench[:3] += f_e
            wrench[3:] += _cross(r, f_e)
        sp = np.array(springs, dtype=np.float64).reshape(-1, 8)
        return ContactStep(wrench, f_w, plate_fn, fn, length, area, sp, board_row)

    def through_cut(self, tol: float) -> NDArray[np.bool_]:
        """Per kerf bin: cut through, the ligament under the crack front at most ``δ_y + tol``."""
        out: NDArray[np.bool_] = self.z_cut <= self.box.z_plate + self.dy + tol
        return out

    def depth_fraction(self, tol: float) -> Array:
        """Per kerf bin: crack depth over that of a through cut, in [0, 1]."""
        full = max(self.box.size[2] - self.dy - tol, 1e-12)
        out: Array = np.clip((self.box.z_top - self.z_cut) / full, 0.0, 1.0)
        return out
