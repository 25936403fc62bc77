"""The knife's edge against the block and the board: fracture and friction along the edge.

Geometry. The edge is the fitted curve of :class:`cutpipe.sim.edge.Blade`
(a straight segment by default), in the flange frame E; the block is
:class:`cutpipe.sim.tissue.TissueBox` (a cross-section contour extruded
across the cut). The blade is thin, so what it has cut is a kerf in its
plane: the crack front ``z_cut(u)`` on bins of ``kerf_bin_m`` along ``û``
(material at u is separated from ``z_top(u)`` down to ``z_cut``; uncut,
``z_cut = z_top``). Each step, the edge is interpolated at the bins' centres:
height ``z_e``, unit tangent t̂ (along s), the edge's normal n̂ in the blade's
plane pointing away from the spine, the element's length ``Δs = Δu / |t̂·û|``
and its displacement d over the step (the same blade point at the previous
pose). The part of the edge in the tissue: bins with material, ``|w| ≤
width/2`` and ``z_e < z_cut``.

Fracture along the edge: the slice/push law (A) and the crack's advance per
element (B) of :mod:`cutpipe.sim.slicing`, with the tissue's elastic layer.

Along the chord, a pre-slip spring in series with a slider. Both are
:mod:`cutpipe.sim.contact_tissue`'s (a base class of :class:`ContactModel`).

The board (:class:`cutpipe.sim.plate.PlateContact`) acts on the edge's lowest
sample. The layer under the edge ends on the board: an edge at or below
``z_bot`` presses it from ``z_bot`` (the crack front stops at ``z_bot + δ_y``).
A bin is cut through when its ligament ``z_cut − z_bot`` is at most ``δ_y +
tol`` (the edge came within tol of the bottom and pinches the last, compressed
layer against the board; its separation is not in the energy balance, its
elastic energy is); the block is separated when every bin with material is.
Every force acts at its point; the wrench is summed at the flange origin in E
(the force the environment exerts on the tool). Each step also lists the
springs engaged (for the admittance's stability and its implicit update) and
accumulates the dissipated energies.
Not modelled: the blade's faces rubbing the kerf walls, the spine's contact,
visco-elastic relaxation. A step skips the kerf bins the edge cannot touch
(:mod:`cutpipe.sim.contact_span`; the same bits as the full step).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, add, cross, sub, vec3
from cutpipe.sim.contact_step import ContactStep, Energy
from cutpipe.sim.contact_tissue import TissueContact
from cutpipe.sim.edge import Blade
from cutpipe.sim.plate import PlateContact
from cutpipe.sim.slicing import atkins_forces, crack_advance
from cutpipe.sim.tissue import TissueBox, section

#: The ufuncs' reductions as ``.max`` and ``.min`` compute them, without their per-call
#: overhead (the same bits; the step runs at every torque step).
_max, _min = np.maximum.reduce, np.minimum.reduce
#: A step's zeros (read only: shared by the steps where nothing touches the knife).
_Z3, _Z6, _NO_SPRINGS = np.zeros(3), np.zeros(6), np.zeros((0, 8))
for _z in (_Z3, _Z6, _NO_SPRINGS):
    _z.flags.writeable = False
_O3: Vec3 = (0.0, 0.0, 0.0)
#: The step of a knife that touches nothing (frozen, so one for all).
_FREE = ContactStep(_Z6, _Z3, 0.0, 0.0, 0.0, 0.0, _NO_SPRINGS, -1, _Z3, _Z3, _Z3, 0.0, _Z3)


def _monotone(u: Array) -> bool:
    """Whether the samples' u (N,) steps by more than 1 nm, all forward or all back."""
    du = u[1:] - u[:-1]
    return float(_min(du)) > 1e-9 or float(_max(du)) < -1e-9


__all__ = [
    "ContactModel",
    "ContactStep",
    "Energy",
    "TissueBox",
    "atkins_forces",
    "clip_segment",
    "crack_advance",
]

Array = NDArray[np.float64]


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


#: The pre-slip spring along the edge over the normal layer's stiffness G ℓ / δ_y.
PRESLIP_RATIO = 3.0


