"""Bench of the align stage: fused vs single camera vs naive average, wrench, DTW, timing.

Run: ``.venv/bin/python bench/bench_align.py [--seeds 11 12 13]`` (generator defaults:
30 Hz cameras, 1280x720; ~80 s per seed for generation and ingest).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.align import AlignParams, align_demo  # noqa: E402
from cutpipe.align.dtw import dtw_align  # noqa: E402
from cutpipe.align.stage import POSE, WRENCH, _columns  # noqa: E402
from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.config import load_config  # noqa: E402
from cutpipe.runner import run_ingest  # noqa: E402
from cutpipe.synth import generate_demos  # noqa: E402
from tests.align.truth import (  # noqa: E402
    calibration_from_truth,
    camera_rmse,
    correspondence_error,
    table_pose_rmse,
    wrench_rmse,
)  # fmt: skip


def bench_seed(seed: int, out: Path) -> list[str]:
    recs = generate_demos(out, seed=seed, n_demos=4)
    store, cfg = Store(out / "store"), load_config(None)
    rows, tables = [], []
    for rec in recs:
        art = run_ingest(store, rec, cfg)[0]
        data = align_demo(art, calibration_from_truth(rec), cfg, AlignParams())
        tab = data.tables["demo"]
        tables.append(tab)
        pos, rot = table_pose_rmse(tab, rec)
        cams = camera_rmse(rec, art.table("marker_observations"))
        f, t = wrench_rmse(tab, rec)
        rows.append(f"{rec.stem:16s} {pos:7.3f} {rot:7.3f} {cams['cam1']:7.3f} {cams['cam2']:7.3f} "
                    f"{cams['naive_average']:7.3f} {pos / min(cams['cam1'], cams['cam2']):6.2f} "
                    f"{f:6.3f} {t:7.4f}")  # fmt: skip
    series = [_columns(t, ("t", *POSE, *WRENCH)) for t in tables]
    res = dtw_align(series, AlignParams().dtw_features)
    ref = res.reference
    e = np.concatenate([
        correspondence_error(tables[ref].column("t_ns").to_numpy(), recs[ref],
                             tables[k].column("t_ns").to_numpy(), recs[k], res.j_of_i[k])
        for k in range(len(recs)) if k != ref
    ])  # fmt: skip
    rows.append(f"  DTW correspondence (samples): median {np.median(e):.2f}  "
                f"p90 {np.percentile(e, 90):.2f}")  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 12, 13])
    ap.add_argument("--sample", action="store_true", help="also time cutpipe align on sample_data")
    args = ap.parse_args()
    print(f"{'demo':16s} {'fus mm':>7s} {'fus deg':>7s} {'cam1':>7s} {'cam2':>7s} {'naive':>7s} "
          f"{'f/best':>6s} {'F N':>6s} {'T N·m':>7s}")  # fmt: skip
    for seed in args.seeds:
        with tempfile.TemporaryDirectory() as tmp:
            for row in bench_seed(seed, Path(tmp)):
                print(row)
    if args.sample:
        from cutpipe.align.run import run_align
        from cutpipe.calibrate.run import run_calibrate

        root = Path(__file__).resolve().parents[1] / "sample_data"
        with tempfile.TemporaryDirectory() as tmp:
            store, cfg = Store(Path(tmp)), load_config(root / "cutpipe.toml")
            cal, _ = run_calibrate(store, root / "calibration" / "calibration_seed7.mcap", cfg)
            demos = sorted((root / "demos").glob("*.mcap"))
            for d in demos:
                run_ingest(store, d, cfg)
            t0 = time.perf_counter()
            run_align(store, demos, cal.path, cfg)
            print(f"align on sample_data (ingested): {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
