"""The torque loop's real-time factor on two skills, runs alternated in one process.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_vic_rate_alternated.py [SKILL [SKILL_BEFORE]]
        [--rounds 4]

Without a skill, the newest ``skill-*`` of ``out/store`` (``make run``'s) alone.

Per round, per skill, one ``run_trial(vic_sim(skill), Trial("ffbvi+dsmod+va", G, 0.0))`` at
G = 100 and 200 N/m with the default ``LoopParams`` (200 Hz). Prints per skill and G the
median (range) of the real-time factor (simulated over wall time; target >= 20x) and the
first skill's median over the second's (given two), measured in the same runs: this machine's speed
swings between runs (``bench_vic.py --only rate``), and alternating puts both skills under
the same swings.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from cutpipe.core.artifacts import open_artifact
from cutpipe.sim.params import SimParams
from cutpipe.sim.torque_loop import LoopParams
from cutpipe.sim.vic_setup import Trial, run_trial, vic_sim

HARDNESS = (100.0, 200.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("skills", type=Path, nargs="*", help="one or two skill artifact folders")
    ap.add_argument("--rounds", type=int, default=4)
    a = ap.parse_args()
    if not a.skills:
        found = sorted(Path("out/store").glob("skill-*"), key=lambda p: p.stat().st_mtime)
        if not found:
            raise SystemExit("no skill in out/store: run `make run` first, or name one")
        a.skills = found[-1:]
    if len(a.skills) > 2:
        raise SystemExit(f"at most two skills, got {len(a.skills)}")
    sims = [(p.name[:14], vic_sim(open_artifact(p), SimParams())) for p in a.skills]
    rtf: dict[tuple[str, float], list[float]] = {(n, g): [] for n, _ in sims for g in HARDNESS}
    for _ in range(a.rounds):
        for name, sim in sims:
            for g in HARDNESS:
                f = run_trial(sim, Trial("ffbvi+dsmod+va", g, 0.0), LoopParams()).figures
                rtf[(name, g)].append(float(f["real_time_factor"]))
    for g in HARDNESS:
        med = []
        for name, _ in sims:
            v = rtf[(name, g)]
            med.append(statistics.median(v))
            ok = "met" if med[-1] >= 20.0 else "missed"
            print(
                f"G = {g:.0f} N/m  {name}: median {med[-1]:.1f}x ({min(v):.1f}-{max(v):.1f}) "
                f"real time, target >= 20x {ok}"
            )
        if len(med) == 2:
            print(f"G = {g:.0f} N/m  ratio {sims[0][0]} / {sims[1][0]}: {med[0] / med[1]:.2f}")


if __name__ == "__main__":
    main()
