"""The DMP basis width (``[fit] width_factor``), checked on demos unlike the sample.

The basis of :class:`cutpipe.learn.dmp.PhaseDMP` has ``n_basis`` centres at the
phases of equally spaced times over τ and widths ``h_n = β / (c_{n+1} − c_n)²``:
both are relative to τ and to the spacing of the centres, so nothing in them is
in seconds or in samples of the sample recording. This bench checks that on
generated 2-demo sets of motion durations 1–15 s (τ 1.9–14 s, reference
samples 190–1400 at ``ref_dt_s`` = 0.01 s): the DMP's rollout against the GMR
reference it learned from, RMSE / max (mm), for β = 1.5, 3 (the default) and 6.

Usage: .venv/bin/python bench/bench_dmp_width.py [--seeds 3 4]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.learn.demos import demo_set_from_table  # noqa: E402
from cutpipe.learn.dmp import PhaseDMP  # noqa: E402
from cutpipe.learn.model import fit_latent_reference  # noqa: E402
from cutpipe.learn.params import FitParams  # noqa: E402
from cutpipe.synth.demos import DemoParams  # noqa: E402
from tests.learn.synthetic import aligned_arrays  # noqa: E402

WIDTHS = (1.5, 3.0, 6.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[3, 4])
    args = ap.parse_args()
    p = FitParams()
    print(f"{'seed':>4s} {'tau s':>6s} {'n_ref':>5s}  " + "  ".join(f"{'b=' + str(w):>13s}"
                                                              for w in WIDTHS))  # fmt: skip
    for seed in args.seeds:
        for dur in (1.0, 2.0, 4.0, 7.0, 15.0):
            table = pa.table(aligned_arrays(seed, 2, 200, DemoParams(duration_s=dur)))
            demos = demo_set_from_table(table, "gen")
            model = fit_latent_reference(demos, p, "gen")
            tc = demos.t_common
            n = int(round((tc[-1] - tc[0]) / p.ref_dt_s)) + 1
            t_ref = np.linspace(tc[0], tc[-1], n)
            x_ref, q_ref, _ = model.reference(t_ref)
            cells = []
            for w in WIDTHS:
                dmp = PhaseDMP(p.n_basis, p.stiffness, p.damping, w).fit(t_ref, x_ref, q_ref)
                err = np.linalg.norm(dmp.rollout()[1] - x_ref, axis=1) * 1e3
                cells.append(f"{np.sqrt(np.mean(err**2)):6.3f}/{err.max():6.3f}")
            print(f"{seed:4d} {tc[-1] - tc[0]:6.2f} {n:5d}  " + "  ".join(cells), flush=True)


if __name__ == "__main__":
    main()
