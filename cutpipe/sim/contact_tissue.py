"""The knife's edge in the tissue: fracture along the edge, the pre-slip slider, the kerf.

The tissue's part of :meth:`cutpipe.sim.contact.ContactModel.step` (its
geometry and the board are in :mod:`cutpipe.sim.contact`), as a base class
of the contact model: its methods read and advance the model's kerf
``z_cut`` and pre-slip ``slip``.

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
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cutpipe.core.vec3 import Vec3, add, cross, norm, scale, sub, vec3
from cutpipe.sim.contact_span import count_below, narrow_span
from cutpipe.sim.contact_step import Energy
from cutpipe.sim.edge import Blade
from cutpipe.sim.slicing import crack_advance
from cutpipe.sim.tissue import TissueBox

__all__ = ["TissueContact"]

Array = NDArray[np.float64]

#: ``np.sum`` as the ufunc's reduction, without its per-call overhead (the same bits; the
#: step runs at every torque step).
_sum = np.add.reduce


class TissueContact:
    """The edge in the tissue, for :class:`cutpipe.sim.contact.ContactModel` (which sets
    these attributes): the kerf, the pre-slip and the energies."""

    box: TissueBox
    blade: Blade
    G: float
    mu: float
    dy: float
    kb: float
    k_slip: float
    slip: float
    energy: Energy
    n_bins: int
    n_window: int
    du: float
    u_centres: Array
    has: NDArray[np.bool_]
    z_bot: Array
    z_top: Array
    z_cut: Array
    _cols: tuple[Array, Array]
    _u_hat: Array
    _chord: Array

    def _release(self) -> None:
        """The edge leaves the tissue: the pre-slip spring lets go (its energy is dissipated)."""
        self.energy.friction += 0.5 * self.k_slip * self.slip**2
        self.slip = 0.0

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
