"""Accuracy of OpenCV's hand-eye closed forms against cutpipe's refined calibration.

For several seeds and 10/15/20/40 static poses: the error (mm, deg) of
``T_world_camK`` (mean over both cameras) and ``T_marker_flange`` against the
truth, for every closed form (``calibrateRobotWorldHandEye``: Shah, Li;
``calibrateHandEye`` in eye-to-hand form: Tsai, Park, Horaud, Andreff,
Daniilidis) and for the joint reprojection refinement; plus the run time of
the calibrate stage (and of ingest when the sessions are rendered).

Sessions:
  ``--source numeric`` (default): corners projected with cv2.projectPoints plus
  0.2 px noise (tests/calibrate/numeric.py), no images.
  ``--source synth``: rendered sessions of ``cutpipe.synth.generate_calibration``,
  ingested (ArUco detection on the images), then calibrated.

Usage:
  .venv/bin/python bench/bench_calibration.py [--source numeric|synth] [--seeds 0 1 2]
      [--poses 10 15 20 40] [--scale 0.5] [--camera-rate 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.calibrate.handeye import CLOSED_FORMS, calibrate_hand_eye  # noqa: E402
from cutpipe.calibrate.inputs import read_session  # noqa: E402
from cutpipe.calibrate.params import CalibrateParams  # noqa: E402
from cutpipe.calibrate.stage import calibrate  # noqa: E402
from cutpipe.calibrate.static import find_static_windows  # noqa: E402
from cutpipe.core.artifacts import Artifact, ArtifactData, Store  # noqa: E402
from cutpipe.core.config import Config, config_from_dict  # noqa: E402
from cutpipe.core.frames import invert_transform  # noqa: E402


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(mm, deg) of ``T_est`` against ``T_true``."""
    if not np.all(np.isfinite(T_est)):
        return float("nan"), float("nan")
    D = invert_transform(np.asarray(T_est)) @ np.asarray(T_true)
    return float(np.linalg.norm(D[:3, 3]) * 1e3), float(
        np.rad2deg(Rotation.from_matrix(D[:3, :3]).magnitude())
    )


def numeric_session(store: Store, seed: int, n: int) -> tuple[Artifact, dict[str, Any], float]:
    from tests.calibrate.numeric import make_session

    s = make_session(seed=seed, n_poses=n, tilt_deg=35.0)
    art = store.write(
        ArtifactData("recording", tables=s.tables), key=f"{seed:032d}{n:032d}", params={}, inputs={}
    )
    truth = {
        "T_world_cam1": s.T_world_cam["cam1"],
        "T_world_cam2": s.T_world_cam["cam2"],
        "T_marker_flange": s.T_marker_flange,
        "T_flange_sensor": s.T_flange_sensor,
        "mass_kg": s.mass_kg,
        "com_sensor_m": s.com_sensor_m,
        "force_bias": s.force_bias,
    }
    return art, truth, 0.0


def synth_session(
    store: Store, seed: int, n: int, scale: float, rate: float, tmp: Path
) -> tuple[Artifact, dict[str, Any], float]:
    from cutpipe.ingest.run import run_ingest
    from cutpipe.synth.calibration import CalibrationParams, generate_calibration

    p = CalibrationParams(n_poses=n, scale=scale, camera_rate_hz=rate, wrench_rate_hz=250.0)
    rec = generate_calibration(tmp, seed=seed, params=p, stem=f"cal_s{seed}_n{n}")
    truth = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_from_dict({"tool": {"T_flange_sensor": truth["T_flange_sensor"]}})
    t0 = time.perf_counter()
    art, _ = run_ingest(store, rec, cfg)
    return art, truth, time.perf_counter() - t0


