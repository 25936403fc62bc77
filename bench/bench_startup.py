"""CLI start-up time against ``python -c "import typer, rich, numpy"``, measured in the same run.

.venv/bin/python bench/bench_startup.py [ARTIFACT] [--runs N]

ARTIFACT defaults to the newest skill in out/store (after `make run`), else any
artifact there, else the sample calibration recording (inspect lists its topics).
Targets (issue 12): `cutpipe --help` <= 1.5x, `cutpipe inspect` <= 2.5x the baseline.
Each command runs N times interleaved with the others; the medians are compared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "cutpipe.cli.main"]


def _default_target() -> Path:
    store = ROOT / "out" / "store"
    arts = (
        sorted(store.glob("*/manifest.json"), key=lambda p: p.stat().st_mtime)
        if store.is_dir()
        else []
    )
    skills = [p.parent for p in arts if p.parent.name.startswith("skill-")]
    if skills or arts:
        return (skills or [a.parent for a in arts])[-1]
    return ROOT / "sample_data" / "calibration" / "calibration_seed7.mcap"


def _time(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("artifact", nargs="?", type=Path, default=None)
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    target = args.artifact or _default_target()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cases = {
        "baseline (import typer, rich, numpy)": [sys.executable, "-c", "import typer, rich, numpy"],
        "cutpipe --help": [*CLI, "--help"],
        f"cutpipe inspect {target.name}": [*CLI, "inspect", str(target)],
    }
    times: dict[str, list[float]] = {k: [] for k in cases}
    for cmd in cases.values():  # warm the file cache once
        _time(cmd, env)
    for _ in range(args.runs):
        for k, cmd in cases.items():
            times[k].append(_time(cmd, env))
    base = statistics.median(times[next(iter(cases))])
    targets = [None, 1.5, 2.5]
    for (k, ts), target_ratio in zip(times.items(), targets, strict=True):
        med = statistics.median(ts)
        goal = f"  (target <= {target_ratio}x)" if target_ratio else ""
        print(f"{k:48} median {med:6.3f} s  ratio {med / base:5.2f}{goal}")


if __name__ == "__main__":
    main()
