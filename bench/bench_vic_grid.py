"""The full method on issue 11's timing grid: one trial per cell on each row's skill.

    .venv/bin/python bench/bench_grid.py --no-offsets --keep DIR      # ~40 min, 13 rows
    PYTHONPATH=$PWD .venv/bin/python bench/bench_vic_grid.py DIR       # ~4 min
    PYTHONPATH=$PWD .venv/bin/python bench/bench_vic_grid.py           # both, in a temp dir

``bench_grid.py --keep DIR`` leaves each row's recordings and store in ``DIR/v<row>``, its
skill calibrated, aligned and fitted with default settings from recordings unlike the
sample (hold lengths, reordered/dropped/jittered stamps, clock offsets, sensor rates,
another marker, late starts). On each row's skill this runs
``run_trial(vic_sim(skill), Trial(controller, G, 0.0))`` for ``ffbvi+dsmod+va`` at
G = 100 and 200 N/m and ``fixed-impedance`` at G = 200 N/m, surface at the expected
height, and prints ok or the stop reason, the cut's length and depth %, and whether the
run stayed passive; then the full method's count of cells cut through.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_grid import GRID  # noqa: E402

from cutpipe.core.artifacts import open_artifact  # noqa: E402
from cutpipe.sim.params import SimParams  # noqa: E402
from cutpipe.sim.torque_loop import LoopParams  # noqa: E402
from cutpipe.sim.vic_setup import Trial, run_trial, vic_sim  # noqa: E402

CELLS = (("ffbvi+dsmod+va", 100.0), ("ffbvi+dsmod+va", 200.0), ("fixed-impedance", 200.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("keep", type=Path, nargs="?", help="the --keep DIR of bench_grid.py")
    args = ap.parse_args()
    if args.keep is None:
        with tempfile.TemporaryDirectory() as tmp:
            grid = [sys.executable, str(ROOT / "bench" / "bench_grid.py"), "--no-offsets"]
            subprocess.run([*grid, "--keep", tmp], check=True)
            run_cells(Path(tmp))
    else:
        run_cells(args.keep)


def run_cells(keep: Path) -> None:
    """One trial per cell on every ``keep/v<row>`` skill; print each and the count."""
    rows = sorted(keep.glob("v*"), key=lambda p: int(p.name[1:]))
    ok = n = 0
    for row in rows:
        i = int(row.name[1:])
        name = f"{row.name} {GRID[i].name if i < len(GRID) else '?'}"
        skills = sorted(row.glob("store/skill-*"))
        if not skills or not (skills[0] / "vic.npz").is_file():
            print(f"{name:26s} no skill with a variable-impedance part")
            continue
        sim = vic_sim(open_artifact(skills[0]), SimParams())
        for ctrl, g in CELLS:
            f = run_trial(sim, Trial(ctrl, g, 0.0), LoopParams()).figures
            if ctrl != "fixed-impedance":
                n += 1
                ok += bool(f["success"])
            verdict = "ok" if f["success"] else "FAIL " + str(f["stop_reason"])[:60]
            print(
                f"{name:26s} {ctrl:16s} G={g:4.0f} {verdict:44s} length "
                f"{f['cut_length_pct']:5.1f} % depth {f['cut_depth_pct']:5.1f} % "
                f"passive {f['passive']}",
                flush=True,
            )
    print(f"full method: {ok} of {n} cells cut through")


if __name__ == "__main__":
    main()
