"""Benchmark of ``cutpipe simulate``: loop rate on one core and the Table-2 result.

    .venv/bin/python bench/bench_sim.py [SKILL_DIR]     # default: the newest skill in out/store

Prints the simulated control steps per second of each controller (target:
>= 2500, i.e. 50x real time at 50 Hz) and, per plate offset and controller,
the max/min/mean of each wrench axis (the paper's Table 2 layout), the peak
contact force and the cut quality.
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
from cutpipe.sim.controller import Admittance, run_controller  # noqa: E402
from cutpipe.sim.metrics import AXES, run_figures  # noqa: E402
from cutpipe.sim.params import SimParams  # noqa: E402
from cutpipe.sim.setup import nominal_box, place_robot, reference_from_skill  # noqa: E402
from cutpipe.sim.stage import _contact, _expected_cut  # noqa: E402


def main(skill_dir: Path) -> None:
    art = open_artifact(skill_dir, "skill")
    p = SimParams()
    ref = reference_from_skill(art)
    box0 = nominal_box(ref, p)
    robot, q0 = place_robot(ref, p, str(skill_dir))
    a = art.arrays("skill")
    adm = Admittance.from_skill(a["admittance_M"], a["admittance_K"], a["admittance_Gamma"])
    expected = _expected_cut(ref, p, box0)
    print(f"skill {skill_dir}: {len(ref.t)} steps at 50 Hz ({ref.t[-1]:.2f} s), robot {robot.name}")
    rows = {}
    for ctrl in ("ivac", "position"):
        steps, wall = 0, 0.0
        for off in p.plate_offsets_m:
            cm = _contact(p, box0, off)
            t0 = time.perf_counter()
            tr = run_controller(
                robot,
                ref,
                q0,
                cm,
                adm if ctrl == "ivac" else None,
                p.drift_gain,
                p.force_limit_n,
                p.max_deviation_m,
                ctrl,
            )
            wall += time.perf_counter() - t0
            steps += len(tr.q_m)
            rows[(ctrl, off)] = run_figures(tr, cm, expected, p.through_tol_m, ref.dt)
        rate = steps / wall
        print(
            f"{ctrl:8s}: {steps} steps in {wall:.2f} s = {rate:.0f} steps/s "
            f"= {rate / 50:.0f}x real time"
        )
    offs = p.plate_offsets_m
    head = "".join(f"{o * 1e3:+9.0f}mm" for o in offs)
    for ctrl in ("ivac", "position"):
        print(f"\n{ctrl}: wrench at the flange (E), N and N*m{' ' * 4}{head}")
        for ax in AXES:
            for st in ("max", "min", "mean"):
                vals = "".join(f"{rows[(ctrl, o)][f'{ax}_{st}']:11.3f}" for o in offs)
                print(f"  {ax} {st:<8s}{' ' * 30}{vals}")
        for key in (
            "peak_contact_force_n",
            "peak_plate_force_n",
            "cut_length_pct",
            "cut_depth_pct",
            "joint_limit_hits",
            "pos_err_max_m",
            "chatter_per_s",
            "plate_chatter_per_s",
            "stability_index_max",
        ):
            vals = "".join(f"{float(rows[(ctrl, o)][key]):11.3f}" for o in offs)
            print(f"  {key:<40s}{vals}")
        print(
            f"  {'success':<40s}" + "".join(f"{str(rows[(ctrl, o)]['success']):>11s}" for o in offs)
        )
    pos = [o for o in offs if o >= 0]
    for ctrl in ("ivac", "position"):
        g = np.polyfit(pos, [rows[(ctrl, o)]["peak_contact_force_n"] for o in pos], 1)[0]
        print(f"{ctrl}: peak contact force grows {g:.0f} N per m of plate offset (offsets >= 0)")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:  # the sample skill that `make run` leaves in out/store
        skills = sorted(Path("out/store").glob("skill-*"), key=lambda p: p.stat().st_mtime)
        if not skills:
            sys.exit("bench_sim: no skill given and none in out/store: run `make run` first")
        main(skills[-1])
