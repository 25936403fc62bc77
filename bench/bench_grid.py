"""Recordings unlike the sample: calibrate -> align -> fit at default settings, against the truth.

One row per variation of the generator (hold length, stamp reordering and
duplicates, drops and jitter, camera clock offsets, sensor rates, another
marker, streams that start late). Each variation is one scene: a calibration
session and ``--demos`` demos sharing its clock offsets, ingested,
calibrated, aligned and fitted with default settings. Columns (errors against
the generator's truth; the targets of issues 3-5 in brackets):

- ``cam mm/deg``: worst camera T_world_camK [0.5 mm / 0.03 deg];
- ``mk mm/deg``: T_marker_flange [0.3 mm / 0.05 deg];
- ``g``, ``CoM``, ``bias``: mass (g) [2], centre of mass (mm) [1], force bias (N) [0.03];
- ``dt ms``: worst camera clock offset error [2 ms];
- ``fused mm/deg``: fused flange pose RMSE, mean over the demos [0.3 mm / 0.1 deg];
- ``F N``, ``T Nm``: compensated wrench RMSE [0.1 N / 0.01 N*m];
- ``dtw``: median DTW correspondence error, samples [2];
- ``gmr mm``: the skill's GMR reference against the demos' pointwise mean [1 mm];
- ``dmp mm``: the skill's DMP rollout against the demos' pointwise mean, mean distance
  (the skill as a robot would play it: GMR loss plus DMP loss) [no target of its own];
- ``gate %``: the share of marker detections the Kalman gate (``gate_chi2``) rejected
  (IPPE flips are rare: a gate that rejects more than ~1 % cuts good data).

A variation cutpipe refuses prints the refusal instead. Then the time-offset
recovery table (calibration sessions with cam1 = +d, cam2 = -d) and the fused
pose error of one demo with a 30 ms offset left uncorrected against corrected.

Usage:
  .venv/bin/python bench/bench_grid.py [--scale 1.0] [--demos 3] [--only NAME ...]
      [--keep DIR]  # keep each row's recordings and store in DIR/v<row> (else a temp dir)
      [--before]   # also calibrate with the fixed settings of before (0.5 s, 0.1 s trim,
                   # 2 mm/s, no time offsets) on the same recordings
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cutpipe.align.run import run_align  # noqa: E402
from cutpipe.align.stage import align_demo  # noqa: E402
from cutpipe.calibrate.run import run_calibrate  # noqa: E402
from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.camera import MarkerSpec  # noqa: E402
from cutpipe.core.config import Config, config_from_dict  # noqa: E402
from cutpipe.core.errors import CutpipeError  # noqa: E402
from cutpipe.ingest.run import run_ingest  # noqa: E402
from cutpipe.learn.demos import demo_set_from_table  # noqa: E402
from cutpipe.learn.run import run_fit  # noqa: E402
from cutpipe.learn.skill import load_skill  # noqa: E402
from cutpipe.synth import (  # noqa: E402
    CalibrationParams,
    DemoParams,
    generate_calibration,
    generate_demos,  # noqa: E402
)
from cutpipe.synth.timing import TimingParams  # noqa: E402
from tests.align.truth import (  # noqa: E402
    correspondence_error,
    table_pose_rmse,
    wrench_rmse,
)
from tests.calibrate.conftest import pose_error  # noqa: E402

LEGACY = {
    "min_static_s": 0.5,
    "trim_s": 0.1,
    "max_speed_m_s": 0.002,
    "max_angular_speed_deg_s": 0.5,
    "speed_window_s": 0.1,
    "max_time_offset_s": 0.0,
}


@dataclass(frozen=True)
class Variation:
    name: str
    cal: dict[str, Any] = field(default_factory=dict)
    demo: dict[str, Any] = field(default_factory=dict)
    timing: TimingParams = TimingParams()
    marker: MarkerSpec | None = None


GRID = (
    Variation("sample-like"),
    Variation("holds 0.3 s", cal={"dwell_s": 0.3}),
    Variation("holds 0.5 s", cal={"dwell_s": 0.5}),
    Variation("holds 3 s", cal={"dwell_s": 3.0, "n_poses": 12}),
    Variation(
        "reorder 2%+dup 1%", timing=TimingParams(reorder_fraction=0.02, duplicate_fraction=0.01)
    ),
    Variation("drop 5%+jitter 20%", timing=TimingParams(drop_fraction=0.05, jitter=0.2)),
    Variation("offset +30/-20 ms", timing=TimingParams(camera_offset_s=(0.03, -0.02))),
    Variation("offset -50/+50 ms", timing=TimingParams(camera_offset_s=(-0.05, 0.05))),
    Variation(
        "cam 15 Hz, F/T 100 Hz",
        cal={"camera_rate_hz": 15.0, "wrench_rate_hz": 100.0},
        demo={"camera_rate_hz": 15.0, "wrench_rate_hz": 100.0},
    ),
    Variation(
        "cam 60 Hz", cal={"camera_rate_hz": 60.0, "n_poses": 15}, demo={"camera_rate_hz": 60.0}
    ),
    Variation("marker 45 mm 5x5", marker=MarkerSpec("DICT_5X5_100", 42, 0.045)),
    Variation("late starts", timing=TimingParams(wrench_late_s=0.3, cameras_late_s=0.2)),
    Variation(
        "everything",
        cal={"dwell_s": 0.5},
        timing=TimingParams(
            camera_offset_s=(0.025, -0.04),
            jitter=0.2,
            drop_fraction=0.03,
            reorder_fraction=0.01,
            duplicate_fraction=0.005,
            wrench_late_s=0.2,
        ),  # fmt: skip
    ),
)


def config_for(truth: dict[str, Any], marker: MarkerSpec | None, legacy: bool) -> Config:
    doc: dict[str, Any] = {"tool": {"T_flange_sensor": truth["T_flange_sensor"]}}
    if marker is not None:
        doc["marker"] = {"dictionary": marker.dictionary, "id": marker.marker_id,
                         "size_m": marker.size_m}  # fmt: skip
    if legacy:
        doc["calibrate"] = LEGACY
    return config_from_dict(doc)


def calibration_errors(cal: dict[str, np.ndarray], truth: dict[str, Any]) -> dict[str, float]:
    cams = [pose_error(cal[f"T_world_{c}"], truth[f"T_world_{c}"]) for c in ("cam1", "cam2")]
    mk = pose_error(cal["T_marker_flange"], truth["T_marker_flange"])
    offs = truth.get("camera_offset_s", [0.0, 0.0])
    dt = [abs(float(cal.get(f"time_offset_s_cam{k + 1}", 0.0)) - offs[k]) * 1e3 for k in range(2)]
    return {
        "cam_mm": max(c[0] for c in cams), "cam_deg": max(c[1] for c in cams),
        "mk_mm": mk[0], "mk_deg": mk[1],
        "mass_g": abs(float(cal["mass_kg"]) - truth["mass_kg"]) * 1e3,
        "com_mm": float(np.linalg.norm(cal["com_sensor_m"] - truth["com_sensor_m"])) * 1e3,
        "bias_n": float(np.linalg.norm(cal["force_bias"] - truth["force_bias"])),
        "dt_ms": max(dt),
    }  # fmt: skip


def run_variation(
    v: Variation, out: Path, seed: int, scale: float, n_demos: int, legacy: bool
) -> str:
    cp = replace(CalibrationParams(scale=scale), **v.cal)
    dp = replace(DemoParams(scale=scale), **v.demo)
    cal_rec = generate_calibration(out, seed=seed, params=cp, timing=v.timing, marker=v.marker)
    demos = generate_demos(
        out, seed=seed, n_demos=n_demos, params=dp, timing=v.timing, marker=v.marker
    )
    truth = json.loads(cal_rec.with_name(cal_rec.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_for(truth, v.marker, False)
    store = Store(out / "store")
    before = ""
    if legacy:
        try:
            old, _ = run_calibrate(store, cal_rec, config_for(truth, v.marker, True))
            e = calibration_errors(old.arrays("calibration"), truth)
            before = (
                f"\n{'':4s}before: cam {e['cam_mm']:.2f} mm {e['cam_deg']:.3f} deg, marker "
                f"{e['mk_mm']:.2f} mm, mass {e['mass_g']:.2f} g, offset error {e['dt_ms']:.1f} ms"
            )
        except CutpipeError as err:
            before = f"\n{'':4s}before: refused: {err}"
    try:
        cal_art, _ = run_calibrate(store, cal_rec, cfg)
        cal = cal_art.arrays("calibration")
        e = calibration_errors(cal, truth)
        demo_arts, aligned = run_align(store, demos, cal_art.path, cfg)
        skill, _ = run_fit(store, aligned.path, cfg)
    except CutpipeError as err:
        return f"{v.name:22s} refused: {err}{before}"
    fused = [table_pose_rmse(a.table("demo"), r) for a, r in zip(demo_arts, demos, strict=True)]
    wr = [wrench_rmse(a.table("demo"), r) for a, r in zip(demo_arts, demos, strict=True)]
    dtw = dtw_median(demo_arts, aligned, demos)
    gmr = skill.report["quality"]["gmr_vs_mean_m"] * 1e3
    dmp = dmp_vs_mean_mm(skill, aligned)
    det = sum(a.report["detections"] for a in demo_arts)
    gate = 100.0 * sum(sum(a.report["rejected"].values()) for a in demo_arts) / max(det, 1)
    return (
        f"{v.name:22s} {e['cam_mm']:5.2f} {e['cam_deg']:6.3f}  {e['mk_mm']:5.2f} {e['mk_deg']:6.3f}"
        f"  {e['mass_g']:5.2f} {e['com_mm']:5.2f} {e['bias_n']:6.3f}  {e['dt_ms']:5.2f}"
        f"  {np.mean([f[0] for f in fused]):5.3f} {np.mean([f[1] for f in fused]):6.3f}"
        f"  {np.mean([w[0] for w in wr]):6.3f} {np.mean([w[1] for w in wr]):7.4f}"
        f"  {dtw:5.2f}  {gmr:6.3f} {dmp:6.3f}  {gate:5.2f}{before}"
    )


def dmp_vs_mean_mm(skill: Any, aligned: Any) -> float:
    """Mean distance (mm) of the skill's DMP rollout to the aligned demos' pointwise mean."""
    demos = demo_set_from_table(aligned.table("aligned"), str(aligned.path))
    roll = load_skill(skill).rollout()
    tc = demos.t_common - demos.t_common[0]
    x = np.column_stack([np.interp(tc, roll.t, roll.x_world[:, j]) for j in range(3)])
    return float(np.mean(np.linalg.norm(x - demos.x_world.mean(axis=0), axis=-1))) * 1e3


def dtw_median(demo_arts: list[Any], aligned: Any, recs: list[Path]) -> float:
    """Median DTW correspondence error (samples) of the aligned set against the truth."""
    ref = aligned.report["reference"]
    names = aligned.report["demos"]
    paths = aligned.table("paths")
    k_ref = names.index(ref)
    t_ref = demo_arts[k_ref].table("demo").column("t_ns").to_numpy()
    errs = []
    for k, name in enumerate(names):
        if k == k_ref:
            continue
        sel = np.asarray(paths.column("demo").to_pylist()) == name
        i = paths.column("i").to_numpy()[sel]
        j = paths.column("j").to_numpy()[sel].astype(float)
        j_of_i = np.array([j[i == ii].mean() for ii in range(len(t_ref))])
        t_k = demo_arts[k].table("demo").column("t_ns").to_numpy()
        errs.append(correspondence_error(t_ref, recs[k_ref], t_k, recs[k], j_of_i))
    return float(np.median(np.concatenate(errs))) if errs else float("nan")


def offset_table(out: Path, scale: float) -> list[str]:
    """Offset recovery on calibration sessions with cam1 = +d, cam2 = -d."""
    rows = ["offset recovery (calibration sessions, cam1 = +d, cam2 = -d):",
            "   d ms   cam1 est ms  err    cam2 est ms  err"]  # fmt: skip
    for k, d in enumerate((0.0, 0.01, 0.03, 0.05)):
        cp = CalibrationParams(scale=scale, n_poses=12, dwell_s=0.6)
        tm = TimingParams(camera_offset_s=(d, -d))
        rec = generate_calibration(out, seed=20 + k, params=cp, timing=tm, stem=f"off{k}")
        truth = json.loads(rec.with_name(rec.name.split(".")[0] + ".truth.json").read_text())
        store = Store(out / "store")
        try:
            art, _ = run_calibrate(store, rec, config_for(truth, None, False))
        except CutpipeError as err:
            rows.append(f"  {d * 1e3:5.1f}  refused: {err}")
            continue
        a = art.arrays("calibration")
        e1, e2 = float(a["time_offset_s_cam1"]) * 1e3, float(a["time_offset_s_cam2"]) * 1e3
        rows.append(f"  {d * 1e3:5.1f}   {e1:8.3f}  {e1 - d * 1e3:6.3f}   {e2:8.3f}  "
                    f"{e2 + d * 1e3:6.3f}")  # fmt: skip
    return rows


def uncorrected(out: Path, scale: float) -> list[str]:
    """Fused pose error of demos with a 30 ms camera offset, corrected and not."""
    tm = TimingParams(camera_offset_s=(0.03, 0.03))
    cp = CalibrationParams(scale=scale)
    cal_rec = generate_calibration(out, seed=31, params=cp, timing=tm)
    demos = generate_demos(out, seed=31, n_demos=2, params=DemoParams(scale=scale), timing=tm)
    truth = json.loads(cal_rec.with_name(cal_rec.name.split(".")[0] + ".truth.json").read_text())
    cfg = config_for(truth, None, False)
    store = Store(out / "store")
    cal_art, _ = run_calibrate(store, cal_rec, cfg)
    cal = dict(cal_art.arrays("calibration"))
    zero = {**cal, "time_offset_s_cam1": np.array(0.0), "time_offset_s_cam2": np.array(0.0)}
    from cutpipe.align.params import align_params

    rows = ["30 ms camera offset (both cameras), fused pose RMSE mm / deg:"]
    for rec in demos:
        art, _ = run_ingest(store, rec, cfg)
        good = table_pose_rmse(align_demo(art, cal, cfg, align_params(cfg)).tables["demo"], rec)
        bad = table_pose_rmse(align_demo(art, zero, cfg, align_params(cfg)).tables["demo"], rec)
        rows.append(f"  {rec.stem}: corrected {good[0]:.3f} / {good[1]:.3f}, "
                    f"uncorrected {bad[0]:.3f} / {bad[1]:.3f}")  # fmt: skip
    return rows


HEADER = (
    f"{'variation':22s} {'cam mm/deg':>12s}  {'mk mm/deg':>12s}  {'g':>5s} {'CoM':>5s} "
    f"{'bias':>6s}  {'dt ms':>5s}  {'fused mm/deg':>12s}  {'F N':>6s} {'T Nm':>7s}  "
    f"{'dtw':>5s}  {'gmr mm':>6s} {'dmp mm':>6s}  {'gate%':>5s}"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--demos", type=int, default=3)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--only", nargs="*", help="variation names (substrings)")
    ap.add_argument(
        "--before", dest="legacy", action="store_true",
        help="also calibrate with the fixed static-window settings of before (no offsets)",
    )  # fmt: skip
    ap.add_argument("--no-grid", action="store_true")
    ap.add_argument("--no-offsets", action="store_true")
    ap.add_argument("--keep", type=Path, help="write the recordings and stores here (kept)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) if args.keep is None else args.keep
        if not args.no_grid:
            print(HEADER, flush=True)
            for i, v in enumerate(GRID):
                if args.only and not any(s in v.name for s in args.only):
                    continue
                t0 = time.perf_counter()
                row = run_variation(v, root / f"v{i}", args.seed + i, args.scale, args.demos,
                                    args.legacy)  # fmt: skip
                print(f"{row}   ({time.perf_counter() - t0:.0f} s)", flush=True)
        if not args.no_offsets:
            for line in offset_table(root / "off", args.scale):
                print(line, flush=True)
            for line in uncorrected(root / "unc", args.scale):
                print(line, flush=True)


if __name__ == "__main__":
    main()
