"""Benchmark of the variable-impedance skill (Wu & Billard): fit, Tables I-III, Fig. 12, loop rate.

    .venv/bin/python bench/bench_vic.py [SKILL_DIR] [--trials N] [--rate HZ] [--only PARTS]
        [--seds-smooth S]

SKILL_DIR: a skill with a vic.npz (default: the newest in out/store). PARTS: a
comma list of fit, table1, table3, fig12 (default all). Prints

* fit: the SEDS fit time and accuracy per phase (position RMSE, time-free path
  error, velocity RMSE, DTW, convergence) against the DMP fit on the same aligned
  set (time, PE_avg), and both per phase on the same samples, time-indexed and
  time-free; then the same for a fit with ``[vic] seds_smooth_s = S`` (0.2 s);
* table1: the five controllers on two tissue hardnesses (toughness G = 100
  and 200 N/m), N randomised trials each (G ± 10 %, surface ± 1 mm): cut depth
  %, cut length %, peak approach force, success rate; Table II: per-trial peak
  and mean ± std normal force in the cut for ffbvi and the full method;
* table3: the surface 25 mm above, at and 25 mm below the expected height, with
  (ffbvi+dsmod+va) and without VA (ffbvi+dsmod): peak approach force, success;
* fig12: a push mid-approach, as the cut begins and mid-cut: return error (mm), success;
* the loop rate of the torque-level simulation as a real-time factor (target
  >= 20x), against the bare pinocchio dynamics step measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pinocchio as pin  # noqa: E402

from cutpipe.core.artifacts import open_artifact  # noqa: E402
from cutpipe.learn.params import FitParams  # noqa: E402
from cutpipe.learn.stage import fit  # noqa: E402
from cutpipe.sim.params import SimParams  # noqa: E402
from cutpipe.sim.torque_loop import MODES, LoopParams, Push  # noqa: E402
from cutpipe.sim.vic_controller import VIC_CONTROLLERS  # noqa: E402
from cutpipe.sim.vic_setup import Trial, VicSim, run_trial, vic_sim  # noqa: E402
from cutpipe.vic.fit import fit_vic  # noqa: E402
from cutpipe.vic.params import VicParams  # noqa: E402

HARDNESS = (100.0, 200.0)


def bench_fit(skill, smooth_s: float) -> None:  # type: ignore[no-untyped-def]
    aligned = open_artifact(Path(skill.manifest["inputs"]["aligned_set"]["path"]))
    t0 = time.perf_counter()
    dmp = fit(aligned, FitParams())
    t_dmp = time.perf_counter() - t0
    t0 = time.perf_counter()
    _arrays, rep = fit_vic(aligned, VicParams())
    t_vic = time.perf_counter() - t0
    _print_fit(rep, dmp, t_dmp, t_vic)
    _like_for_like(aligned, _arrays)
    if smooth_s > 0:
        print(f"fit with [vic] seds_smooth_s = {smooth_s:g} (Savitzky-Golay velocities):")
        arrays, rep = fit_vic(aligned, VicParams(seds_smooth_s=smooth_s))
        _print_fit(rep, dmp, t_dmp, t_vic)
        print("  (its own samples above; below on the same samples as the default fit)")
        _like_for_like(aligned, arrays)


def _print_fit(rep, dmp, t_dmp, t_vic) -> None:  # type: ignore[no-untyped-def]
    pe = dmp.report["quality"]["pe_avg_m"]
    print(f"fit: DMP skill {t_dmp:.2f} s, PE_avg {pe * 1e3:.2f} mm (the DMP's path error)")
    print(f"fit: VIC skill {t_vic:.2f} s (3 SEDS + IO models); damping: {rep['damping_source']}")
    print("  DS   phase  fit s   pos RMSE mm  path mm  vel RMSE mm/s  DTW mm  converged mm")
    for ds, ph in (("ds2", 1), ("ds1", 2), ("ds3", 3)):
        a = rep["ds_accuracy"][ds]
        print(
            f"  {ds}  {ph}      {a['fit_s']:5.2f}  {a['pos_rmse_m'] * 1e3:10.2f}  "
            f"{a['path_m'] * 1e3:7.2f}  {a['vel_rmse_m_s'] * 1e3:12.2f}  "
            f"{a['dtw_m'] * 1e3:6.1f}  {a['converged_max_m'] * 1e3:10.4f}"
        )
    worst = max(a["pos_rmse_m"] for a in rep["ds_accuracy"].values())
    print(
        f"  target: every pos RMSE <= DMP PE_avg: worst {worst * 1e3:.2f} mm vs {pe * 1e3:.2f} mm"
    )
    print(f"  IO models held-out RMSE: {rep['io_test_rmse']}")


def _like_for_like(aligned, arrays) -> None:  # type: ignore[no-untyped-def]
    """Per phase, on the same samples: the DMP's reference and the SEDS rollouts, both ways.

    Time-indexed: ``|x_ref(t_k) - x_k|`` (the DMP's PE_avg restricted to the phase) and
    ``|rollout(t_k) - x_k|`` (the rollout from the demo's start on its time steps, to the
    demo's own end, or to the model's one attractor as the DMP has one reference).
    Time-free: the distance of each demo sample to the nearest point of the reference /
    of the rollout run to convergence. Mean and RMS of the distances.
    """
    from scipy.spatial import cKDTree

    from cutpipe.learn.demos import demo_set_from_table
    from cutpipe.learn.model import fit_latent_reference
    from cutpipe.vic.demos import phased_demos
    from cutpipe.vic.motion import DS_OF_PHASE, PhaseDS, moving_part

    where = str(aligned.path)
    demos = demo_set_from_table(aligned.table("aligned"), where)
    x_ref = fit_latent_reference(demos, FitParams(), where).reference(demos.t_common)[0]
    ref_tree = cKDTree(x_ref)
    pd = phased_demos(aligned, VicParams().phase_params())
    print("  like for like, per phase on the same samples (mm; mean / RMS of the distances):")
    print("  DS   time-indexed: DMP ref   SEDS own end  SEDS one att | time-free: DMP ref  SEDS")
    for phase, name in DS_OF_PHASE.items():
        a = {k: arrays[f"{name}_{k}"] for k in ("priors", "means", "covariances", "attractor")}
        m = PhaseDS(a["priors"], a["means"], a["covariances"], a["attractor"], np.zeros(0), 0.0)
        e: dict[str, list[np.ndarray]] = {k: [] for k in ("dmp", "own", "one", "dmp_s", "ds_s")}
        for t, x, _v in moving_part(pd, phase):
            dt = float(np.median(np.diff(t)))
            e["dmp"].append(np.linalg.norm(x_ref[np.searchsorted(demos.t_common, t)] - x, axis=1))
            e["own"].append(np.linalg.norm(m.rollout(x[0], dt, len(t) - 1, x[-1]) - x, axis=1))
            e["one"].append(np.linalg.norm(m.rollout(x[0], dt, len(t) - 1) - x, axis=1))
            e["dmp_s"].append(ref_tree.query(x)[0])
            e["ds_s"].append(cKDTree(m.rollout(x[0], dt, 20 * len(t), x[-1])).query(x)[0])
        c = {k: np.concatenate(v) * 1e3 for k, v in e.items()}
        cell = {k: f"{v.mean():5.1f} / {np.sqrt(np.mean(v**2)):5.1f}" for k, v in c.items()}
        print(
            f"  {name}  {cell['dmp']:>24s}  {cell['own']:>12s}  {cell['one']:>12s} | "
            f"{cell['dmp_s']:>18s}  {cell['ds_s']}"
        )


def _trials(sim: VicSim, ctrl: str, g: float, n: int, offset: float, rng, loop):  # type: ignore[no-untyped-def]
    out = []
    for _ in range(n):
        tr = Trial(ctrl, g * rng.uniform(0.9, 1.1), offset + rng.uniform(-0.001, 0.001))
        out.append(run_trial(sim, tr, loop).figures)
    return out


def bench_table1(sim: VicSim, n: int, loop: LoopParams) -> None:
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    rows = {}
    print(f"Table I ({n} trials per controller and hardness)")
    print("  controller        G N/m  depth %  length %  peak approach N  success %")
    for ctrl in VIC_CONTROLLERS:
        for g in HARDNESS:
            figs = _trials(sim, ctrl, g, n, 0.0, rng, loop)
            rows[(ctrl, g)] = figs
            print(
                f"  {ctrl:16s}  {g:5.0f}  {np.mean([f['cut_depth_pct'] for f in figs]):7.1f}"
                f"  {np.mean([f['cut_length_pct'] for f in figs]):8.1f}"
                f"  {max(f['peak_approach_force_n'] for f in figs):15.2f}"
                f"  {100 * np.mean([f['success'] for f in figs]):9.1f}"
                f"   passive {all(f['passive'] for f in figs)}"
            )
    print(f"  Table I took {time.perf_counter() - t0:.0f} s")
    print("Table II (per trial: peak and mean +- std normal force in the cut, N)")
    for ctrl in ("ffbvi+dsmod+va", "ffbvi"):
        for g in HARDNESS:
            for i, f in enumerate(rows[(ctrl, g)]):
                print(
                    f"  {ctrl:16s} G {g:5.0f} trial {i + 1}: peak {f['cut_force_peak_n']:6.2f}"
                    f"  mean {f['cut_force_mean_n']:5.2f} +- {f['cut_force_std_n']:4.2f}"
                    f"  length {f['cut_length_pct']:5.1f} %  depth {f['cut_depth_pct']:5.1f} %"
                )


def bench_table3(sim: VicSim, n: int, loop: LoopParams) -> None:
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    print(f"Table III ({n} trials each): peak approach force, N (fail = no success)")
    for ctrl in ("ffbvi+dsmod+va", "ffbvi+dsmod"):
        at0 = None
        for off, label in ((0.0, "expected"), (0.025, "25 mm higher"), (-0.025, "25 mm lower")):
            figs = _trials(sim, ctrl, HARDNESS[0], n, off, rng, loop)
            peaks = [f["peak_approach_force_n"] if f["success"] else None for f in figs]
            ok = [p for p in peaks if p is not None]
            at0 = (max(ok) if ok else None) if off == 0.0 else at0
            ratio = f"{max(ok) / at0:.2f}x of expected" if ok and at0 else ""
            cells = " ".join("fail" if p is None else f"{p:.2f}" for p in peaks)
            print(f"  {ctrl:16s} {label:13s}: {cells}  {ratio}")
    print(f"  Table III took {time.perf_counter() - t0:.0f} s")


def bench_fig12(sim: VicSim, loop: LoopParams) -> None:
    """A push at the first step in a mode after t (s): mid-approach, as the cut begins, mid-cut.

    Return error: the distance from the point of disturbance to where the return ends
    (the coupled DS's own figure); ``from push`` is the distance from the knife's position
    at the push's onset to the point of disturbance.
    """
    up = np.array([0.0, 0.0, 25.0])
    fine = replace(loop, trace_every=1)
    for mode, t in (("approach", 0.5), ("cut", 0.3), ("cut", 3.3)):
        tr = Trial("ffbvi+dsmod+va", HARDNESS[0], push=Push(mode, t, 0.3, up))
        run = run_trial(sim, tr, fine)
        f = run.figures
        k0 = int(np.argmax((run.t >= t) & (run.mode == MODES.index(mode))))
        ret = np.flatnonzero(run.mode == MODES.index("return"))
        gap = ""
        if ret.size:  # the return's target is the point of disturbance
            k1 = min(int(ret[-1]) + 1, len(run.t) - 1)
            gap = f", resumed {np.linalg.norm(run.x[k1] - run.x[k0]) * 1e3:.2f} mm from the push"
        print(
            f"Fig. 12: push 25 N up for 0.3 s in the {mode} (t >= {t:g} s, at {run.t[k0]:.2f} s): "
            f"disturbances {f['disturbances']}, return error "
            f"{[round(e, 2) for e in f['return_error_mm']]} mm{gap}, success "
            f"{f['success']} ({f['stop_reason'] or 'done'})"
        )


def bench_rate(sim: VicSim, loop: LoopParams) -> None:
    f = run_trial(sim, Trial("ffbvi+dsmod+va", HARDNESS[0]), loop).figures
    m, d = sim.robot.model, sim.robot.data
    q, dq, tau = sim.q0.copy(), np.zeros(sim.robot.nq), np.zeros(sim.robot.nq)
    t0 = time.perf_counter()
    for _ in range(2000):
        pin.computeJointJacobians(m, d, q)
        pin.aba(m, d, q, dq, tau)
    bare = 2000 / (time.perf_counter() - t0)
    rate = f["steps"] / f["wall_s"]
    print(
        f"loop: {rate:.0f} steps/s = {f['real_time_factor']:.2f}x real time at "
        f"{loop.rate_hz:g} Hz (target >= 20x); bare pinocchio step {bare:.0f}/s "
        f"(ratio loop/bare {rate / bare:.3f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("skill", nargs="?", type=Path)
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--only", default="fit,table1,table3,fig12,rate")
    ap.add_argument("--seds-smooth", type=float, default=0.2, help="also fit with it (0: not)")
    a = ap.parse_args()
    skill_dir = a.skill or max(Path("out/store").glob("skill-*"), key=lambda p: p.stat().st_mtime)
    skill = open_artifact(skill_dir, "skill")
    parts = set(a.only.split(","))
    loop = LoopParams(rate_hz=a.rate, t_max_s=25.0)
    if "fit" in parts:
        bench_fit(skill, a.seds_smooth)
    sim = vic_sim(skill, SimParams())
    if "table1" in parts:
        bench_table1(sim, a.trials, loop)
    if "table3" in parts:
        bench_table3(sim, a.trials, loop)
    if "fig12" in parts:
        bench_fig12(sim, loop)
    if "rate" in parts:
        bench_rate(sim, loop)


if __name__ == "__main__":
    main()
