"""GMR-vs-mean of the fit's default against the paper's K = 10 k-means + EM, with fit time.

.venv/bin/python bench/bench_fit_default.py [--store out/store] [--seeds 0 1 2]

Rows: the sample's aligned set (from a store made by ``cutpipe run --out out/store``,
skipped when absent) and generated 30-demo aligned sets (the generator's truth,
exactly aligned; three speed profiles per seed). Columns per setting: K, the mean
distance of the decoded GMR reference to the demos' pointwise mean (mm; target
<= 1 mm) and the time of the latent fit (PCA + GMM search + GMR), s. Settings:

- ``default``: ``components = "auto"``, ``gmm = "slices_em"`` (EM from equal time slices);
- ``slices10``: K = 10, EM from equal time slices (does a better initialisation suffice?);
- ``paper``: K = 10, k-means + EM (the former default);
- ``auto_em``: ``components = "auto"`` with k-means + EM (the former ``--components auto``;
  minutes on a 30-demo set, so only on the sample and the first generated set unless
  ``--all-auto-em``).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import pyarrow as pa

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.core.artifacts import open_artifact  # noqa: E402
from cutpipe.learn.demos import DemoSet, demo_set_from_table  # noqa: E402
from cutpipe.learn.model import fit_latent_reference  # noqa: E402
from cutpipe.learn.params import FitParams  # noqa: E402
from cutpipe.learn.quality import latent_quality  # noqa: E402
from cutpipe.synth.demos import DemoParams  # noqa: E402
from tests.learn.synthetic import aligned_arrays  # noqa: E402

SETTINGS = {
    "default": FitParams(),
    "slices10": FitParams(components=10),
    "paper": FitParams(components="paper"),
    "auto_em": replace(FitParams(), gmm="kmeans_em"),
}
PROFILES = {
    "default": DemoParams(),
    "warp0.9": DemoParams(warp_amplitude=0.9, speed_jitter=0.3),
    "fast4s": DemoParams(warp_amplitude=0.0, duration_s=4.0),
}


def row(name: str, demos: DemoSet, auto_em: bool = True) -> str:
    cells = []
    for key, params in SETTINGS.items():
        if key == "auto_em" and not auto_em:
            cells.append(f"{'-':>17s}")
            continue
        t0 = time.perf_counter()
        model = fit_latent_reference(demos, params, name)
        secs = time.perf_counter() - t0
        err = latent_quality(model, demos)["gmr_vs_mean_m"] * 1e3
        cells.append(f"{model.gmm.n_components:3d} {err:6.3f} {secs:6.2f}")
    return f"{name:22s} " + " | ".join(cells)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", type=Path, default=Path("out/store"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--all-auto-em", action="store_true", help="auto_em on every set (slow)")
    args = ap.parse_args()
    head = " | ".join(f"{n:>17s}" for n in SETTINGS)
    print(f"{'demo set':22s} {head}\n{'':22s} " + " | ".join(["  K     mm      s"] * 4))
    aligned = sorted(args.store.glob("aligned_set-*"))
    if aligned:
        art = open_artifact(aligned[0], "aligned_set")
        demos = demo_set_from_table(art.table("aligned"), str(art.path))
        print(row(f"sample ({demos.n_demos} demos)", demos), flush=True)
    else:
        print(f"(no aligned set in {args.store}: run `cutpipe run --out {args.store}` first)")
    first = True
    for seed in args.seeds:
        for pname, prof in PROFILES.items():
            table = pa.table(aligned_arrays(seed, 30, 166, prof))
            demos = demo_set_from_table(table, "gen")
            print(row(f"seed {seed} x30 {pname}", demos, first or args.all_auto_em), flush=True)
            first = False


if __name__ == "__main__":
    main()
