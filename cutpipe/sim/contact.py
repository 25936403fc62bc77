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

Slice/push ratio (Atkins, Xu & Jeronimidis 2004, the paper's ref. [8]). Per
element, ``ξ = d_t / d_n`` (``d_t = d·t̂``, ``d_n = d·n̂ > 0`` advancing into the
material). Atkins' law: the fracture force on an element is opposite to its
motion (the material resists in the direction the edge moves through it) and
its power is the fracture energy of the new surface, ``G Δs d_n`` per step. A
force ``−f d/|d|`` with ``f |d| = G Δs d_n`` gives, with ``|d| = d_n √(1+ξ²)``,

    f_n = G Δs / (1 + ξ²),    f_t = G Δs ξ / (1 + ξ²)                      (A)

(normal against n̂, tangential against t̂): the normal force needed falls as
the ratio grows, to half at ξ = 1. Friction ``μ f_n`` opposes the tangential
motion, so steady slicing of an edge of length ℓ needs ``F_n = G ℓ/(1+ξ²)``
and ``F_t = G ℓ (ξ + μ)/(1+ξ²)``, and its power is ``F_n d_n + F_t d_t = G ℓ
d_n + μ F_n d_t``: fracture plus friction (the energy balance).

Elastic layer in series (Mu, Xue & Jia's press phase; the sampled admittance
cannot hold a discontinuous force). The tissue below the crack front pushes
the element along −n̂ with ``(G/δ_y) δ Δs``, δ = z_cut − z_f the layer's
compression (z_f = max(z_e, z_bot): the layer ends on the board), δ ≤ δ_y =
``tissue_yield_m``. In a step the element moves into the material by d_n
(trial compression ``A = δ + d_n``) and slides through it by d_t (the slider's
travel below); the crack advances by c ≥ 0 with the slice/push ratio of its
own advance, ξ = d_t / c, and what is left compressed is at the yield of (A),
``δ' = A − c = δ_y / (1 + ξ²)``, i.e.

    h(c) = A − c − δ_y c² / (c² + d_t²) = 0                                  (B)

(h falls from A at c = 0: one root in (0, A), found by bisection,
:func:`crack_advance`; with d_t = 0 it is ``c = max(0, A − δ_y)``, a plain
yield at G per metre). The element's normal load is then ``G Δs/(1+ξ²)`` and
its tangential one ``G Δs ξ/(1+ξ²)``, and their work over the step, ``G Δs
(c/(1+ξ²) + ξ d_t/(1+ξ²)) = G Δs c``, is exactly the fracture energy of the
new surface ``G ΔA``: the energy balance holds step by step (up to the
trapezoidal rule of the knife's work). Sliding an edge pressed into the kerf
floor cuts deeper; moving back unloads elastically. The normal advance is
measured along the vertical (exact for a horizontal element; a sloped one
takes its layer and ξ along the vertical, a few % off in energy).

Along the chord (unit t̂_c), a pre-slip spring of travel δ_y in series with a
slider of strength ``Y = μ F_n + Σ G Δs |ξ| / (1 + ξ²) + G d_front``
(friction, the tangential part of (A) over the cutting elements, and the
crack front ahead of the edge's leading end, d_front its depth below that
end less δ_y, averaged over the bins within δ_y ahead); the force ``−Y s /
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
visco-elastic relaxation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cutpipe.sim.edge import Blade
from cutpipe.sim.plate import PlateContact
from cutpipe.sim.tissue import TissueBox, section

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


def crack_advance(trial: Array, slide: Array, dy: float, iters: int = 1) -> Array:
    """The crack's advance c ≥ 0 per element in a step (m), law (B) of the module docstring.

    Parameters
    ----------
    trial : array
        The indentation if the crack stood still, ``δ + d_n``, m.
    slide : array
        The edge's slide through the tissue along the element, m.
    dy : float
        δ_y, m.
    """
    A = np.maximum(np.asarray(trial, dtype=np.float64), 0.0)
    t2 = np.asarray(slide, dtype=np.float64) ** 2
    out: Array = np.maximum(A - dy, 0.0)  # no slide: a plain yield at δ_y
    sl = np.flatnonzero((t2 > 1e-24) & (A > 0.0))
    if not len(sl):
        return out
    a, d2 = A[sl], t2[sl]
    # h(c) = 0 is the cubic c³ + b c² + e c + f = 0 (b = δ_y − A, e = d², f = −A d²); h
    # falls strictly for c ≥ 0, so it has one root in (0, A): Cardano or, with three
    # real roots, the trigonometric form, then Newton steps to polish it
    b, e, f = dy - a, d2, -a * d2
    p = e - b * b / 3.0
    q = 2.0 * b**3 / 27.0 - b * e / 3.0 + f
    disc = (q / 2.0) ** 2 + (p / 3.0) ** 3
    sq = np.sqrt(np.maximum(disc, 0.0))
    one = np.cbrt(-q / 2.0 + sq) + np.cbrt(-q / 2.0 - sq)
    r = 2.0 * np.sqrt(np.maximum(-p / 3.0, 0.0))
    arg = np.clip(3.0 * q / np.minimum(p * r, -1e-300), -1.0, 1.0)
    phi = np.arccos(arg) / 3.0
    roots = np.stack([one, *(r * np.cos(phi - 2.0 * np.pi * k / 3.0) for k in range(3))]) - b / 3.0
    roots = np.where(np.isfinite(roots), roots, np.inf)
    ok = (roots >= -1e-15) & (roots <= a * (1.0 + 1e-12) + 1e-15)
    ok[0] &= disc >= 0.0
    ok[1:] &= disc < 0.0
    c = np.clip(np.where(ok, roots, np.inf).min(axis=0), 0.0, a)
    c = np.where(np.isfinite(c), c, np.maximum(a - dy, 0.0))
    for _ in range(iters):
        qq = c * c + d2
        h = a - c - dy * c * c / qq
        c = np.clip(c + h / (1.0 + 2.0 * dy * c * d2 / (qq * qq)), 0.0, a)
    out[sl] = c
    return out


def atkins_forces(G: float, length: float, mu: float, xi: Array) -> tuple[Array, Array]:
    """Steady slicing's normal and tangential force on a straight edge, (A) + friction, N.

    Friction needs a slide: at ξ = 0 (pushing straight in) the tangential force is 0.
    """
    x = np.asarray(xi, dtype=np.float64)
    fn: Array = G * length / (1.0 + x**2)
    return fn, fn * (np.abs(x) + mu * (x != 0.0))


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


_Z3 = np.zeros(3)

#: The pre-slip spring along the edge over the normal layer's stiffness G ℓ / δ_y.
PRESLIP_RATIO = 3.0


@dataclass(frozen=True, eq=False)
class ContactStep:
    """One step's contact.

    Attributes
    ----------
    wrench_flange : array, shape (6,)
        At the flange origin, in E (N, N·m): the simulated sensor.
    force_world : array, shape (3,), N in W
    plate_fn, tissue_fn : float
        The board's normal force and the tissue's normal load on the edge, N.
    length_m : float
        The edge's length in the tissue, m.
    new_area_m2 : float
        Crack area advanced in the step, m².
    springs : array, shape (m, 8)
        The springs engaged in their elastic range: k (N/m), c (N·s/m),
        point (3, W), unit direction (3, W).
    board_row : int
        The row of ``springs`` that is the board's normal spring, −1 off the board.
    f_fracture, f_friction, f_board : arrays, shape (3,), N in W
        The decomposition of ``force_world`` (the paper's Fig. 7).
    slice_ratio : float
        The Δs-weighted mean |ξ| over the advancing elements (0 if none).
    """

    wrench_flange: Array
    force_world: Array
    plate_fn: float
    tissue_fn: float
    length_m: float
    new_area_m2: float
    springs: Array
    board_row: int = -1
    f_fracture: Array = field(default_factory=lambda: _Z3)
    f_friction: Array = field(default_factory=lambda: _Z3)
    f_board: Array = field(default_factory=lambda: _Z3)
    slice_ratio: float = 0.0


@dataclass
class Energy:
    """Energies (J) over a run: dissipated, and stored in the elastic parts at the last step."""

    fracture: float = 0.0
    friction: float = 0.0
    board_friction: float = 0.0
    board_damping: float = 0.0
    stored: float = 0.0


def _wrench(R: Array, p: Array, f: Array, x: Array) -> Array:
    """Wrench at the flange origin in E of forces f (n, 3) at points x (n, 3), W."""
    r = x - p
    m = np.array(
        [
            float(r[:, 1] @ f[:, 2] - r[:, 2] @ f[:, 1]),
            float(r[:, 2] @ f[:, 0] - r[:, 0] @ f[:, 2]),
            float(r[:, 0] @ f[:, 1] - r[:, 1] @ f[:, 0]),
        ]
    )
    out: Array = np.concatenate([R.T @ f.sum(axis=0), R.T @ m])
    return out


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
        self.prev: Array | None = None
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

    def _front(self, loc: Array, ahead: int) -> float:
        """Depth of the crack front ahead of the edge's leading end (less δ_y), m."""
        q = loc[-1] if ahead > 0 else loc[0]
        if abs(q[1]) > self.box.size[1] / 2:
            return 0.0
        j = int(np.floor((q[0] - self.u_centres[0]) / self.du + 0.5)) + ahead
        idx = j + ahead * np.arange(self.n_window)
        idx = idx[(idx >= 0) & (idx < self.n_bins)]
        floor = np.maximum(float(q[2]), self.z_bot[idx]) + self.dy
        return float(np.maximum(self.z_cut[idx] - floor, 0.0).sum()) / self.n_window

    def step(self, R: Array, p: Array, dt: float) -> ContactStep:
        """Move the knife to flange pose (R, p) (rotation in W, m) and return the contact."""
        pts = self.edge_world(R, p)
        prev = pts if self.prev is None else self.prev
        self.prev = pts
        loc = self.box.local(pts)
        disp_all = pts - prev
        tan_all = self._tan @ R.T
        up = R @ self.blade.up
        pts_u = pts
        if loc[-1, 0] < loc[0, 0]:  # keep u increasing along the samples
            loc, disp_all, tan_all, pts_u = loc[::-1], disp_all[::-1], tan_all[::-1], pts[::-1]
        j0 = max(0, int(np.ceil((loc[0, 0] - self.u_centres[0]) / self.du)))
        j1 = min(self.n_bins - 1, int(np.floor((loc[-1, 0] - self.u_centres[0]) / self.du)))
        f_frac, f_fric, springs = [], [], []
        pts_f: list[Array] = []
        length = area = fn = xi_mean = 0.0
        e_stored = 0.0
        jj = np.zeros(0, dtype=np.int64)
        if j1 >= j0:
            lu = loc[:, 0]
            uc = self.u_centres[j0 : j1 + 1]
            i1 = np.clip(np.searchsorted(lu, uc), 1, len(lu) - 1)
            f = ((uc - lu[i1 - 1]) / np.maximum(lu[i1] - lu[i1 - 1], 1e-15))[:, None]
            zw = loc[i1 - 1, 1:] * (1.0 - f) + loc[i1, 1:] * f
            jj = np.arange(j0, j1 + 1)
            on = (
                self.has[jj]
                & (np.abs(zw[:, 0]) <= self.box.size[1] / 2)
                & (zw[:, 1] < self.z_cut[jj])
            )
            jj, i1, f, z_e = jj[on], i1[on], f[on], zw[on, 1]
        if j1 < j0 or not len(jj):
            self._release()
        else:
            cols = np.hstack([disp_all, tan_all, pts_u])
            g = cols[i1 - 1] * (1.0 - f) + cols[i1] * f
            d, t, x_b = g[:, 0:3], g[:, 3:6], g[:, 6:9]
            t = t / np.sqrt(np.einsum("ij,ij->i", t, t))[:, None]
            n = -(up - (t @ up)[:, None] * t)
            n = n / np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]
            u_hat = self.box.world_dir(np.array([1.0, 0.0, 0.0]))
            ds = self.du / np.maximum(np.abs(t @ u_hat), 1e-6)
            length = float(ds[z_e < self.z_top[jj]].sum())
            t_c = R @ (self.blade.points[-1] - self.blade.points[0])
            t_c /= np.linalg.norm(t_c)
            x_mid = (ds[:, None] * x_b).sum(axis=0) / ds.sum()
            trial = self.slip + float((ds * (d @ t_c)).sum() / ds.sum())
            ahead = 1 if trial * float(t_c @ u_hat) > 0.0 else -1
            y_front = self.G * self._front(loc, ahead)
            z_f = np.maximum(z_e, self.z_bot[jj])  # the layer ends on the board
            old = self.z_cut[jj]
            d_rel = np.einsum("ij,ij->i", d, t)  # the element's slide along itself
            c = crack_advance(old - z_f, d_rel, self.dy)
            delta = np.clip(old - c - z_f, 0.0, self.dy)
            y_slice = float(
                np.sum(self.G * ds * np.abs(d_rel) * c / np.maximum(c**2 + d_rel**2, 1e-300))
            )
            strength = self.mu * float(np.sum(self.kb * delta * ds)) + y_slice + y_front
            cap = strength / self.k_slip
            slip = min(cap, max(-cap, trial))
            slid = trial - slip  # the slider's travel: the edge sliding through the tissue
            new = old - c
            area = float(np.sum(c)) * self.du
            self.z_cut[jj] = new
            cut = c > 0.0
            xi = np.where(cut, np.abs(d_rel) / np.where(cut, c, 1.0), 0.0)
            f_b = self.kb * delta * ds
            fn = float(f_b.sum())
            e_stored += 0.5 * float(np.sum(self.kb * ds * delta**2))
            if fn > 0.0:
                f_frac.append(-f_b[:, None] * n)
                pts_f.append(x_b)
                el = (delta > 0.0) & ~cut
                k_el = self.kb * ds[el]
                if k_el.sum() > 0.0:
                    nn = (k_el[:, None] * n[el]).sum(axis=0)
                    xc = (k_el[:, None] * x_b[el]).sum(axis=0) / k_el.sum()
                    springs.append([float(k_el.sum()), 0.0, *xc, *(-nn / np.linalg.norm(nn))])
            if cut.any():
                xi_mean = float(np.sum(ds * xi * cut) / np.sum(ds * cut))
            fric_part = self.mu * fn
            self.slip = slip
            if strength > 0.0:
                self.energy.friction += fric_part * abs(slid)
                f_t = -self.k_slip * slip * t_c
                share = fric_part / strength
                f_fric.append((share * f_t)[None])
                f_frac.append(((1.0 - share) * f_t)[None])
                pts_f.extend([x_mid[None], x_mid[None]])
                e_stored += 0.5 * self.k_slip * slip**2
                if abs(trial) < cap:
                    springs.append([self.k_slip, 0.0, *x_mid, *t_c])
        i = int(np.argmin(pts[:, 2]))
        plate_fn, f_plate, plate_springs = self.plate.step(pts[i], prev[i], dt)
        board_row = -1
        f_board = np.zeros(3)
        if plate_fn > 0.0:
            board_row = len(springs)
            springs.extend(plate_springs)
            f_board = f_plate
        self.energy.fracture += self.G * area
        self.energy.board_friction = self.plate.e_friction
        self.energy.board_damping = self.plate.e_damping
        self.energy.stored = e_stored + self.plate.stored()
        ff = np.concatenate(f_frac) if f_frac else np.zeros((0, 3))
        fr = np.concatenate(f_fric) if f_fric else np.zeros((0, 3))
        forces = np.concatenate([ff, fr, f_board[None]])
        xs = np.concatenate([*pts_f, pts[i][None]]) if pts_f else pts[i][None]
        wrench = _wrench(R, p, forces, xs)
        sp = np.array(springs, dtype=np.float64).reshape(-1, 8)
        return ContactStep(
            wrench,
            forces.sum(axis=0),
            plate_fn,
            fn,
            length,
            area,
            sp,
            board_row,
            ff.sum(axis=0),
            fr.sum(axis=0),
            f_board,
            xi_mean,
        )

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