def evaluate(art: Artifact, truth: dict[str, Any], config: Config) -> dict[str, Any]:
    params = CalibrateParams()
    t0 = time.perf_counter()
    data = calibrate(art, config, params)
    t_cal = time.perf_counter() - t0
    d = read_session(art)
    assert d.flange_t_ns is not None and d.T_world_flange is not None
    wins = [
        w
        for w in find_static_windows(
            d.flange_t_ns, d.T_world_flange, params, d.observations
        ).windows
        if not w.too_short and any(w.n_detections(c) for c in d.observations)
    ]
    he = calibrate_hand_eye(
        wins, {c: (d.cameras[c], d.observations[c]) for c in d.cameras}, config.marker.size_m
    )
    rows: dict[str, tuple[float, float, float, float]] = {}
    for method, per_cam in he.closed_forms.items():
        cam = np.array([pose_error(per_cam[c][0], truth[f"T_world_{c}"]) for c in per_cam])
        mk = np.array([pose_error(per_cam[c][1], truth["T_marker_flange"]) for c in per_cam])
        rows[method] = (*cam.mean(axis=0), *mk.mean(axis=0))
    a = data.arrays["calibration"]
    cam = np.array([pose_error(a[f"T_world_{c}"], truth[f"T_world_{c}"]) for c in he.T_world_cam])
    mk = np.array(pose_error(a["T_marker_flange"], truth["T_marker_flange"]))
    rows["cutpipe_refined"] = (*cam.mean(axis=0), *mk)
    grav = (
        {
            "mass_g": abs(float(a["mass_kg"]) - truth["mass_kg"]) * 1e3,
            "com_mm": float(np.linalg.norm(a["com_sensor_m"] - np.asarray(truth["com_sensor_m"])))
            * 1e3,
            "fbias_n": float(np.max(np.abs(a["force_bias"] - np.asarray(truth["force_bias"])))),
        }
        if "mass_kg" in a
        else {}
    )
    return {
        "rows": rows,
        "t_calibrate_s": t_cal,
        "gravity": grav,
        "reproj": data.report["residuals"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", choices=("numeric", "synth"), default="numeric")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--poses", type=int, nargs="+", default=[10, 15, 20, 40])
    ap.add_argument("--scale", type=float, default=0.5, help="synth image scale (1.0: 1280x720)")
    ap.add_argument("--camera-rate", type=float, default=10.0, help="synth camera rate, Hz")
    ap.add_argument("--json", type=Path, help="also write the raw results here")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_cal_"))
    store = Store(tmp / "store")
    results: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for n in args.poses:
        for seed in args.seeds:
            if args.source == "numeric":
                art, truth, t_ing = numeric_session(store, seed, n)
            else:
                art, truth, t_ing = synth_session(store, seed, n, args.scale, args.camera_rate, tmp)
            cfg = config_from_dict(
                {"tool": {"T_flange_sensor": np.asarray(truth["T_flange_sensor"]).tolist()}}
            )
            r = evaluate(art, truth, cfg)
            r["t_ingest_s"] = t_ing
            results[n].append(r)
            print(
                f"# n={n} seed={seed}: calibrate {r['t_calibrate_s']:.2f} s"
                + (f", ingest {t_ing:.1f} s" if t_ing else "")
                + f", gravity {r['gravity']}",
                file=sys.stderr,
            )
    methods = [*CLOSED_FORMS, "cutpipe_refined"]
    print(f"source: {args.source}, seeds {args.seeds}; mean over seeds (and over both cameras)")
    print(f"{'poses':>5} {'method':<16} {'cam mm':>8} {'cam deg':>8} {'mrk mm':>8} {'mrk deg':>8}")
    for n, rs in results.items():
        for m in methods:
            v = np.nanmean(np.array([r["rows"][m] for r in rs]), axis=0)
            print(f"{n:>5} {m:<16} {v[0]:8.3f} {v[1]:8.4f} {v[2]:8.3f} {v[3]:8.4f}")
        t = np.mean([r["t_calibrate_s"] for r in rs])
        print(f"{n:>5} {'(calibrate time)':<16} {t:8.2f} s")
    if args.json:
        args.json.write_text(
            json.dumps({str(k): v for k, v in results.items()}, indent=1, default=float)
        )


if __name__ == "__main__":
    main()
