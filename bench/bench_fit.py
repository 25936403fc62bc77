"""Benchmark of ``cutpipe fit``: stage time, GMM vs the gmr package, DMP vs movement_primitives.

.venv/bin/python bench/bench_fit.py        # prints one JSON object
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cutpipe.core.artifacts import Store  # noqa: E402
from cutpipe.core.config import Config  # noqa: E402
from cutpipe.learn.dmp import PhaseDMP  # noqa: E402
from cutpipe.learn.gmr import TimeGMM  # noqa: E402
from cutpipe.learn.run import run_fit  # noqa: E402
from cutpipe.learn.summary import summarize  # noqa: E402
from tests.learn.synthetic import aligned_arrays, write_aligned  # noqa: E402


def _timed(fn: Any) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def bench_stage(root: Path, n_demos: int) -> dict[str, Any]:
    art = write_aligned(root / f"in{n_demos}", aligned_arrays(0, n_demos, 166))
    (skill, _), secs = _timed(lambda: run_fit(Store(root / f"out{n_demos}"), art.path, Config()))
    s = summarize(skill)
    return {
        "n_points": n_demos * 166,
        "fit_s": secs,
        **{k: v for k, v in s.items() if k != "warnings"},
    }


def bench_gmm(n_demos: int) -> dict[str, Any]:
    from gmr import GMM

    a = aligned_arrays(0, n_demos, 166)
    t = a["t"]
    z = np.column_stack([a["x"], a["y"], a["z"]]) * 10.0
    xi = np.column_stack([t, z])
    _, ours = _timed(lambda: TimeGMM(10).fit(t, z))
    _, theirs = _timed(
        lambda: GMM(10, random_state=0).from_samples(xi, init_params="kmeans++", n_iter=100)
    )
    with threadpool_limits(limits=1):
        _, theirs_1 = _timed(
            lambda: GMM(10, random_state=0).from_samples(xi, init_params="kmeans++", n_iter=100)
        )
    return {
        "n_points": len(t),
        "cutpipe_s": ours,
        "gmr_default_threads_s": theirs,
        "gmr_1_thread_s": theirs_1,
    }


def bench_dmp(root: Path) -> dict[str, Any]:
    from movement_primitives.dmp import DMP

    with np.load(next((root / "out4").glob("skill-*/skill.npz"))) as npz:
        t, x, q = npz["ref_t"], npz["ref_x"], npz["ref_quat_wxyz"]
    out: dict[str, Any] = {"n_samples": len(t)}
    for nb in (50, 200):
        dmp, fit_s = _timed(lambda nb=nb: PhaseDMP(nb).fit(t, x, q))
        (_, xr, _, _), roll_s = _timed(dmp.rollout)
        mp = DMP(3, execution_time=float(t[-1]), dt=float(t[1] - t[0]), n_weights_per_dim=nb)
        _, mfit_s = _timed(lambda mp=mp: mp.imitate(t, x))
        mp.configure(start_y=x[0], goal_y=x[-1])
        (_, xm), mroll_s = _timed(mp.open_loop)
        out[f"n_basis_{nb}"] = {
            "cutpipe": {
                "fit_s": fit_s,
                "rollout_s": roll_s,
                "rmse_mm": 1e3 * float(np.sqrt(np.mean(np.sum((xr - x) ** 2, 1)))),
            },
            "movement_primitives": {
                "fit_s": mfit_s,
                "rollout_s": mroll_s,
                "rmse_mm": 1e3 * float(np.sqrt(np.mean(np.sum((xm[: len(x)] - x) ** 2, 1)))),
            },
        }
    return out


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        res = {
            "stage_4_demos": bench_stage(root, 4),
            "stage_30_demos": bench_stage(root, 30),
            "gmm_30_demos": bench_gmm(30),
            "dmp": bench_dmp(root),
        }
    sys.stdout.write(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
