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

Along the chord (unit t̂_c), a pre-slip spring of travel δ_y in series with a
slider of strength ``Y = μ F_n + Σ G Δs |ξ| / (1 + ξ²) + G d_front``
(friction, the tangential part of (A) over the cutting elements, and the
crack front ahead of the edge's leading end: per metre of advance a bin of
gap A between the front and that end takes the fracture down to δ_y above the
edge and the elastic energy of the δ_y layer it is left with, so ``d_front =
A − δ_y/2``, or ``A²/(2 δ_y)`` below δ_y, averaged over the bins within δ_y
ahead; with ``A − δ_y`` alone, the bins entering under the end were credited
the layer's energy that no work paid for); the force ``−Y s /
δ_y t̂_c``, ``s ∈ [−δ_y, δ_y]`` accumulating the edge's displacement along
t̂_c, and d_t = the slider's travel. The friction share of it (``μ F_n / Y``)
is the friction force, the rest fracture (the decomposition of the paper's
Fig. 7). Leaving the tissue, the pre-slip spring lets go: its energy counts
as friction.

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

from cutpipe.core.vec3 import Vec3, add, cross, norm, scale, sub, vec3
from cutpipe.sim.contact_span import count_below, narrow_span
from cutpipe.sim.contact_step import ContactStep, Energy
from cutpipe.sim.edge import Blade
from cutpipe.sim.plate import PlateContact
from cutpipe.sim.slicing import atkins_forces, crack_advance
from cutpipe.sim.tissue import TissueBox, section

#: The ufuncs' reductions and clips as ``np.sum``, ``.max`` and ``np.clip`` compute them,
#: without their per-call overhead (the same bits; the step runs at every torque step).
_sum, _max, _min = np.add.reduce, np.maximum.reduce, np.minimum.reduce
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


class ContactModel:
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

    def _release(self) -> None:
        """The edge leaves the tissue: the pre-slip spring lets go (its energy is dissipated)."""
        self.energy.friction += 0.5 * self.k_slip * self.slip**2
        self.slip = 0.0

    def edge_world(self, R: Array, p: Array) -> Array:
        """The edge's samples in W, shape (N, 3), for the flange pose (R, p)."""
        out: Array = self.blade.points @ R.T + p
        return out

    def board_point(self, R: Array, p: Array) -> Array:
        """The point of the edge that meets the board (its lowest sample), W, m."""
        e = self.edge_world(R, p)
        out: Array = e[int(np.argmin(e[:, 2]))]
        return out

    def _front(self, q: tuple[float, float, float], ahead: int) -> float:
        """The energy (over G) per metre of advance into the crack front ahead of the edge's
        leading end ``q`` (u, w, z), m: averaged over the bins within δ_y ahead, ``A − δ_y/2``
        for a gap A between the front and the end (``A²/(2 δ_y)`` below δ_y)."""
        if abs(q[1]) > self.box.size[1] / 2:
            return 0.0
        j = math.floor((q[0] - float(self.u_centres[0])) / self.du + 0.5) + ahead
        # the bins j, j + ahead, ... (n_window of them) inside the kerf
        lo, hi = (j, j + self.n_window) if ahead > 0 else (j - self.n_window + 1, j + 1)
        lo, hi = max(lo, 0), min(hi, self.n_bins)
        if hi <= lo:
            return 0.0
        gap = np.maximum(self.z_cut[lo:hi] - np.maximum(q[2], self.z_bot[lo:hi]), 0.0)
        # what a bin of that gap takes on entering under the edge: the fracture down to δ_y
        # above the edge and the elastic energy of the δ_y layer left, (A − δ_y) + δ_y/2;
        # below yield only the elastic energy A²/(2 δ_y) (per unit G and length along u)
        e = np.where(gap > self.dy, gap - 0.5 * self.dy, 0.5 * gap * gap / self.dy)
        return float(_sum(e)) / self.n_window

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

    def _tissue(
        self,
        R: Array,
        p: Array,
        Rp: Array,
        pp: Array,
        lu: Array,
        lw: Array,
        lz: Array,
        flip: bool,
        zc_max: float,
        j0: int,
        j1: int,
        springs: list[list[float]],
        affine: bool = False,
    ) -> tuple[tuple[Vec3, Vec3, Vec3, Vec3] | None, float, float, float, float, float]:
        """The edge in the kerf bins j0..j1: the samples' u, w and z (W, box.local's axes)
        ``lu``, ``lw``, ``lz``; the flange's pose (R, p), at the last step (Rp, pp).

        Returns the forces (fracture, friction, their sum, its moment about p, all W; None
        when the edge is out of the tissue), the normal load, the length in the tissue, the
        crack area, the mean slice ratio and the stored energy; appends the springs. With
        ``affine`` (a straight edge, u increasing along it) the edge's w and z at the bins
        are read off the line through its end samples."""
        if flip:
            lu, lw, lz = lu[::-1], lw[::-1], lz[::-1]
        if affine:
            ja, jb = j0, j1
            uc = self.u_centres[ja : jb + 1]
            u_a, w_a, z_a = float(lu[0]), float(lw[0]), float(lz[0])
            k = (uc - u_a) * (1.0 / (float(lu[-1]) - u_a))  # the share along the edge
            zw_w = w_a + k * (float(lw[-1]) - w_a)
            zw_z = z_a + k * (float(lz[-1]) - z_a)
        else:
            ja, jb = narrow_span(lu, lz, zc_max, j0, j1, float(self.u_centres[0]), self.du)
            uc = self.u_centres[ja : jb + 1]
            i1 = np.minimum(np.maximum(count_below(lu, uc), 1), len(lu) - 1)
            f = (uc - lu[i1 - 1]) / np.maximum(lu[i1] - lu[i1 - 1], 1e-15)
            zw_w = lw[i1 - 1] * (1.0 - f) + lw[i1] * f
            zw_z = lz[i1 - 1] * (1.0 - f) + lz[i1] * f
        on = (
            self.has[ja : jb + 1]
            & (np.abs(zw_w) <= self.box.size[1] / 2)
            & (zw_z < self.z_cut[ja : jb + 1])
        )
        jj = np.flatnonzero(on) + ja
        if not len(jj):
            return None, 0.0, 0.0, 0.0, 0.0, 0.0
        if affine:  # the samples either side of the bins in the tissue
            uc, z_e = uc[on], zw_z[on]
            i1 = np.minimum(np.maximum(np.searchsorted(lu, uc), 1), len(lu) - 1)
            f = ((uc - lu[i1 - 1]) / np.maximum(lu[i1] - lu[i1 - 1], 1e-15))[:, None]
        else:
            i1, f, z_e = i1[on], f[on][:, None], zw_z[on]
        cols = self._cols[flip]
        up = R.dot(self.blade.up)
        u_hat = self._u_hat
        if affine:  # one tangent, normal and element length along a straight edge
            g_p = cols[i1 - 1, 0:3] * (1.0 - f) + cols[i1, 0:3] * f  # the blade's points, E
            t = R.dot(self._chord)[None]
            n = -(up - t.dot(up)[:, None] * t)
            n = n / math.sqrt(float(n[0].dot(n[0])))
            ds = np.full(len(jj), self.du / max(abs(float(t[0].dot(u_hat))), 1e-6))
        else:
            g = cols[i1 - 1] * (1.0 - f) + cols[i1] * f  # the blade's points and tangents, E
            g_p = g[:, 0:3]
            t = g[:, 3:6].dot(R.T)
            t = t / np.sqrt(np.einsum("ij,ij->i", t, t))[:, None]
            n = -(up - t.dot(up)[:, None] * t)
            n = n / np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]
            ds = self.du / np.maximum(np.abs(t.dot(u_hat)), 1e-6)
        x_b = g_p.dot(R.T) + p
        d = g_p.dot((R - Rp).T) + (p - pp)  # the element's displacement over the step
        length = float(ds[z_e < self.z_top[jj]].sum())
        t_c = R.dot(self._chord)
        ds_sum = float(_sum(ds))
        x_mid = ds.dot(x_b) / ds_sum
        trial = self.slip + float(ds.dot(d.dot(t_c))) / ds_sum
        ahead = 1 if trial * float(t_c.dot(u_hat)) > 0.0 else -1
        k_end = -1 if ahead > 0 else 0
        y_front = self.G * self._front(
            (float(lu[k_end]), float(lw[k_end]), float(lz[k_end])), ahead
        )
        z_f = np.maximum(z_e, self.z_bot[jj])  # the layer ends on the board
        old = self.z_cut[jj]
        # the element's slide along itself
        d_rel = d.dot(t[0]) if affine else np.einsum("ij,ij->i", d, t)
        c = crack_advance(old - z_f, d_rel, self.dy)
        delta = np.minimum(np.maximum(old - c - z_f, 0.0), self.dy)
        y_slice = float(_sum(self.G * ds * np.abs(d_rel) * c / np.maximum(c**2 + d_rel**2, 1e-300)))
        f_b = self.kb * delta * ds
        fn = float(_sum(f_b))
        strength = self.mu * fn + y_slice + y_front
        cap = strength / self.k_slip
        slip = min(cap, max(-cap, trial))
        slid = trial - slip  # the slider's travel: the edge sliding through the tissue
        area = float(_sum(c)) * self.du
        self.z_cut[jj] = old - c
        cut = c > 0.0
        e_stored = 0.5 * float(f_b.dot(delta))
        ff: Vec3 = (0.0, 0.0, 0.0)
        m: Vec3 = (0.0, 0.0, 0.0)
        if fn > 0.0:
            fbn = f_b[:, None] * n
            ff = vec3(-_sum(fbn, axis=0))
            # Σ (x_i − p) × (−f_b,i n_i) from S = Σ (x_i − p) (f_b,i n_i)ᵀ
            S = (x_b - p).T.dot(fbn).tolist()
            m = (S[2][1] - S[1][2], S[0][2] - S[2][0], S[1][0] - S[0][1])
            el = (delta > 0.0) & ~cut
            k_el = self.kb * ds[el]
            k_sum = float(_sum(k_el))
            if k_sum > 0.0:
                nn = vec3(k_sum * n[0] if affine else k_el.dot(n[el]))
                xc = vec3(k_el.dot(x_b[el]) / k_sum)
                springs.append([k_sum, 0.0, *xc, *scale(nn, -1.0 / norm(nn))])
        if cut.any():
            xi = np.abs(d_rel[cut]) / c[cut]
            xi_mean = float(ds[cut].dot(xi) / _sum(ds[cut]))
        else:
            xi_mean = 0.0
        fric_part = self.mu * fn
        self.slip = slip
        fr: Vec3 = (0.0, 0.0, 0.0)
        if strength > 0.0:
            self.energy.friction += fric_part * abs(slid)
            tc = vec3(t_c)
            f_t = scale(tc, -self.k_slip * slip)
            share = fric_part / strength
            fr = scale(f_t, share)
            ff = add(ff, scale(f_t, 1.0 - share))
            xm = vec3(x_mid)
            m = add(m, cross(sub(xm, vec3(p)), f_t))
            e_stored += 0.5 * self.k_slip * slip**2
            if abs(trial) < cap:
                springs.append([self.k_slip, 0.0, *xm, *tc])
        elif fn <= 0.0:
            return None, fn, length, area, xi_mean, e_stored
        return (ff, fr, add(ff, fr), m), fn, length, area, xi_mean, e_stored

    def through_cut(self, tol: float) -> NDArray[np.bool_]:
        """Per kerf bin: cut through, the ligament at most ``δ_y + tol`` (True without material)."""
        out: NDArray[np.bool_] = ~self.has | (self.z_cut <= self.z_bot + self.dy + tol)
        return out

    def separated(self, tol: float) -> bool:
        """Whether the kerf runs through the whole cross-section."""
        return bool(self.through_cut(tol).all())

    def depth_fraction(self, tol: float) -> Array:
        """Per kerf bin: crack depth over that of a through cut, in [0, 1] (0 without material)."""
        full = np.maximum(self.z_top - self.z_bot - self.dy - tol, 1e-12)
        out: Array = np.where(self.has, np.clip((self.z_top - self.z_cut) / full, 0.0, 1.0), 0.0)
        return out
