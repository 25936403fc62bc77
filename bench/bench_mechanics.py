"""Benchmark of the knife-tissue mechanics: speed, stability bounds, Table 2, slice/push sweep.

    .venv/bin/python bench/bench_mechanics.py [SKILL_DIR]   # default: the newest skill in out/store

1. Steps per second of each controller with the edge model on the skill (offset 0), as a
   multiple of real time at 50 Hz (target >= 20x).
2. The paper's Table 2 on the rigid board: peak |F| per plate offset -30..+30 mm for IVAC
   and the position baseline, and the ratio +30 / -30 (targets: IVAC <= 1.3, position >= 2);
   IVAC with the skill's K (the fit's default: eq. H on the cut's normal), with the fit's old
   default 500 N/m and that scaled by Gamma_z = 0.2 (K_z = 100 N/m), IVAC with the
   translational stiffness from the demos' spreads (cutpipe.learn.demo_stiffness, eq. S), and the
   same rows on a second, generated demo set (synthetic demos of seed 11 cutting 30 mm deep,
   their mean as the reference; its feed-forward is the paper's ~30 N), there also with the
   K_z = 90 N/m the paper's x1.18 implies; and with eq. H (the fit's K = "height", Delta h 30 mm)
   on z; each with the prediction F(+30) = max|F_ff| + K_z 0.03.
3. The board's stiffness against the explicit update's bound (cutpipe.sim.stability, eq. 1):
   a 1 s press held on the board, explicit (unguarded) and implicit, the 25 Hz swing of the
   board force over the last 0.4 s (ringing) against the prediction.
4. Slice/push sweep on a straight edge (kinematic, 0.10 m of edge in the tissue): the peak and
   steady normal force per ratio xi against the closed form G l / (1 + xi^2).
5. The energy balance of every controller and plate offset (the simulate stage's runs table):
   the residual (knife work - fracture - friction - board - stored) / knife work, % (target
   within 2 %).
6. IVAC's stiffness along the cut's normal, K_z: a grid and the fit's rules "height" (eq. H)
   and "demos" (eq. S), on the sample skill and three generated sets: the growth +30/-30 mm
   against what compliance costs at 0 and -30 mm (bench/mechanics_stiffness.py).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from mechanics_stiffness import generated_set, reference_from_demos, tradeoff  # noqa: E402

from cutpipe.core.artifacts import open_artifact  # noqa: E402
from cutpipe.learn.demo_stiffness import demo_stiffness, height_stiffness  # noqa: E402
from cutpipe.learn.params import K_NUMBERS  # noqa: E402
from cutpipe.sim.contact import ContactModel, TissueBox, atkins_forces  # noqa: E402
from cutpipe.sim.controller import Admittance, run_controller  # noqa: E402
from cutpipe.sim.params import SimParams  # noqa: E402
from cutpipe.sim.registry import RunContext, runner  # noqa: E402
from cutpipe.sim.robot import Robot  # noqa: E402
from cutpipe.sim.setup import Reference, nominal_box, place_robot, reference_from_skill  # noqa: E402
from cutpipe.sim.stability import board_bound  # noqa: E402
from cutpipe.sim.stage import _contact  # noqa: E402

DT = 0.02
R_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
EDGE = np.array([[0.02, 0.0, 0.10], [0.14, 0.0, 0.10]])
ADM = Admittance.from_skill(
    np.array([2.0] * 3 + [0.05] * 3), np.array([500.0] * 3 + [20.0] * 3), np.ones(6)
)


def speed(art_dir: Path) -> None:
    art = open_artifact(art_dir, "skill")
    p = SimParams()
    ref = reference_from_skill(art)
    box0 = nominal_box(ref, p)
    robot, q0 = place_robot(ref, p, str(art_dir))
    a = art.arrays("skill")
    adm = Admittance.from_skill(a["admittance_M"], a["admittance_K"], a["admittance_Gamma"])
    x = np.random.default_rng(0).random(1000)
    t0 = time.perf_counter()
    for _ in range(20000):
        np.sqrt(x)
    ref_us = (time.perf_counter() - t0) / 20000 * 1e6
    print("1. steps per second with the edge model (offset 0; real time = 50 steps/s)")
    print(
        f"   machine: np.sqrt of 1000 floats takes {ref_us:.1f} us here (about 1.5 us idle);"
        f" load average {os.getloadavg()[0]:.1f}"
    )
    for ctrl in ("ivac", "position", "press-push-slice"):
        steps, wall = 0, 0.0
        for _ in range(2):
            cm = _contact(p, box0, 0.0)
            t0 = time.perf_counter()
            tr = runner(ctrl)(RunContext(robot, ref, q0, cm, adm, p, ctrl))
            wall += time.perf_counter() - t0
            steps += len(tr.q_m)
        rate = steps / wall
        print(
            f"   {ctrl:17s} {steps:5d} steps in {wall:6.2f} s = {rate:6.0f} steps/s"
            f" = {rate / 50:5.1f}x real time"
        )
    table2(art, ref, box0, robot, q0, adm, p)


def _press(robot: Robot, k: float, update: str) -> np.ndarray:
    z = np.concatenate([0.30 - 0.03 * np.linspace(0, 1, 51), np.full(50, 0.27)])
    pts = np.column_stack([np.full(101, 0.55), np.full(101, -0.05), z])
    tw = np.zeros((101, 6))
    tw[:-1, :3] = np.diff(pts, axis=0) / DT
    ref = Reference(
        np.arange(101) * DT,
        np.linspace(0.99, 0.01, 101),
        pts,
        np.repeat(R_DOWN[None], 101, 0),
        tw,
        np.zeros((101, 6)),
    )
    q0 = robot.ik(ref.pose(0), np.array([2.6, -1.3, 1.7, -1.9, -1.57, 0.3])).q
    far = TissueBox(np.array([5.0, 5.0]), np.array([1.0, 0.0]), (0.1, 0.05, 0.04), 0.19)
    cm = ContactModel(EDGE, far, 100.0, 0.5, k, 0.0, 0.0)
    try:
        tr = run_controller(robot, ref, q0, cm, ADM, 10.0, 1e5, 0.1, "press", update, False)
    except Exception as err:  # noqa: BLE001 - a diverging run is a result here
        return np.array([np.inf, str(err)[:40]], dtype=object)
    return tr.plate_fn


def stability() -> None:
    robot = Robot("ur5e")
    X = robot.fk(
        robot.ik(
            Reference(
                np.zeros(1),
                np.zeros(1),
                np.array([[0.55, -0.05, 0.27]]),
                R_DOWN[None],
                np.zeros((1, 6)),
                np.zeros((1, 6)),
            ).pose(0),
            np.array([2.6, -1.3, 1.7, -1.9, -1.57, 0.3]),
        ).q
    )
    tip = X.rotation @ EDGE[0] + X.translation
    k_max = board_bound(ADM.K, ADM.D, X, tip, 0.0, DT, implicit=False)
    k_imp = board_bound(ADM.K, ADM.D, X, tip, 0.0, DT, implicit=True)
    print(
        f"\n3. board stiffness: explicit bound (eq. 1) {k_max:.0f} N/m, implicit (eq. 2) "
        f"{k_imp:.3g} N/m; K = 500 N/m, M_c = 2 kg, press 20 mm into the board, hold 1 s"
    )
    print("   k N/m      predicted(explicit)  explicit swing N   implicit swing N  implicit F N")
    for k in (1e3, 0.9 * k_max, 1.1 * k_max, 1e4, 1e5, 1e6):
        ex = _press(robot, k, "explicit")
        im = _press(robot, k, "implicit")
        swing_ex = float(np.abs(np.diff(ex[-20:])).max()) if ex.dtype != object else np.inf
        swing_im = float(np.abs(np.diff(im[-20:])).max())
        pred = "stable" if k < k_max else "rings"
        print(f"   {k:9.0f}  {pred:>19s}  {swing_ex:16.3f}  {swing_im:16.3g}  {im[-1]:10.2f}")


OFFS = (-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03)


def _rows(ref, box0, robot, q0, p, rows) -> None:  # type: ignore[no-untyped-def]
    f_ff = float(np.abs(ref.wrench_ff[:, 2]).max())
    for name, ad in rows:
        peaks = []
        for off in OFFS:
            cm = _contact(p, box0, off)
            tr = run_controller(
                robot, ref, q0, cm, ad, p.drift_gain, p.force_limit_n, p.max_deviation_m, name
            )
            peaks.append(float(np.linalg.norm(tr.force_world, axis=1).max()))
        ratio = peaks[-1] / peaks[0]
        k = "" if ad is None else f"  K_z {ad.K[2]:4.0f}  pred +30 {f_ff + ad.K[2] * 0.03:5.1f}"
        print(f"   {name:19s}" + "".join(f"{v:7.1f}" for v in peaks) + f"  x{ratio:5.2f}{k}")


def _with_k(a, k_xyz) -> Admittance:  # type: ignore[no-untyped-def]
    K = np.array(a["admittance_K"], dtype=np.float64)
    K[:3] = k_xyz
    return Admittance.from_skill(a["admittance_M"], K, a["admittance_Gamma"])


def table2(art, ref, box0, robot, q0, adm, p) -> None:  # type: ignore[no-untyped-def]
    from cutpipe.learn.demos import demo_set_from_table

    a = art.arrays("skill")
    old = np.array(K_NUMBERS, dtype=np.float64)  # the fit's default before the height rule
    adm_old = Admittance.from_skill(a["admittance_M"], old, a["admittance_Gamma"])
    g = np.array(a["admittance_Gamma"], dtype=np.float64)
    g[2] *= 0.2
    adm_soft = Admittance.from_skill(a["admittance_M"], old, g)
    aligned = open_artifact(Path(art.manifest["inputs"]["aligned_set"]["path"]), "aligned_set")
    d = demo_set_from_table(aligned.table("aligned"), "aligned")
    k_demo = demo_stiffness(d.x_world, d.quat_wxyz, d.wrench_flange)
    h = height_stiffness(d.x_world, d.quat_wxyz, d.wrench_flange, 0.03)
    print("\n2. Table 2 on the rigid board (1e5 N/m): peak |F| per plate offset, N")
    print("   offset mm          " + "".join(f"{o * 1e3:+7.0f}" for o in OFFS) + "  +30/-30")
    print(f"   sample skill: max|F_ff,z| {np.abs(ref.wrench_ff[:, 2]).max():.1f} N")
    rows = (
        ("ivac (skill K)", adm),
        ("position", None),
        ("ivac K 500 (old)", adm_old),
        ("ivac 500, G_z=0.2", adm_soft),
        ("ivac K from demos", _with_k(a, k_demo)),
        ("ivac K_z height", _with_k(a, [*a["admittance_K"][:2], h.K])),
    )
    _rows(ref, box0, robot, q0, p, rows)
    x, q, w, dur = generated_set(11, depth_m=0.03)
    ref2 = reference_from_demos(x, q, w, dur)
    box2 = nominal_box(ref2, p)
    robot2, q02 = place_robot(ref2, p, "generated demos")
    k2 = demo_stiffness(x, q, w)
    h2 = height_stiffness(x, q, w, 0.03)
    print(
        f"   generated set (seed 11, 6 demos, 30 mm deep): max|F_ff,z| "
        f"{np.abs(ref2.wrench_ff[:, 2]).max():.1f} N, K from demos {np.round(k2).tolist()} N/m"
    )
    k90 = np.array(a["admittance_K"][:3], dtype=np.float64)
    k90[2] = 90.0  # what the paper's x1.18 on 29 N implies (the paper gives no K)
    rows2 = (
        ("ivac K 500 (old)", adm_old),
        ("position", None),
        ("ivac K from demos", _with_k(a, k2)),
        ("ivac K_z=90 (paper)", _with_k(a, k90)),
        ("ivac K_z height", _with_k(a, [*a["admittance_K"][:2], h2.K])),
    )
    _rows(ref2, box2, robot2, q02, p, rows2)
    print("   (paper, IVAC F_y: 29.1 N at -30 mm, 34.4 N at +30 mm: x1.18)")


def sweep() -> None:
    G, mu, dy, dn = 200.0, 0.5, 0.004, 2e-4
    edge = np.array([[-0.10, 0.0, -0.10], [0.10, 0.0, -0.10]])
    box = TissueBox(np.zeros(2), np.array([1.0, 0.0]), (0.10, 0.05, 0.04), 0.0)
    print(
        f"\n4. slice/push sweep: G = {G:.0f} N/m, l = 0.10 m, mu = {mu}, {dn * 1e3:.1f} mm down"
        " per step"
    )
    print("   xi     peak F_n N   steady F_n N   G l/(1+xi^2) N   steady F_t N   closed F_t N")
    for xi in (0.0, 0.25, 0.5, 1.0, 2.0, 4.0):
        cm = ContactModel(edge, box, G, mu, 1e5, 0.0, 0.3, 1e-4, dy, 200.0)
        pos = np.array([0.0, 0.0, 0.14])
        cm.step(np.eye(3), pos, DT)
        f = []
        for _ in range(60 if xi < 2 else 30):
            pos = pos + np.array([xi * dn, 0.0, -dn])
            f.append(cm.step(np.eye(3), pos, DT).force_world)
        fa = np.array(f)
        fn, ft = atkins_forces(G, 0.10, mu, np.array(xi))
        st = fa[-5:].mean(axis=0)
        print(
            f"   {xi:4.2f}  {fa[:, 2].max():11.2f}  {st[2]:13.2f}  {float(fn):15.2f}"
            f"  {-st[0]:13.2f}  {float(ft):13.2f}"
        )


def energy(art_dir: Path) -> None:
    from cutpipe.sim.stage import simulate

    data = simulate(open_artifact(art_dir, "skill"), SimParams(plate_offsets_m=OFFS))
    runs = data.tables["runs"].to_pylist()
    print("\n5. energy residual, % of the knife's work (target within 2 %)")
    print("   offset mm          " + "".join(f"{o * 1e3:+7.0f}" for o in OFFS) + "   max |.|")
    for ctrl in dict.fromkeys(r["controller"] for r in runs):
        res = [r["energy_residual_pct"] for r in runs if r["controller"] == ctrl]
        worst = max(abs(v) for v in res)
        print(f"   {ctrl:19s}" + "".join(f"{v:7.2f}" for v in res) + f"   {worst:6.2f}")


def main(skill_dir: Path) -> None:
    speed(skill_dir)
    stability()
    sweep()
    energy(skill_dir)
    tradeoff(open_artifact(skill_dir, "skill"))


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        skills = sorted(Path("out/store").glob("skill-*"), key=lambda q: q.stat().st_mtime)
        if not skills:
            sys.exit("bench_mechanics: no skill given and none in out/store: run `make run` first")
        main(skills[-1])
