"""The marker's side from the robot's motion, with the configured side wrong.

For each configured ``[marker] size_m`` (the truth is 60 mm): the session is
ingested with it (the PnP poses are solved with the configured side, as a user's
would be), calibrated at default settings and with ``[calibrate] marker_size =
"estimate"``; printed: the estimate and its standard error, the observability,
whether calibrate warned, and the camera pose error against the truth in both
modes. ``--pivot`` (numeric only) adds sessions whose poses rotate about the
marker's centre (the side unobservable).

Sessions:
  ``--source synth`` (default): rendered sessions of ``cutpipe.synth.generate_calibration``.
  ``--source numeric``: corners projected with 0.2 px noise (tests/calibrate/numeric.py).

Usage:
  .venv/bin/python bench/bench_marker_size.py [--source synth|numeric] [--seed 7]
      [--sizes 0.060 0.057 0.054] [--scale 0.5] [--camera-rate 10] [--pivot]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.calibrate.params import CalibrateParams  # noqa: E402
from cutpipe.calibrate.stage import calibrate  # noqa: E402
from cutpipe.core.artifacts import Artifact, ArtifactData, Store  # noqa: E402
from cutpipe.core.config import Config, config_from_dict  # noqa: E402
from cutpipe.core.frames import invert_transform  # noqa: E402

TRUE_M = 0.060


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(mm, deg) of ``T_est`` against ``T_true``."""
    D = invert_transform(np.asarray(T_est)) @ np.asarray(T_true)
    return float(np.linalg.norm(D[:3, 3]) * 1e3), float(
        np.rad2deg(Rotation.from_matrix(D[:3, :3]).magnitude())
    )


def synth(
    store: Store, tmp: Path, seed: int, size: float, args: Any
) -> tuple[Artifact, dict, Config]:
    from cutpipe.ingest.run import run_ingest
    from cutpipe.synth.calibration import CalibrationParams, generate_calibration

    p = CalibrationParams(scale=args.scale, camera_rate_hz=args.camera_rate)
    rec = generate_calibration(tmp, seed=seed, params=p, stem=f"cal_s{seed}")
    truth = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_from_dict(
        {"marker": {"size_m": size}, "tool": {"T_flange_sensor": truth["T_flange_sensor"]}}
    )
    art, _ = run_ingest(store, rec, cfg)
    return art, truth, cfg


def numeric(store: Store, seed: int, size: float, pivot: bool) -> tuple[Artifact, dict, Config]:
    from tests.calibrate.numeric import make_session

    s = make_session(seed=seed, n_poses=16, pnp_size_m=size, pivot=pivot)
    art = store.write(
        ArtifactData("recording", tables=s.tables),
        key=f"{seed:016d}{int(size * 1e6):016d}{int(pivot):032d}",
        params={},
        inputs={},
    )
    truth = {f"T_world_{c}": T for c, T in s.T_world_cam.items()}
    cfg = config_from_dict(
        {"marker": {"size_m": size}, "tool": {"T_flange_sensor": s.T_flange_sensor.tolist()}}
    )
    return art, truth, cfg


def row(name: str, art: Artifact, truth: dict, cfg: Config) -> None:
    out = []
    for mode in ("configured", "estimate"):
        data = calibrate(art, cfg, CalibrateParams(marker_size=mode))
        a = data.arrays["calibration"]
        cams = [c for c in ("cam1", "cam2") if f"T_world_{c}" in a]
        err = np.mean([pose_error(a[f"T_world_{c}"], truth[f"T_world_{c}"]) for c in cams], axis=0)
        out.append((data, a, err))
    (d, a, e0), (_, _, e1) = out
    warned = any(w.startswith("marker side") for w in d.report["warnings"])
    est, se = float(a["marker_size_est_m"]) * 1e3, float(a["marker_size_se_m"]) * 1e3
    print(
        f"| {name} | {cfg.marker.size_m * 1e3:.1f} | {est:.3f} | {est - TRUE_M * 1e3:+.3f} | "
        f"{se:.3g} | {float(a['marker_size_observability']):.3g} | "
        f"{d.report['marker_size']['observable']} | {warned} | {e0[0]:.2f} / {e0[1]:.3f} | "
        f"{e1[0]:.2f} / {e1[1]:.3f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", choices=("synth", "numeric"), default="synth")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--sizes", type=float, nargs="+", default=[0.060, 0.057, 0.054])
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--camera-rate", type=float, default=10.0)
    ap.add_argument("--pivot", action="store_true")
    args = ap.parse_args()
    print(
        "| session | config mm | estimate mm | error mm | se mm | observability | observable "
        "| warned | cam mm / deg (configured) | cam mm / deg (estimate) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes:
            store = Store(Path(tmp) / f"store{size}")
            if args.source == "synth":
                art, truth, cfg = synth(store, Path(tmp) / f"rec{size}", args.seed, size, args)
            else:
                art, truth, cfg = numeric(store, args.seed, size, False)
            row(f"{args.source} seed {args.seed}", art, truth, cfg)
            if args.pivot and args.source == "numeric":
                art, truth, cfg = numeric(store, args.seed, size, True)
                row(f"numeric pivot seed {args.seed}", art, truth, cfg)


if __name__ == "__main__":
    main()
