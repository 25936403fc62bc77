"""The detection pool against inline detection, in the same run: the pool is never slower.

For the sample demo and the sample calibration session, the whole ingest
(``ingest_recording``) is timed three ways: inline (``workers = 1``), the
default choice (``workers = 0``: the first batch inline measures the cost per
image, a pool of the idle cores starts only if it finishes sooner) and a forced pool of every
usable core. Also: what starting the pool costs (spawn + importing the
detector), against ``detect_pool.WORKER_START_S`` that the choice assumes.

Figures: ratio default/inline (target <= 1.0 within noise) and pool/inline.

Usage: .venv/bin/python bench/bench_pool.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.core.config import Config, IngestParams  # noqa: E402
from cutpipe.ingest import detect_pool  # noqa: E402
from cutpipe.ingest.stage import ingest_recording  # noqa: E402

RECORDINGS = (
    ROOT / "sample_data" / "demos" / "demo_seed7_00.mcap",
    ROOT / "sample_data" / "calibration" / "calibration_seed7.mcap",
)


def timed(path: Path, workers: int, repeat: int) -> float:
    cfg = replace(Config(), ingest=IngestParams(workers=workers))
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        ingest_recording(path, cfg)
        best = min(best, time.perf_counter() - t0)
    return best


def pool_start(n: int) -> float:
    t0 = time.perf_counter()
    pool, ready = detect_pool.start_pool(n)
    for f in ready:
        f.result()
    dt = time.perf_counter() - t0
    pool.shutdown()
    return dt


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs each")
    args = ap.parse_args()
    cores = detect_pool.usable_cores()
    print(
        f"usable cores: {cores}, idle now: {detect_pool.idle_cores()} "
        f"(load average {os.getloadavg()[0]:.1f})"
    )
    start = pool_start(cores)
    print(
        f"pool start ({cores} workers, spawn + detector imports): {start:.2f} s "
        f"(assumed by the choice: {detect_pool.WORKER_START_S:.2f} s)"
    )
    print(
        f"{'recording':28} {'inline s':>9} {'default s':>10} {'pool s':>8} "
        f"{'default/inline':>15} {'pool/inline':>12}"
    )
    worst = 0.0
    for path in RECORDINGS:
        inline = timed(path, 1, args.repeat)
        auto = timed(path, 0, args.repeat)
        pool = timed(path, cores, args.repeat) if cores > 1 else float("nan")
        worst = max(worst, auto / inline)
        print(
            f"{path.name:28} {inline:9.2f} {auto:10.2f} {pool:8.2f} "
            f"{auto / inline:15.2f} {pool / inline:12.2f}"
        )
    print(f"worst default/inline ratio: {worst:.2f} (target <= 1.0, noise ~ +-0.1 on a shared box)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
