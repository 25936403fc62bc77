"""Bench of the align stage: fused vs single camera vs naive average, wrench, DTW, timing.

Run: ``.venv/bin/python bench/bench_align.py [--seeds 0 1 2] [--sample]`` (generator
defaults: 4 demos per seed, 30 Hz cameras, 1280x720; about a minute per seed for
generation and ingest). The true calibration is used, as the targets are stated for it.

Columns, per demo (position RMSE in mm, orientation in degrees, against the truth):

- ``fused``/``deg``: the demo table (both cameras, filter + smoother, 50 Hz grid);
- ``cam1``, ``cam2``: each camera's raw detections at its own frames;
- ``naive``: the two cameras' poses held and averaged;
- ``f/best``: fused grid RMSE over the better camera's raw RMSE (target <= 0.4);
- ``@own``: fused at the better camera's own frame instants over its raw RMSE there;
- ``F N``, ``T N·m``: wrench RMSE against the true compensated wrench.

Per seed: DTW correspondence error (samples of the 50 Hz grid, median and 90th
percentile, the default features and with orientation added) and the time of the
align stage (fusion of every demo + DTW), ingest excluded.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.align import AlignParams, align_demo  # noqa: E402
from cutpipe.align.dtw import dtw_align  # noqa: E402
from cutpipe.align.stage import POSE, WRENCH, _columns  # noqa: E402
from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.config import load_config  # noqa: E402
from cutpipe.ingest.run import run_ingest  # noqa: E402
from cutpipe.synth import generate_demos  # noqa: E402
from tests.align.truth import (  # noqa: E402
    calibration_from_truth,
    camera_rmse,
    correspondence_error,
    fused_at_camera_frames,
    table_pose_rmse,
    wrench_rmse,
)  # fmt: skip

HEADER = (f"{'demo':16s} {'fused':>6s} {'deg':>6s} {'cam1':>6s} {'cam2':>6s} {'naive':>6s} "
          f"{'f/best':>6s} {'@own':>5s} {'F N':>6s} {'T N·m':>7s}")  # fmt: skip
ORIENTED = ("x", "y", "z", "qw", "qx", "qy", "qz")


def dtw_error(tables: Sequence[pa.Table], recs: Sequence[Path], features: Sequence[str]) -> str:
    """Median and p90 of the DTW correspondence error against the truth, samples."""
    series = [_columns(t, ("t", *POSE, *WRENCH)) for t in tables]
    res = dtw_align(series, features)
    ref = res.reference
    e = np.concatenate([
        correspondence_error(tables[ref].column("t_ns").to_numpy(), recs[ref],
                             tables[k].column("t_ns").to_numpy(), recs[k], res.j_of_i[k])
        for k in range(len(recs)) if k != ref
    ])  # fmt: skip
    return f"median {np.median(e):5.2f}  p90 {np.percentile(e, 90):5.2f}"


def bench_seed(seed: int, out: Path) -> list[str]:
    recs = generate_demos(out, seed=seed, n_demos=4)
    store, cfg = Store(out / "store"), load_config(None)
    params = AlignParams()
    arts = [run_ingest(store, rec, cfg)[0] for rec in recs]
    t0 = time.perf_counter()
    tables = [
        align_demo(art, calibration_from_truth(rec), cfg, params).tables["demo"]
        for rec, art in zip(recs, arts, strict=True)
    ]
    fusion_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    default_dtw = dtw_error(tables, recs, params.dtw_features)
    dtw_s = time.perf_counter() - t0
    rows = []
    for rec, art, tab in zip(recs, arts, tables, strict=True):
        pos, rot = table_pose_rmse(tab, rec)
        cams = camera_rmse(rec, art.table("marker_observations"))
        own = fused_at_camera_frames(rec, art, cfg.marker.size_m, params)
        best = min(own, key=lambda c: own[c][0])
        f, t = wrench_rmse(tab, rec)
        rows.append(f"{rec.stem:16s} {pos:6.3f} {rot:6.3f} {cams['cam1']:6.3f} "
                    f"{cams['cam2']:6.3f} {cams['naive_average']:6.3f} "
                    f"{pos / min(cams['cam1'], cams['cam2']):6.2f} "
                    f"{own[best][1] / own[best][0]:5.2f} {f:6.3f} {t:7.4f}")  # fmt: skip
    rows.append(f"  DTW (samples) x,y,z: {default_dtw};  +quaternion: "
                f"{dtw_error(tables, recs, ORIENTED)}")  # fmt: skip
    rows.append(f"  align time: fusion {fusion_s:.2f} s for {len(recs)} demos "
                f"({sum(len(t) for t in tables)} samples), DTW {dtw_s:.2f} s")  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--sample", action="store_true", help="also time cutpipe align on sample_data")
    args = ap.parse_args()
    print(HEADER)
    for seed in args.seeds:
        with tempfile.TemporaryDirectory() as tmp:
            for row in bench_seed(seed, Path(tmp)):
                print(row, flush=True)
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
            arts, aligned = run_align(store, demos, cal.path, cfg)
            dt = time.perf_counter() - t0
            print(f"\nsample_data, estimated calibration ({len(demos)} demos, ingested):")
            print(HEADER)
            for d, a in zip(demos, arts, strict=True):
                tab = a.table("demo")
                pos, rot = table_pose_rmse(tab, d)
                f, t = wrench_rmse(tab, d)
                print(f"{d.stem:16s} {pos:6.3f} {rot:6.3f} {'':6s} {'':6s} {'':6s} {'':6s} "
                      f"{'':5s} {f:6.3f} {t:7.4f}")  # fmt: skip
            print(
                f"  cutpipe align on sample_data: {dt:.2f} s "
                f"(M = {aligned.report['M']}, reference {aligned.report['reference']})"
            )


if __name__ == "__main__":
    main()
