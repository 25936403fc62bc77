"""The full method on skills unlike the sample: the generator's variations, one trial per cell.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_vic_variations.py [--only NAME,...] [--jobs N]
        [--vic "KEY=VALUE;..."]

Each skill is fitted with ``Config()`` from ``aligned_arrays(seed, 3, 300, DemoParams(...))``
of ``tests/learn/synthetic.py`` (with the ``[vic]`` keys of ``--vic``, as ``bench_vic.py --also``
takes them; default none) (the sets of docs/variable-impedance.md §6, *Still fragile*,
and the synthetic seeds 6 and 7 of ``tests/vic/test_torque_loop.py``), then one trial of
``ffbvi+dsmod+va`` at G = 100 and 200 N/m, surface 0 mm, as
``run_trial(vic_sim(skill), Trial("ffbvi+dsmod+va", G, 0.0))``. Prints per set and G: ok or
the stop reason, cut length and depth %, simulated time, passive; then the count.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from bench_vic import _vic_keys

from cutpipe.synth.demos import DemoParams

#: (name, seed, DemoParams overrides)
SETS: tuple[tuple[str, int, dict[str, float]], ...] = (
    ("7: duration_s=5", 7, {"duration_s": 5.0}),
    ("7: duration_s=10", 7, {"duration_s": 10.0}),
    ("6: duration_s=10", 6, {"duration_s": 10.0}),
    ("0: duration_s=10", 0, {"duration_s": 10.0}),
    ("7: warp_amplitude=0.8", 7, {"warp_amplitude": 0.8}),
    ("3: depth_m=0.01", 3, {"depth_m": 0.01}),
    ("2: speed_jitter=0.3", 2, {"speed_jitter": 0.3}),
    ("9: duration_s=10", 9, {"duration_s": 10.0}),
    ("11: pitch_deg=3", 11, {"pitch_deg": 3.0}),
    ("6: defaults", 6, {}),
    ("7: defaults", 7, {}),
)
TOUGHNESS = (100.0, 200.0)


def run_set(name: str, vic: str = "") -> list[str]:
    """The rows of one set (fit, then one trial per G)."""
    from cutpipe.core.artifacts import Store
    from cutpipe.core.config import Config
    from cutpipe.learn.run import run_fit
    from cutpipe.sim.params import SimParams
    from cutpipe.sim.torque_loop import LoopParams
    from cutpipe.sim.vic_setup import Trial, run_trial, vic_sim
    from tests.learn.synthetic import aligned_arrays, write_aligned

    _, seed, over = next(s for s in SETS if s[0] == name)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        aligned = write_aligned(root, aligned_arrays(seed, 3, 300, DemoParams(**over)))  # type: ignore[arg-type]
        skill, _ = run_fit(Store(root), aligned.path, Config(stages={"vic": _vic_keys(vic)}))
        sim = vic_sim(skill, SimParams())
        for g in TOUGHNESS:
            t0 = time.perf_counter()
            f = run_trial(sim, Trial("ffbvi+dsmod+va", g, 0.0), LoopParams()).figures
            verdict = "ok" if f["success"] else f"FAIL {f['stop_reason']}"
            rows.append(
                f"{name:24s} G={g:5.0f}  {verdict:28s} length {f['cut_length_pct']:5.1f} % "
                f"depth {f['cut_depth_pct']:5.1f} %  sim {f['sim_time_s']:5.1f} s  "
                f"passive {f['passive']}  ({time.perf_counter() - t0:.1f} s)"
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma list of set names (default all)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--vic", default="", help="[vic] keys of the fit, KEY=VALUE;...")
    a = ap.parse_args()
    names = [s[0] for s in SETS]
    if a.only:
        names = [n for n in names if n.split(":")[0] in a.only.split(",") or n in a.only]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        results = list(ex.map(run_set, names, [a.vic] * len(names)))
    rows = [r for rs in results for r in rs]
    print("\n".join(rows))
    ok = sum("  ok " in r for r in rows)
    print(f"{ok} of {len(rows)} cells cut through ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
