"""SEDS accuracy against the DMP's PE_avg on the sample and on the generator's variations.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_seds_accuracy.py [ALIGNED_SET ...]
        [--vic "KEY=VALUE;..." ...] [--jobs N]

Sets: the aligned sets given (e.g. the sample's ``out/store/aligned_set-*``), then the 11
sets of ``bench_vic_variations.SETS`` (``aligned_arrays(seed, 3, 300, DemoParams(...))``).
Per set, the DMP is fitted (``FitParams()``, its PE_avg) and the variable-impedance skill
in the same run with the default ``VicParams()`` (baseline) and with the keys of each
``--vic`` (default ``seds_select=data`` and ``seds_select=cv``). Prints per set and DS:
``pos_rmse_m`` (from the onset the fit trims to), ``pos_rmse_start_m`` (from the untrimmed
phase start) and ``pos_rmse_held_m`` (the rollout held at the start until the onset),
``converged_max_m`` (target ≤ 1 mm), fit time, the K and onset used; then per fit the
count of sets whose every ``pos_rmse_m`` ≤ PE_avg.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

DS = ("ds2", "ds1", "ds3")


def _fit_rows(aligned, label: str, vic: list[str]) -> tuple[list[str], list[bool]]:  # type: ignore[no-untyped-def]
    from bench_vic import _vic_keys

    from cutpipe.learn.params import FitParams
    from cutpipe.learn.stage import fit
    from cutpipe.vic.fit import fit_vic
    from cutpipe.vic.params import VicParams

    pe = fit(aligned, FitParams()).report["quality"]["pe_avg_m"]
    rows, met = [f"{label}  PE_avg {pe * 1e3:.2f} mm"], []
    fits = [("default", VicParams())] + [(v, VicParams(**_vic_keys(v))) for v in vic]  # type: ignore[arg-type]
    for name, params in fits:
        t0 = time.perf_counter()
        _arrays, rep = fit_vic(aligned, params)
        t = time.perf_counter() - t0
        acc = rep["ds_accuracy"]
        sel = rep.get("seds_selected")
        how = (
            f"K {sel['components']} onset {sel['onset_s']:.3f} s "
            f"(tremor {sel['tremor_hz'][0]:.1f}-{sel['tremor_hz'][1]:.1f} Hz)"
            if sel
            else f"K {params.components()} onset {rep['seds_onset']['onset_s']:.3f} s "
            f"({rep['seds_onset']['how']})"
        )
        ok = all(acc[d]["pos_rmse_m"] <= pe for d in DS)
        conv = max(acc[d]["converged_max_m"] for d in DS)
        met.append(ok and conv <= 1e-3)
        rows.append(
            f"  {name or 'default'}: {how}, fit {t:.1f} s, {'MET' if met[-1] else 'missed'}"
        )
        for d in DS:
            a = acc[d]
            rows.append(
                f"    {d}  pos {a['pos_rmse_m'] * 1e3:6.2f}"
                f"  from start {a['pos_rmse_start_m'] * 1e3:6.2f}"
                f"  held {a['pos_rmse_held_m'] * 1e3:6.2f}"
                f"  aligned {a['aligned_mean_m'] * 1e3:5.2f}"
                f"  converged {a['converged_max_m'] * 1e3:.4f}  fit {rep['seds_fit_s'][d]:.2f} s"
                f"  {'<=' if a['pos_rmse_m'] <= pe else '> '} PE_avg"
            )
    return rows, met


def run_one(which: str, vic: list[str]) -> tuple[list[str], list[bool]]:
    from bench_vic_variations import SETS

    from cutpipe.core.artifacts import open_artifact
    from cutpipe.synth.demos import DemoParams
    from tests.learn.synthetic import aligned_arrays, write_aligned

    if not which.startswith("set:"):
        return _fit_rows(open_artifact(Path(which)), f"sample {Path(which).name}", vic)
    name, seed, over = next(s for s in SETS if s[0] == which[4:])
    with tempfile.TemporaryDirectory() as tmp:
        aligned = write_aligned(Path(tmp), aligned_arrays(seed, 3, 300, DemoParams(**over)))  # type: ignore[arg-type]
        return _fit_rows(aligned, f"set {name}", vic)


def main() -> None:
    from bench_vic_variations import SETS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("aligned", nargs="*")
    ap.add_argument("--vic", action="append", help="[vic] keys of a fit, KEY=VALUE;...")
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    vic = a.vic or ["seds_select=data", "seds_select=cv"]
    names = [str(Path(p).resolve()) for p in a.aligned] + [f"set:{s[0]}" for s in SETS]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        results = list(ex.map(run_one, names, [vic] * len(names)))
    for rows, _ in results:
        print("\n".join(rows))
    for i, label in enumerate(["default", *vic]):
        n = sum(m[i] for _, m in results)
        print(f"{label}: {n} of {len(results)} sets meet pos_rmse_m <= PE_avg and converge <= 1 mm")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
