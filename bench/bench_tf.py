"""The flange pose from /tf against the PoseStamped one: calibration and fusion figures.

One rendered calibration session per variant (the same seed, so the same truth and
images; the robot's flange pose as ``/robot/flange_pose`` or as the chain
world -> base_link -> link3 -> link6 -> tool0 on ``/tf`` + ``/tf_static``, read with
``[topics] flange_pose = "tf:base_link->tool0"``), calibrated at default settings;
the same demos aligned with each calibration. Printed per variant: camera and marker
pose errors against the truth, mass error, time offset error, fused pose RMSE.

Usage:
  .venv/bin/python bench/bench_tf.py [--seed 7] [--scale 0.5] [--demos 2] [--format mcap]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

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
from cutpipe.synth.tfchain import TF_CHAIN  # noqa: E402
from tests.align.truth import table_pose_rmse  # noqa: E402
from tests.calibrate.conftest import pose_error  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--demos", type=int, default=2)
    ap.add_argument("--format", default="mcap")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        demos = generate_demos(
            out / "demos", seed=args.seed, n_demos=args.demos, params=DemoParams(scale=args.scale)
        )
        print(
            "| flange pose from | cam mm / deg | marker mm / deg | mass g | offset err ms "
            "| fused mm / deg (per demo) |"
        )
        print("|---|---|---|---|---|---|")
        for name, tf in (("/robot/flange_pose (PoseStamped)", False), (f"/tf {TF_CHAIN}", True)):
            p = CalibrationParams(scale=args.scale, flange_pose_tf=tf)
            rec = generate_calibration(out / f"cal{tf}", seed=args.seed, params=p, fmt=args.format)
            truth: dict[str, Any] = json.loads(
                rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text()
            )
            doc: dict[str, Any] = {"tool": {"T_flange_sensor": truth["T_flange_sensor"]}}
            if tf:
                doc["topics"] = {"flange_pose": TF_CHAIN}
            store = Store(out / f"store{tf}")
            cal_art, _ = run_calibrate(store, rec, config_from_dict(doc))
            cal = cal_art.arrays("calibration")
            cams = np.array(
                [pose_error(cal[f"T_world_{c}"], truth[f"T_world_{c}"]) for c in ("cam1", "cam2")]
            )
            mk = pose_error(cal["T_marker_flange"], truth["T_marker_flange"])
            mass = abs(float(cal["mass_kg"]) - truth["mass_kg"]) * 1e3
            offs = max(abs(float(cal[f"time_offset_s_cam{k}"])) for k in (1, 2)) * 1e3
            # the demos are read with the default topic map (they carry no flange pose)
            cfg = config_from_dict({"tool": {"T_flange_sensor": truth["T_flange_sensor"]}})
            demo_arts, _ = run_align(store, demos, cal_art.path, cfg)
            fused = [
                table_pose_rmse(a.table("demo"), r) for a, r in zip(demo_arts, demos, strict=True)
            ]
            print(
                f"| {name} | {cams[:, 0].max():.3f} / {cams[:, 1].max():.4f} | {mk[0]:.3f} / "
                f"{mk[1]:.4f} | {mass:.3f} | {offs:.4f} | "
                + ", ".join(f"{f[0]:.3f} / {f[1]:.3f}" for f in fused)
                + " |"
            )


if __name__ == "__main__":
    main()