class ContactModel(TissueContact):
    """Knife edge against the block and the board; holds the kerf, the pre-slip and the pose.

    Parameters
    ----------
    edge_flange : array, shape (2, 3), m in E
        The edge's chord (places the blade, :mod:`cutpipe.sim.edge`).
    box : TissueBox
    toughness, mu : float
        G (N/m) and the knife-tissue friction coefficient.
    plate_k, plate_c, plate_mu : float
        Board stiffness (N/m), damping (N·s/m) and friction coefficient.
    bin_m : float
        Kerf bin along u, m.
    yield_m : float
        δ_y: the tissue's indentation (and pre-slip travel) at fracture, m.
    plate_kt : float
        Stiffness of the board friction's pre-slip spring, N/m.
    blade : Blade, optional
        The fitted edge; default the straight chord.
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
        blade: Blade | None = None,
    ) -> None:
        self.edge_flange = np.asarray(edge_flange, dtype=np.float64)
        self.blade = blade if blade is not None else Blade.fit(self.edge_flange)
        self._tan = self.blade.tangents()
        self._steps: Array = np.diff(self.blade.points, axis=0)
        # the samples (3, N) in E, and the columns interpolated at the bins (points and
        # tangents in E), as sampled and reversed (u decreasing along the samples)
        self._pts_T: Array = np.ascontiguousarray(self.blade.points.T)
        self._pts: list[list[float]] = self.blade.points.tolist()
        cols = np.hstack([self.blade.points, self._tan])
        self._cols = (cols, np.ascontiguousarray(cols[::-1]))
        chord = self.blade.points[-1] - self.blade.points[0]
        self._chord: Array = chord / np.linalg.norm(chord)
        # a straight edge (the default blade): its samples on the chord, in order; then the
        # samples' u, w, z are affine along it and so is their interpolation at the bins
        along = (self.blade.points - self.blade.points[0]).dot(self._chord)
        off = self.blade.points - self.blade.points[0] - along[:, None] * self._chord
        steps = np.diff(along)
        self._straight = bool(np.abs(off).max() <= 1e-12 and (steps > 0.0).all())
        # the shortest step over the chord: the samples' steps along u are this share of the
        # chord's (all of one sign on a straight edge)
        self._min_step = float(steps.min() / along[-1]) if self._straight else 0.0
        self._u_hat: Array = box.world_dir(np.array([1.0, 0.0, 0.0]))
        self._centre = (float(box.centre_xy[0]), float(box.centre_xy[1]))
        self._u = (float(box.u_axis[0]), float(box.u_axis[1]))
        self.box = box
        self.G, self.mu, self.dy = toughness, mu, yield_m
        self.kb = toughness / yield_m  # N/m per metre of edge
        self.plate = PlateContact(box.z_plate, plate_k, plate_c, plate_mu, plate_kt)
        u0, u1 = box.u_range
        self.n_bins = max(1, int(round((u1 - u0) / bin_m)))
        self.du = (u1 - u0) / self.n_bins
        self.u_centres: Array = np.asarray(
            u0 + (np.arange(self.n_bins) + 0.5) * self.du, dtype=np.float64
        )
        self.n_window = max(1, int(round(yield_m / self.du)))
        bot, top = section(box.shape(), self.u_centres)
        self.has: NDArray[np.bool_] = np.isfinite(top)
        self.z_bot: Array = box.z_plate + np.nan_to_num(bot, nan=0.0)
        self.z_top: Array = box.z_plate + np.nan_to_num(top, nan=0.0)
        self.z_cut: Array = self.z_top.copy()
        self._pose: tuple[list[list[float]], list[float]] | None = None  # the last step's pose
        self.slip = 0.0
        arc = float(np.linalg.norm(np.diff(self.blade.points, axis=0), axis=1).sum())
        self.k_slip = PRESLIP_RATIO * toughness * arc / yield_m  # N/m: the pre-slip spring
        self.energy = Energy()

    def edge_world(self, R: Array, p: Array) -> Array:
        """The edge's samples in W, shape (N, 3), for the flange pose (R, p)."""
        out: Array = self.blade.points @ R.T + p
        return out

    def board_point(self, R: Array, p: Array) -> Array:
        """The point of the edge that meets the board (its lowest sample), W, m."""
        e = self.edge_world(R, p)
        out: Array = e[int(np.argmin(e[:, 2]))]
        return out

    def step(self, R: Array, p: Array, dt: float) -> ContactStep:
        """Move the knife to flange pose (R, p) (rotation in W, m) and return the contact."""
        r0, r1, r2 = rl = R.tolist()
        p0, p1, p2 = pl = p.tolist()
        rl_p, pl_p = self._pose if self._pose is not None else (rl, pl)
        self._pose = (rl, pl)
        (cx, cy), (ux, uy) = self._centre, self._u
        # the samples' height (less p_z), u and w (box.local's, less the flange's): the rows
        # of R (W's z and the block's u, w in E) times the samples
        ru = [r0[k] * ux + r1[k] * uy for k in range(3)]
        rows = [r2, ru, [-r0[k] * uy + r1[k] * ux for k in range(3)]]
        zuw: Array | None = None
        n_pts = len(self._pts)
        if self._straight:  # the end samples give u's range and (off level) the lowest one
            (a0, a1, a2), (e0, e1, e2) = self._pts[0], self._pts[-1]
            bu_a, bu_b = ru[0] * a0 + ru[1] * a1 + ru[2] * a2, ru[0] * e0 + ru[1] * e1 + ru[2] * e2
            z_a, z_b = r2[0] * a0 + r2[1] * a1 + r2[2] * a2, r2[0] * e0 + r2[1] * e1 + r2[2] * e2
            if abs(z_a - z_b) > 1e-9:
                i, z_low = (0, z_a) if z_a < z_b else (n_pts - 1, z_b)
            else:  # about level: the lowest sample by the samples' heights
                zuw = np.array(rows).dot(self._pts_T)
                i = int(zuw[0].argmin())
                z_low = float(zuw[0][i])
        else:
            zuw = np.array(rows).dot(self._pts_T)
            i = int(zuw[0].argmin())
            z_low, bu_a, bu_b = float(zuw[0][i]), float(zuw[1][0]), float(zuw[1][-1])
            mono = _monotone(zuw[1])
        c_u = (p0 - cx) * ux + (p1 - cy) * uy
        u_a, u_b = bu_a + c_u, bu_b + c_u
        flip = u_b < u_a  # keep u increasing along the samples
        u_lo, u_hi = (u_b, u_a) if flip else (u_a, u_b)
        u0 = float(self.u_centres[0])
        j0 = max(0, math.ceil((u_lo - u0) / self.du))
        j1 = min(self.n_bins - 1, math.floor((u_hi - u0) / self.du))
        fc: tuple[Vec3, Vec3, Vec3, Vec3] | None = None
        fn = length = area = xi_mean = e_stored = 0.0
        springs: list[list[float]] = []
        if j1 >= j0:
            zc_max = float(_max(self.z_cut[j0 : j1 + 1]))
            if self._straight:  # the samples' steps along u are shares of the chord's
                mono = abs(u_b - u_a) * self._min_step > 1e-9
            if z_low + p2 < zc_max + 1e-12 or not mono:
                if zuw is None:
                    zuw = np.array(rows).dot(self._pts_T)
                lz = zuw[0] + p2
                lw = zuw[2] + ((p1 - cy) * ux - (p0 - cx) * uy)
                fc, fn, length, area, xi_mean, e_stored = self._tissue(
                    R, p, np.array(rl_p), np.array(pl_p), zuw[1] + c_u, lw, lz, flip, zc_max,
                    j0, j1, springs, self._straight and mono,
                )  # fmt: skip
        if fc is None:
            self._release()
        b0, b1, b2 = self._pts[i]
        tip = (r0[0] * b0 + r0[1] * b1 + r0[2] * b2 + p0, r1[0] * b0 + r1[1] * b1 + r1[2] * b2 + p1,
               r2[0] * b0 + r2[1] * b1 + r2[2] * b2 + p2)  # fmt: skip
        q0, q1, q2 = rl_p
        tip_prev = (q0[0] * b0 + q0[1] * b1 + q0[2] * b2 + pl_p[0],
                    q1[0] * b0 + q1[1] * b1 + q1[2] * b2 + pl_p[1],
                    q2[0] * b0 + q2[1] * b1 + q2[2] * b2 + pl_p[2])  # fmt: skip
        plate_fn, f_plate, plate_springs = self.plate.step(tip, tip_prev, dt)
        board_row = -1
        if plate_fn > 0.0:
            board_row = len(springs)
            springs.extend(plate_springs)
        energy = self.energy
        if area:
            energy.fracture += self.G * area
        energy.board_friction = self.plate.e_friction
        energy.board_damping = self.plate.e_damping
        energy.stored = e_stored + self.plate.stored()
        if fc is None and plate_fn <= 0.0:  # nothing touches the knife
            if not (fn or length or area or xi_mean):
                return _FREE
            return ContactStep(
                _Z6, _Z3, plate_fn, fn, length, area, _NO_SPRINGS, -1, _Z3, _Z3, _Z3, xi_mean
            )
        ff, fr, F, m = fc if fc is not None else (_O3, _O3, _O3, _O3)
        fb = vec3(f_plate) if plate_fn > 0.0 else _O3
        F = add(F, fb)
        m = add(m, cross(sub(tip, (p0, p1, p2)), fb))
        # in E: Rᵀ F, Rᵀ m
        w = [r0[k] * F[0] + r1[k] * F[1] + r2[k] * F[2] for k in range(3)]
        w.extend(r0[k] * m[0] + r1[k] * m[1] + r2[k] * m[2] for k in range(3))
        sp = np.array(springs, dtype=np.float64).reshape(-1, 8)
        return ContactStep(
            np.array(w), np.array(F), plate_fn, fn, length, area, sp, board_row,
            np.array(ff), np.array(fr), np.array(fb), xi_mean, np.array(m),
        )  # fmt: skip
