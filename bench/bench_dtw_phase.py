"""Phase agreement of the DTW alignment against the generator's truth, before and after.

.venv/bin/python bench/bench_dtw_phase.py [--seeds 0 1 2] [--demos 6] [--rendered]

For every seed and speed profile, the demos of one scenario (speeds ±15 % or ±30 %,
time warps |a1| + |a2| <= 0.5 or 0.9, offsets 3–20 mm, tilts 1–4°) are aligned by DTW,
and at each aligned index the spread (max − min over the demos) of the TRUE cut
progress (the generator's template phase, mapped to progress along the 10 cm slice)
is taken; the figure is its median over the slice, as a fraction of the cut length
(target <= 1 %), with its 90th percentile and the median spread of the whole
motion's phase. ``before`` is the former DTW (flange path, unfiltered), ``after``
the default (tool-point path, low-passed), timed in the same run.

Demo tables come from the generator's truth (true pose and wrench on the 50 Hz grid
plus fusion-sized noise, trimmed as the stage trims; seconds per seed). ``--rendered``
instead generates, renders, ingests and fuses the demos with the true calibration,
as ``cutpipe align`` does (minutes per seed).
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
from cutpipe.synth import DemoParams, generate_demos  # noqa: E402
from tests.align.phase import cut_spread, phase_spread, truth_tables  # noqa: E402

Array = np.ndarray
PROFILES = {"default": DemoParams(), "strong": DemoParams(warp_amplitude=0.9, speed_jitter=0.3)}
SETTINGS = {
    "before": {"lowpass_s": 0.0, "tool_point_iterations": 0},
    "after": {},
}


def rendered_tables(seed: int, n: int, params: DemoParams) -> tuple[list, list]:
    """Demo tables of rendered, ingested and fused demos (true calibration), true phases."""
    from cutpipe.core.artifacts import Store
    from cutpipe.core.config import config_from_dict
    from cutpipe.ingest.run import run_ingest
    from tests.align.truth import _phase, calibration_from_truth, load_truth

    series, phases = [], []
    with tempfile.TemporaryDirectory() as tmp:
        recs = generate_demos(Path(tmp), seed=seed, n_demos=n, params=params)
        store, cfg = Store(Path(tmp) / "store"), config_from_dict({"ingest": {"workers": 2}})
        for rec in recs:
            art = run_ingest(store, rec, cfg)[0]
            tab = align_demo(art, calibration_from_truth(rec), cfg, AlignParams()).tables["demo"]
            series.append(_columns(tab, ("t", *POSE, *WRENCH)))
            phases.append(_phase(tab.column("t_ns").to_numpy(), load_truth(rec)[1]))
    return series, phases


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--demos", type=int, default=6)
    ap.add_argument("--rendered", action="store_true", help="render, ingest and fuse (slow)")
    args = ap.parse_args()
    features = AlignParams().dtw_features
    print(f"{'seed profile':18s} {'':6s} {'cut med %':>9s} {'cut p90 %':>9s} "
          f"{'phase med %':>11s} {'DTW s':>6s}  tool point m")  # fmt: skip
    summary: dict[str, list[float]] = {k: [] for k in SETTINGS}
    times: dict[str, float] = {k: 0.0 for k in SETTINGS}
    for seed in args.seeds:
        for pname, prof in PROFILES.items():
            if args.rendered:
                series, phases = rendered_tables(seed, args.demos, prof)
            else:
                series, phases = truth_tables(seed, args.demos, prof)
            for name, kw in SETTINGS.items():
                t0 = time.perf_counter()
                res = dtw_align(series, features, **kw)  # type: ignore[arg-type]
                secs = time.perf_counter() - t0
                times[name] += secs
                cut = cut_spread(res.j_of_i, phases, res.reference)
                ph = phase_spread(res.j_of_i, phases, res.reference)
                summary[name].append(float(np.median(cut)))
                print(f"{seed:<4d} {pname:13s} {name:6s} {100 * np.median(cut):9.2f} "
                      f"{100 * np.percentile(cut, 90):9.2f} {100 * np.median(ph):11.2f} "
                      f"{secs:6.2f}  {np.round(res.tool_point, 3)}", flush=True)  # fmt: skip
    print()
    for name, vals in summary.items():
        print(f"{name:6s}: median cut-progress spread, mean over sets {100 * np.mean(vals):.2f} % "
              f"(worst {100 * np.max(vals):.2f} %), DTW {times[name]:.1f} s")  # fmt: skip
    print(f"after/before: spread {np.mean(summary['after']) / np.mean(summary['before']):.2f}, "
          f"DTW time {times['after'] / times['before']:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
