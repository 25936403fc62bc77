"""Benchmark of the knife-tissue mechanics: speed, stability bounds, Table 2, slice/push sweep.

    .venv/bin/python bench/bench_mechanics.py [SKILL_DIR]   # default: the newest skill in out/store

1. Steps per second of each controller with the edge model on the skill (offset 0), as a
   multiple of real time at 50 Hz (target >= 20x).
2. The paper's Table 2 on the rigid board: peak |F| per plate offset -30..+30 mm for IVAC
   and the position baseline, and the ratio +30 / -30 (targets: IVAC <= 1.3, position >= 2);
   also IVAC with the z stiffness scaled by Gamma_z = 0.2 (K_z = 100 N/m).
3. The board's stiffness against the explicit update's bound (cutpipe.sim.stability, eq. 1):
   a 1 s press held on the board, explicit (unguarded) and implicit, the 25 Hz swing of the
   board force over the last 0.4 s (ringing) against the prediction.
4. Slice/push sweep on a straight edge (kinematic, 0.10 m of edge in the tissue): the peak and
   steady normal force per ratio xi against the closed form G l / (1 + xi^2).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from cutpipe.core.artifacts import open_artifact  # noqa: E402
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


def table2(art, ref, box0, robot, q0, adm, p) -> None:  # type: ignore[no-untyped-def]
    offs = (-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03)
    a = art.arrays("skill")
    g = np.array(a["admittance_Gamma"], dtype=np.float64)
    g[2] *= 0.2
    adm_soft = Admittance.from_skill(a["admittance_M"], a["admittance_K"], g)
    print("\n2. Table 2 on the rigid board (1e5 N/m): peak |F| per plate offset, N")
    print("   offset mm        " + "".join(f"{o * 1e3:+8.0f}" for o in offs) + "   +30/-30")
    rows = (("ivac", adm), ("position", None), ("ivac G_z=0.2", adm_soft))
    for name, ad in rows:
        peaks = []
        for off in offs:
            cm = _contact(p, box0, off)
            tr = run_controller(
                robot, ref, q0, cm, ad, p.drift_gain, p.force_limit_n, p.max_deviation_m, name
            )
            peaks.append(float(np.linalg.norm(tr.force_world, axis=1).max()))
        ratio = peaks[-1] / peaks[0]
        print(f"   {name:17s}" + "".join(f"{v:8.1f}" for v in peaks) + f"   x{ratio:.2f}")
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


def main(skill_dir: Path) -> None:
    speed(skill_dir)
    stability()
    sweep()


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        skills = sorted(Path("out/store").glob("skill-*"), key=lambda q: q.stat().st_mtime)
        if not skills:
            sys.exit("bench_mechanics: no skill given and none in out/store: run `make run` first")
        main(skills[-1])
