"""Section 6 of bench_mechanics: what IVAC's stiffness along the cut's normal trades, and the demos.

Not a benchmark of its own (bench/run_all.py runs ``bench_*.py``): the generated demo sets of
sections 2 and 6 and the stiffness grid, imported by bench_mechanics.py.

On a rigid board the peak force grows with the plate offset by K_z times how far the reference
goes past the board (docs/simulation.md, Table 2): a compliant K_z meets the paper's ×1.18, a
stiff one tracks the demos' motion. The grid runs IVAC with K_z (E's z, the cut's normal; the
other axes as the skill's) at offsets −30, 0, +30 mm on the sample skill and on generated demo
sets, and gives per K_z the growth +30/−30 and, at 0 and −30 mm, the simulator's own verdict
figures: the cut through the bins the reference cuts (cut length %, success), the kerf's depth
against the reference's own (the demos' mean followed exactly, offset 0: max |Δ|, mm), the
normal force's tracking error mean |F_z − F_ff,z| in contact, the flange's largest and final
distance from the reference (pos err, end), the share of the force's power above 12.5 Hz
(ringing) and the energy residual. Then the fit's rules (cutpipe.learn.demo_stiffness):
``K = "height"`` (eq. H) with Δh = 30 mm (the span of the test) and, to show what the stated
uncertainty does, 20 and 10 mm; and ``K = "demos"`` (eq. S, on x, y, z).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cutpipe.core.artifacts import Artifact, open_artifact
from cutpipe.learn.demo_stiffness import admittance_stiffness
from cutpipe.sim.controller import Admittance, run_controller
from cutpipe.sim.metrics import ringing_fraction, run_figures
from cutpipe.sim.params import SimParams
from cutpipe.sim.setup import Reference, nominal_box, place_robot, reference_from_skill
from cutpipe.sim.stage import _contact, _expected_cut

DT = 0.02
#: K_z of the grid, N/m: 276 and 500 are the sample's eq. S and the fit's default.
GRID = (10.0, 20.0, 45.0, 90.0, 150.0, 276.0, 500.0)
#: The generated demo sets: label, seed, cut depth m (seed 11, 30 mm is section 2's).
GENERATED = (
    ("generated s11 30 mm", 11, 0.03),
    ("generated s13 20 mm", 13, 0.02),
    ("generated s12 30 mm", 12, 0.03),
)
DH = 0.03


def generated_set(seed: int, n_demos: int = 6, n: int = 400, **kw):  # type: ignore[no-untyped-def]
    """Aligned arrays of synthetic demos (cutpipe.synth.demos' true poses and forces).

    Each demo is sampled where its template phase takes the same values (a perfect alignment).
    Returns x (L, M, 3), quat (L, M, 4), wrench in E (L, M, 6) and the mean duration, s.
    """
    from cutpipe.core.frames import quat_from_matrix
    from cutpipe.synth.demos import DemoParams, demo_motion
    from cutpipe.synth.scene import make_scene

    scene, dp = make_scene(seed), DemoParams(**kw)
    xs, qs, ws, durs = [], [], [], []
    for i in range(n_demos):
        m = demo_motion(scene, dp, seed, i)
        dense = np.linspace(0.0, m.duration_s, 20 * n)
        ph = m.phase(dense)
        keep = np.concatenate([[True], np.diff(ph) > 0])
        t = np.interp(np.linspace(0.0, 1.0, n), ph[keep], dense[keep])
        p, R = m.pose(t)
        f_w = m.contact_force_world(t)
        f_e = np.einsum("nji,nj->ni", R, f_w)
        tau = np.cross(scene.p_blade_flange, f_e)
        xs.append(p)
        qs.append(quat_from_matrix(R))
        ws.append(np.hstack([f_e, tau]))
        durs.append(m.duration_s)
    q = np.array(qs)
    q *= np.sign(np.einsum("lmk,mk->lm", q, q[0]))[..., None]
    return np.array(xs), q, np.array(ws), float(np.mean(durs))


def reference_from_demos(x, q, w, duration: float) -> Reference:  # type: ignore[no-untyped-def]
    """The demos' mean as a 50 Hz reference (what a fitted skill reproduces to ~1 mm)."""
    from cutpipe.core.frames import (
        matrix_from_quat,
        quat_conj,
        quat_mean,
        quat_mul,
        rotvec_from_quat,
    )

    n = int(round(duration / DT)) + 1
    u = np.linspace(0.0, 1.0, x.shape[1])
    uu = np.linspace(0.0, 1.0, n)
    xm = np.column_stack([np.interp(uu, u, x.mean(0)[:, i]) for i in range(3)])
    wm = np.column_stack([np.interp(uu, u, w.mean(0)[:, i]) for i in range(6)])
    qm = quat_mean(q, axis=0)
    qm = np.column_stack([np.interp(uu, u, qm[:, i]) for i in range(4)])
    qm /= np.linalg.norm(qm, axis=1, keepdims=True)
    tw = np.zeros((n, 6))
    tw[:-1, :3] = np.diff(xm, axis=0) / DT
    tw[:-1, 3:] = rotvec_from_quat(quat_mul(qm[1:], quat_conj(qm[:-1]))) / DT
    return Reference(
        np.arange(n) * DT, np.linspace(0.99, 0.01, n), xm, matrix_from_quat(qm), tw, wm
    )


class _Scene:
    """One skill's reference on the simulated arm, its expected cut and its own kerf depth."""

    def __init__(self, name: str, ref: Reference, p: SimParams, demos: tuple) -> None:  # type: ignore[type-arg]
        self.name, self.ref, self.p, self.demos = name, ref, p, demos
        self.box0 = nominal_box(ref, p)
        self.robot, self.q0 = place_robot(ref, p, name)
        self.expected = _expected_cut(ref, p, self.box0)
        cm = _contact(p, self.box0, 0.0)
        for k in range(len(ref.t)):
            cm.step(ref.R_world_flange[k], ref.p_world[k], ref.dt)
        self.ref_depth = cm.z_top - cm.z_cut
        self.f_ff = float(np.abs(ref.wrench_ff[:, 2]).max())

    def run(self, ad: Admittance, off: float) -> dict[str, float]:
        p, ref = self.p, self.ref
        cm = _contact(p, self.box0, off)
        tr = run_controller(
            self.robot,
            ref,
            self.q0,
            cm,
            ad,
            p.drift_gain,
            p.force_limit_n,
            p.max_deviation_m,
            self.name,
            p.admittance_update,
        )
        fig = run_figures(tr, cm, self.expected, p.through_tol_m, DT)
        fm = np.linalg.norm(tr.force_world, axis=1)
        on = fm > 0.0
        cut = self.ref_depth > 0.0
        return {
            "peak": float(fm.max()),
            "len": fig["cut_length_pct"],
            "ok": float(fig["success"]),
            "ddepth": 1e3 * float(np.abs((cm.z_top - cm.z_cut) - self.ref_depth)[cut].max()),
            "ferr": float(np.abs(tr.wrench[on, 2] - tr.wrench_ff[on, 2]).mean()),
            "pos": 1e3 * fig["pos_err_max_m"],
            "end": 1e3 * float(tr.pos_err_m[-1]),
            "ring": ringing_fraction(tr.wrench[:, 2], on, DT),
            "energy": fig["energy_residual_pct"],
        }


def _row(scene: _Scene, label: str, ad: Admittance) -> None:
    lo, mid, hi = (scene.run(ad, off) for off in (-DH, 0.0, DH))
    print(
        f"   {label:>16s} {ad.K[2]:6.1f} x{hi['peak'] / lo['peak']:5.3f}"
        f" {lo['peak']:5.1f}>{hi['peak']:5.1f} |"
        f" {mid['len']:5.1f} {mid['ok']:2.0f} {mid['ddepth']:5.1f} {mid['ferr']:5.2f}"
        f" {mid['pos']:5.1f} {mid['end']:5.1f} {mid['ring']:5.3f} {mid['energy']:+5.2f} |"
        f" {lo['len']:5.1f} {lo['ok']:2.0f} {lo['ferr']:5.2f} {lo['pos']:5.1f}"
        f" {lo['end']:5.1f} {lo['ring']:5.3f} {lo['energy']:+5.2f}"
    )


def scenes(art: Artifact, p: SimParams) -> list[_Scene]:
    """The sample skill's scene, then the generated sets' (their demos' mean as the reference)."""
    from cutpipe.learn.demos import demo_set_from_table

    aligned = open_artifact(Path(art.manifest["inputs"]["aligned_set"]["path"]), "aligned_set")
    d = demo_set_from_table(aligned.table("aligned"), "aligned")
    out = [
        _Scene(
            "sample skill", reference_from_skill(art), p, (d.x_world, d.quat_wxyz, d.wrench_flange)
        )
    ]
    for label, seed, depth in GENERATED:
        x, q, w, dur = generated_set(seed, depth_m=depth)
        out.append(_Scene(label, reference_from_demos(x, q, w, dur), p, (x, q, w)))
    return out


def tradeoff(art: Artifact) -> None:
    """Print section 6 (module docstring)."""
    p = SimParams()
    a = art.arrays("skill")
    M, K0, G = (np.array(a[f"admittance_{k}"], dtype=np.float64) for k in ("M", "K", "Gamma"))
    print(
        "\n6. IVAC's stiffness along the cut's normal K_z: growth +30/-30 mm and the cost"
        " at 0 and -30 mm (other axes: the skill's K)"
    )
    print(
        "   K_z N/m: growth, peak -30>+30 N | offset 0: cut len %, success, kerf depth vs"
        " the demos' max|d| mm, mean|Fz-Fff| N, pos err max / end mm, ringing, energy"
        " residual % | offset -30: the same but the depth"
    )
    for sc in scenes(art, p):
        print(f"   -- {sc.name}: max|F_ff,z| {sc.f_ff:.1f} N")
        for kz in GRID:
            k = K0.copy()
            k[2] = kz
            _row(sc, "K_z", Admittance.from_skill(M, k, G))
        for word, dh in (("height", DH), ("height", 0.02), ("height", 0.01), ("demos", DH)):
            k6, info = admittance_stiffness([word] * 6, *sc.demos, list(K0), dh)
            label = f'"{word}"' + (f" {dh * 1e3:.0f}mm" if word == "height" else "")
            _row(sc, label, Admittance.from_skill(M, k6, G))
            if word == "height" and dh == DH:
                print(
                    f"   {'':>16s} eq. H on axis {info['normal_axis']} (sigma_F"
                    f" {info['sigma_f_n']:.2f} N); the rows below state dh 20 and 10 mm"
                )
