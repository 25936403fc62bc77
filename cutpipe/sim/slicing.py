"""The slice/push law along a knife's edge (Atkins, Xu & Jeronimidis 2004; Mu, Xue & Jia ref. [8]).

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
takes its layer and ξ along the vertical, of order α²/2 off in energy for a
slope α: 0.7 % at 7°).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["atkins_forces", "crack_advance"]

Array = NDArray[np.float64]
#: The trigonometric roots' phase shifts 2πk/3, k = 0, 1, 2 (as a column).
_THIRDS = np.array([[2.0 * np.pi * k / 3.0] for k in range(3)])


def crack_advance(trial: Array, slide: Array, dy: float, iters: int = 1) -> Array:
    """The crack's advance c ≥ 0 per element in a step (m), law (B) of the module docstring.

    (Clips are ``np.minimum(np.maximum(·))``: np.clip's values without its per-call cost.)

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
    t2 = np.square(np.asarray(slide, dtype=np.float64))
    out: Array = np.maximum(A - dy, 0.0)  # no slide: a plain yield at δ_y
    sl = np.flatnonzero((t2 > 1e-24) & (A > 0.0))
    if not len(sl):
        return out
    every = len(sl) == len(A)
    a, d2 = (A, t2) if every else (A[sl], t2[sl])
    # h(c) = 0 is the cubic c³ + b c² + e c + f = 0 (b = δ_y − A, e = d², f = −A d²); h
    # falls strictly for c ≥ 0, so it has one root in (0, A): Cardano or, with three
    # real roots, the trigonometric form, then Newton steps to polish it
    b = dy - a
    b3 = b / 3.0
    p = d2 - b * b3  # e − b²/3
    q = b3 * (2.0 / 9.0 * b * b - d2) - a * d2  # 2b³/27 − b e/3 + f
    hq, p3 = 0.5 * q, p / 3.0
    disc = hq * hq + p3 * p3 * p3
    sq = np.sqrt(np.maximum(disc, 0.0))
    roots = np.empty((4, len(a)))
    roots[0] = np.cbrt(sq - hq) + np.cbrt(-hq - sq)
    r = 2.0 * np.sqrt(np.maximum(-p3, 0.0))
    arg = np.minimum(np.maximum(3.0 * q / np.minimum(p * r, -1e-300), -1.0), 1.0)
    np.cos(np.arccos(arg) / 3.0 - _THIRDS, out=roots[1:])  # the three of the trigonometric form
    roots[1:] *= r
    roots -= b3
    # the smallest root in [0, A] of the form that applies (non-finite ones never pass)
    ok = (roots >= -1e-15) & (roots <= a * (1.0 + 1e-12) + 1e-15)
    real1 = disc >= 0.0
    ok[0] &= real1
    ok[1:] &= ~real1
    c: Array = np.minimum(np.maximum(np.where(ok, roots, np.inf).min(axis=0), 0.0), a)
    for _ in range(iters):
        qq = c * c + d2
        h = a - c - dy * c * c / qq
        c = np.minimum(np.maximum(c + h / (1.0 + 2.0 * dy * c * d2 / (qq * qq)), 0.0), a)
    if every:
        return c
    out[sl] = c
    return out


def atkins_forces(G: float, length: float, mu: float, xi: Array) -> tuple[Array, Array]:
    """Steady slicing's normal and tangential force on a straight edge, (A) + friction, N.

    Friction needs a slide: at ξ = 0 (pushing straight in) the tangential force is 0.
    """
    x = np.asarray(xi, dtype=np.float64)
    fn: Array = G * length / (1.0 + x**2)
    return fn, fn * (np.abs(x) + mu * (x != 0.0))
