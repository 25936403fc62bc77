"""A motion-capture pose source: its calibration and the fused pose against the truth.

Rendered sessions of one seed whose knife is tracked by a motion-capture system
(``cutpipe.synth.mocap``: 120 Hz, 0.2 mm / 0.1 deg per axis, 15 ms late), without
and with the cameras, calibrated and aligned at default settings. Printed per row: the
errors of ``T_body_flange`` and ``T_world_mocap``, the clock offset error, the noise
calibrate measured, and the fused pose RMSE of each demo.

Usage:
  .venv/bin/python bench/bench_mocap.py [--seed 7] [--scale 0.5] [--demos 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.align.run import run_align  # noqa: E402
from cutpipe.calibrate.run import run_calibrate  # noqa: E402
from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.config import config_from_dict  # noqa: E402
from cutpipe.synth import (  # noqa: E402
    CalibrationParams,
    DemoParams,
    generate_calibration,
    generate_demos,  # noqa: E402
)
from tests.align.truth import table_pose_rmse  # noqa: E402
from tests.calibrate.conftest import pose_error  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--demos", type=int, default=2)
    args = ap.parse_args()
    print(
        "| pose source | T_body_flange mm / deg | T_world_mocap mm / deg | offset err ms "
        "| noise mm / deg | fused mm / deg (per demo) |"
    )
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, cams in (("motion capture alone", False), ("motion capture + cameras", True)):
            out = Path(tmp) / name.replace(" ", "_")
            cp = CalibrationParams(scale=args.scale, mocap=True, cameras=cams)
            rec = generate_calibration(out, seed=args.seed, params=cp)
            truth = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())
            cfg = config_from_dict({"tool": {"T_flange_sensor": truth["T_flange_sensor"]}})
            store = Store(out / "store")
            cal, _ = run_calibrate(store, rec, cfg)
            a, m = cal.arrays("calibration"), truth["mocap"]
            bf = pose_error(a["T_body_flange"], m["T_body_flange"])
            wm = pose_error(a["T_world_mocap"], m["T_world_mocap"])
            dt = abs(float(a["time_offset_s_mocap"]) - m["mocap_offset_s"]) * 1e3
            dp = DemoParams(scale=args.scale, mocap=True, cameras=cams)
            demos = generate_demos(out, seed=args.seed, n_demos=args.demos, params=dp)
            arts, _ = run_align(store, demos, cal.path, cfg)
            fused = [table_pose_rmse(x.table("demo"), r) for x, r in zip(arts, demos, strict=True)]
            print(
                f"| {name} | {bf[0]:.3f} / {bf[1]:.4f} | {wm[0]:.3f} / {wm[1]:.4f} | {dt:.4f} | "
                f"{float(a['mocap_noise_m']) * 1e3:.3f} / "
                f"{np.rad2deg(float(a['mocap_noise_rad'])):.3f} | "
                + ", ".join(f"{f[0]:.3f} / {f[1]:.3f}" for f in fused)
                + " |"
            )


if __name__ == "__main__":
    main()
