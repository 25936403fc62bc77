"""One key, one skill: the fit and its simulated outcome across BLAS kernels, thread counts and
a 1e-12 relative perturbation of the demos.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_kernels.py [--store out/store]
        [--kernels Haswell,Zen,Sandybridge,Nehalem] [--threads 1,2,4] [--code DIR]

The aligned sets are written once, in this process: the sample's (``--store``, the newest
``aligned_set-*`` that ``make run`` wrote) and three generated sets unlike it
(``tests/learn/synthetic.py``: seed 7 at defaults, seed 2 with speed jitter 0.3, seed 3 at
10 mm depth), and each again with every sample multiplied by
``1 + 1e-12 · N(0, 1)``. Each variant (``OPENBLAS_CORETYPE`` × ``OPENBLAS_NUM_THREADS``, and the
perturbed sets under the machine's own kernel) fits every set in a fresh process (``--code``
puts another checkout first on its path: the same bench on older code) and simulates it
(:data:`TRIALS`, :func:`cutpipe.sim.vic_setup.run_trial`). A kernel this CPU cannot run
(SkylakeX without AVX-512) is reported and skipped.

Printed per variant against the reference (the machine's kernel, 1 thread, the sets as
written): the largest difference of the DMP rollout and the GMR reference (m), of the SEDS
velocity field on the demos' samples (m/s) and its rollouts (m), of the GPR's damping on its
training inputs (relative), whether the skill's content hash is the same, and over the
trials: outcomes that differ (success), and the largest relative difference of steps, cut
length and depth.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: (name, seed, DemoParams overrides) of the generated sets
GENERATED: tuple[tuple[str, int, dict[str, float]], ...] = (
    ("gen7", 7, {}),
    ("gen2-jitter", 2, {"speed_jitter": 0.3}),
    ("gen3-depth10mm", 3, {"depth_m": 0.01}),
)
#: (controller, G N/m, surface offset m): Table I's cells at the expected height, Table III's
#: two heights with VA
TRIALS = (
    ("ffbvi+dsmod+va", 100.0, 0.0),
    ("ffbvi+dsmod+va", 200.0, 0.0),
    ("ffbvi+dsmod+va", 200.0, -0.025),
    ("ffbvi+dsmod+va", 200.0, 0.025),
    ("fixed-impedance", 200.0, 0.0),
)


def _write_sets(out: Path, store: Path | None) -> dict[str, str]:
    """Every set (and its perturbed twin) as an aligned_set folder under ``out``."""
    import pyarrow as pa

    from cutpipe.core.artifacts import ArtifactData, InputRef, Store, open_artifact
    from cutpipe.synth.demos import DemoParams
    from tests.learn.synthetic import aligned_arrays, write_aligned

    sets: dict[str, str] = {}
    if store is not None:
        found = sorted(store.glob("aligned_set-*"), key=lambda p: p.stat().st_mtime)
        if found:
            sets["sample"] = str(found[-1])
    for name, seed, over in GENERATED:
        art = write_aligned(out / name, aligned_arrays(seed, 3, 300, DemoParams(**over)))  # type: ignore[arg-type]
        sets[name] = str(art.path)
    rng = np.random.default_rng(0)
    for name, path in list(sets.items()):
        art = open_artifact(Path(path), "aligned_set")
        table = art.table("aligned")
        cols = {}
        for f in table.schema:
            col = table.column(f.name).to_numpy()
            if f.name not in ("demo", "k") and np.issubdtype(col.dtype, np.floating):
                col = col * (1.0 + 1e-12 * rng.standard_normal(col.shape))
            cols[f.name] = col
        data = ArtifactData(
            "aligned_set",
            tables={
                **{t.name: art.table(t.name) for t in art.spec.tables if art.has_table(t.name)},
                "aligned": pa.table(cols, schema=table.schema),
            },
            report=art.report,
        )
        refs = {"source": InputRef(path, art.content_hash)}
        twin, _ = Store(out / f"{name}+1e-12").run(
            "aligned_set", {"p": 1e-12}, refs, lambda d=data: d
        )
        sets[f"{name}+1e-12"] = str(twin.path)
    return sets


def _worker(sets: dict[str, str], out: Path) -> None:
    """Fit and simulate every set in this process's environment; write ``out``/result.json."""
    import warnings

    warnings.simplefilter("ignore")
    from cutpipe.core.artifacts import Store, open_artifact
    from cutpipe.core.config import Config
    from cutpipe.learn.run import run_fit
    from cutpipe.sim.params import SimParams
    from cutpipe.sim.torque_loop import LoopParams
    from cutpipe.sim.vic_setup import Trial, run_trial, vic_sim
    from cutpipe.skill_runtime import load, load_vic, rollout
    from cutpipe.vic.demos import phased_demos
    from cutpipe.vic.params import VicParams

    result: dict[str, Any] = {}
    for name, path in sets.items():
        store = Store(out / name)
        skill, _ = run_fit(store, Path(path), Config())
        arrays: dict[str, np.ndarray] = {}
        s = load(skill.path)
        _t, x, _q, _s, _w = rollout(s)
        arrays["dmp_x"] = x
        arrays["gmr_x"] = skill.arrays("skill")["ref_x"]
        vic = load_vic(skill.path)
        if vic is not None:
            from cutpipe.vic.motion import PhaseDS

            v = skill.arrays("vic")
            pd = phased_demos(open_artifact(Path(path)), VicParams().phase_params())
            for phase, ds in ((1, "ds2"), (2, "ds1"), (3, "ds3")):
                m = PhaseDS(
                    v[f"{ds}_priors"], v[f"{ds}_means"], v[f"{ds}_covariances"],
                    v[f"{ds}_attractor"], np.zeros((1, 3, 3)), 0.0,
                )  # fmt: skip
                pts = np.concatenate([xs for _t, xs, _w in pd.segment(phase) if len(xs)])
                arrays[f"{ds}_f"] = m.velocity(pts)
                t0, x0, _ = next(iter(pd.segment(phase)))
                arrays[f"{ds}_roll"] = m.rollout(x0[0], float(np.median(np.diff(t0))), len(t0) - 1)
            arrays.update({k: v[k] for k in v if k.startswith("gpr_")})
        np.savez(out / f"{name}.npz", **arrays)
        trials = []
        if vic is not None:
            sim = vic_sim(skill, SimParams())
            for c, g, off in TRIALS:
                f = run_trial(sim, Trial(c, g, off), LoopParams()).figures
                trials.append(
                    {
                        "trial": f"{c} G={g:.0f} {off * 1e3:+.0f}mm",
                        "success": bool(f["success"]),
                        "steps": int(f["steps"]),
                        "cut_length_pct": float(f["cut_length_pct"]),
                        "cut_depth_pct": float(f["cut_depth_pct"]),
                    }
                )
        result[name] = {
            "key": skill.path.name,
            "content_hash": skill.content_hash,
            "trials": trials,
        }
    (out / "result.json").write_text(json.dumps(result, indent=1))


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-12)


