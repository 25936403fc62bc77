"""The constants tuned on the sample, checked on recordings unlike it.

- ``SIGMA_PER_REPROJ`` (align): corner noise per RMS PnP reprojection residual.
  Measured per recording with the true calibration: the corner noise that makes
  the PnP covariances explain the true errors of the detections,
  ``sqrt(mean(e' S_unit^-1 e) / 6)``, over the recording's RMS reprojection
  residual. 1.1 is the value align uses.
- ``gate_chi2`` (align, 30): the share of detections the Kalman gate rejects
  (IPPE flips are rare; a gate that rejects more than ~1 % cuts good data).

One demo per variation (true calibration, default align settings).

Usage: .venv/bin/python bench/bench_constants.py [--scale 0.5]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.align import AlignParams, align_demo  # noqa: E402
from cutpipe.align.measurements import camera_streams  # noqa: E402
from cutpipe.align.stage import SIGMA_PER_REPROJ  # noqa: E402
from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.camera import MarkerSpec  # noqa: E402
from cutpipe.core.config import config_from_dict  # noqa: E402
from cutpipe.core.frames import rotation_from_quat  # noqa: E402
from cutpipe.ingest.run import run_ingest  # noqa: E402
from cutpipe.synth import DemoParams, generate_demos  # noqa: E402
from tests.align.truth import _interp, calibration_from_truth, load_truth  # noqa: E402

VARIATIONS = {
    "sample-like": ({}, None),
    "cam 15 Hz": ({"camera_rate_hz": 15.0}, None),
    "cam 60 Hz": ({"camera_rate_hz": 60.0}, None),
    "marker 45 mm 5x5": ({}, MarkerSpec("DICT_5X5_100", 42, 0.045)),
    "jpeg 60": ({"jpeg_quality": 60}, None),
}


def factor(rec: Path, art, size_m: float) -> dict[str, float]:  # type: ignore[no-untyped-def]
    cal = calibration_from_truth(rec)
    _, tz = load_truth(rec)
    out = {}
    for s in camera_streams(art.table("marker_observations"), art.table("camera_info"),
                            {c: cal[f"T_world_{c}"] for c in ("cam1", "cam2")},
                            cal["T_marker_flange"], size_m):  # fmt: skip
        p_true = _interp(s.t_ns, tz, "traj_x")
        R_true = rotation_from_quat(_interp(s.t_ns, tz, "traj_quat_wxyz"))
        dp = s.T_world_flange[:, :3, 3] - p_true
        from scipy.spatial.transform import Rotation

        dth = (Rotation.from_matrix(s.T_world_flange[:, :3, :3]) * R_true.inv()).as_rotvec()
        e = np.hstack([dp, dth])
        m = np.einsum("ni,nij,nj->n", e, np.linalg.inv(s.cov_unit), e)
        m = m[m < np.quantile(m, 0.99)]  # leave the rare IPPE flips out
        sigma = float(np.sqrt(np.mean(m) / 6.0))
        out[s.camera] = sigma / float(np.sqrt(np.mean(s.reproj_px**2)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=0.5)
    ap.add_argument("--seed", type=int, default=40)
    args = ap.parse_args()
    print(f"SIGMA_PER_REPROJ in align: {SIGMA_PER_REPROJ}; scale {args.scale}")
    print(f"{'variation':18s} {'factor cam1':>11s} {'cam2':>6s}  {'gate rejects':>12s}")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, (kw, marker)) in enumerate(VARIATIONS.items()):
            out = Path(tmp) / f"v{i}"
            dp = replace(DemoParams(scale=args.scale), **kw)
            (rec,) = generate_demos(out, seed=args.seed + i, n_demos=1, params=dp, marker=marker)
            doc = {"ingest": {"workers": 1}}
            if marker is not None:
                doc["marker"] = {"dictionary": marker.dictionary, "id": marker.marker_id,
                                 "size_m": marker.size_m}  # fmt: skip
            cfg = config_from_dict(doc)
            art, _ = run_ingest(Store(out / "store"), rec, cfg)
            f = factor(rec, art, cfg.marker.size_m)
            rep = align_demo(art, calibration_from_truth(rec), cfg, AlignParams()).report
            rej = sum(rep["rejected"].values()) / max(rep["detections"], 1)
            print(f"{name:18s} {f['cam1']:11.2f} {f['cam2']:6.2f}  {rej:11.2%}", flush=True)


if __name__ == "__main__":
    main()