def _compare(ref: Path, other: Path, name: str, twin: str | None = None) -> dict[str, Any]:
    a = np.load(ref / f"{name}.npz")
    b = np.load(other / f"{twin or name}.npz")
    ra = json.loads((ref / "result.json").read_text())[name]
    rb = json.loads((other / "result.json").read_text())[twin or name]

    def diff(keys: list[str]) -> float:
        ks = [k for k in keys if k in a.files]
        if any(a[k].shape != b[k].shape for k in ks):
            return float("inf")  # other phases: other samples
        return max((float(np.max(np.abs(a[k] - b[k]))) for k in ks), default=float("nan"))

    flips = sum(
        x["success"] != y["success"] for x, y in zip(ra["trials"], rb["trials"], strict=True)
    )
    spread = max(
        (
            _rel(y[k], x[k])
            for x, y in zip(ra["trials"], rb["trials"], strict=True)
            for k in ("steps", "cut_length_pct", "cut_depth_pct")
        ),
        default=0.0,
    )
    return {
        "dmp_m": diff(["dmp_x"]),
        "gmr_m": diff(["gmr_x"]),
        "seds_f_m_s": diff([f"{d}_f" for d in ("ds1", "ds2", "ds3")]),
        "seds_roll_m": diff([f"{d}_roll" for d in ("ds1", "ds2", "ds3")]),
        "gpr_rel": max(
            (
                float(np.max(np.abs(a[k] - b[k]))) / max(float(np.max(np.abs(a[k]))), 1e-300)
                for k in a.files
                if k.startswith("gpr_") and a[k].size
            ),
            default=float("nan"),
        ),
        "same_hash": ra["content_hash"] == rb["content_hash"],
        "flips": flips,
        "trials": len(ra["trials"]),
        "spread": spread,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", type=Path, default=ROOT / "out" / "store")
    ap.add_argument("--kernels", default="Zen,Sandybridge,Nehalem,SkylakeX")
    ap.add_argument("--threads", default="1,2,4")
    ap.add_argument("--code", type=Path, default=ROOT, help="the checkout the workers run")
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--sets", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        _worker(json.loads(a.sets.read_text()), a.worker)
        return
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        sets = _write_sets(root / "sets", a.store if a.store.is_dir() else None)
        plain = {k: v for k, v in sets.items() if not k.endswith("+1e-12")}
        (root / "plain.json").write_text(json.dumps(plain))
        (root / "all.json").write_text(json.dumps(sets))
        env0 = {k: v for k, v in os.environ.items() if not k.startswith("OPENBLAS")}
        env0["PYTHONPATH"] = os.pathsep.join([str(a.code.resolve()), str(ROOT)])
        variants = [("reference", {}, "all.json")]
        variants += [
            (f"{k} x1", {"OPENBLAS_CORETYPE": k}, "plain.json") for k in a.kernels.split(",")
        ]
        variants += [
            (f"threads {t}", {"OPENBLAS_NUM_THREADS": t}, "plain.json")
            for t in a.threads.split(",")
            if t != "1"
        ]
        done = []
        for label, extra, which in variants:
            out = root / label.replace(" ", "_")
            out.mkdir()
            env = {**env0, "OPENBLAS_NUM_THREADS": "1", **extra}
            proc = subprocess.run(
                [sys.executable, __file__, "--worker", str(out), "--sets", str(root / which)],
                env=env, capture_output=True, text=True, check=False,
            )  # fmt: skip
            if proc.returncode != 0:
                why = (
                    "illegal instruction: this CPU cannot run it"
                    if proc.returncode == -4
                    else (proc.stderr.strip().splitlines() or ["?"])[-1]
                )
                print(f"{label}: skipped ({why})")
                continue
            done.append((label, out))
        ref = done[0][1]
        print(
            f"{'variant':16s} {'set':22s} {'DMP m':>8s} {'GMR m':>8s} {'SEDS f m/s':>10s} "
            f"{'SEDS x m':>9s} {'GPR rel':>8s} hash  flips  spread %"
        )
        rows = [(label, out, n, n) for label, out in done[1:] for n in plain]
        rows += [("perturbed 1e-12", ref, n, f"{n}+1e-12") for n in plain]
        worst = 0.0
        flips = 0
        for label, out, n, twin in rows:
            c = _compare(ref, out, n, twin)
            worst, flips = max(worst, c["spread"]), flips + c["flips"]
            print(
                f"{label:16s} {n:22s} {c['dmp_m']:8.1e} {c['gmr_m']:8.1e} {c['seds_f_m_s']:10.1e} "
                f"{c['seds_roll_m']:9.1e} {c['gpr_rel']:8.1e} "
                f"{'same' if c['same_hash'] else 'diff':4s}"
                f"  {c['flips']}/{c['trials']}  {100 * c['spread']:7.3f}"
            )
        print(
            f"outcomes that differ from the reference: {flips}; largest spread {100 * worst:.3f} %"
        )


if __name__ == "__main__":
    main()
