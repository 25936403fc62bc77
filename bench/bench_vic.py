"""Benchmark of the variable-impedance skill (Wu & Billard): fit, Tables I-III, Fig. 12, loop rate.

    .venv/bin/python bench/bench_vic.py [SKILL_DIR] [--trials N] [--rate HZ] [--control HZ]
        [--only PARTS] [--also "KEY=VALUE;..."]

The experiments are those of ``cutpipe simulate --experiments vic``
(:mod:`cutpipe.sim.vic_experiments`), run here with their timings.
SKILL_DIR: a skill with a vic.npz (default: the newest in out/store). PARTS: a
comma list of fit, table1, table3, fig12, rate (default all). Prints

* fit: the SEDS fit time and accuracy per phase (position RMSE, also over the whole
  phase from its start and held until the onset, time-free path
  error, velocity RMSE, DTW, convergence) against the DMP fit on the same aligned
  set (time, PE_avg), and both per phase on the same samples, time-indexed and
  time-free; then the same for a fit with the ``[vic]`` keys of ``--also`` (default
  ``seds_smooth_s=0.2``; ``--also ""``: none), e.g.
  ``"seds_components_per_phase=1,3,3;seds_onset_s=0.2"``;
* table1: the five controllers on two tissue hardnesses (toughness G = 100
  and 200 N/m), N randomised trials each (G ± 10 %, surface ± 1 mm): cut depth
  %, cut length %, peak penetration force, success rate; Table II: per-trial peak
  and mean ± std normal force in the cut for ffbvi and the full method;
* table3: the surface 25 mm above, at and 25 mm below the expected height, with
  (ffbvi+dsmod+va) and without VA (ffbvi+dsmod): peak approach force, success;
* fig12: a push mid-approach, as the cut begins and mid-cut: return error (mm), success;
* rate: the loop rate of the torque-level simulation as a real-time factor
  (target >= 20x), the fast loop (--rate, --control: the torque and the
  controller's rate, default LoopParams') against the reference loop
  (torque_loop_ref, 500 Hz, one rate) and the bare pinocchio dynamics step,
  all measured in the same run, with both loops' cut forces; then the share of
  the fast loop's time in the contact, the controller's plan and the tank.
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
from cutpipe.sim.torque_loop import LoopParams  # noqa: E402
from cutpipe.sim.vic_experiments import plan, run_plan, trial_row  # noqa: E402
from cutpipe.sim.vic_params import VicSimParams  # noqa: E402
from cutpipe.sim.vic_setup import Trial, VicSim, run_trial, vic_sim  # noqa: E402
from cutpipe.sim.vic_tables import fig12, table1, table2, table3  # noqa: E402
from cutpipe.vic.fit import fit_vic  # noqa: E402
from cutpipe.vic.params import VicParams  # noqa: E402

HARDNESS = (100.0, 200.0)


def _vic_keys(text: str) -> dict[str, float | int | str]:
    """``KEY=VALUE;...`` as ``[vic]`` keys of their own types."""
    from dataclasses import fields

    types = {f.name: type(getattr(VicParams(), f.name)) for f in fields(VicParams)}
    out: dict[str, float | int | str] = {}
    for item in filter(None, (p.strip() for p in text.split(";"))):
        key, _, value = item.partition("=")
        out[key.strip()] = types[key.strip()](value.strip())
    return out


def bench_fit(skill, also: dict) -> None:  # type: ignore[no-untyped-def, type-arg]
    aligned = open_artifact(Path(skill.manifest["inputs"]["aligned_set"]["path"]))
    t0 = time.perf_counter()
    dmp = fit(aligned, FitParams())
    t_dmp = time.perf_counter() - t0
    t0 = time.perf_counter()
    _arrays, rep = fit_vic(aligned, VicParams())
    t_vic = time.perf_counter() - t0
    _print_fit(rep, dmp, t_dmp, t_vic)
    _like_for_like(aligned, _arrays)
    if also:
        print("fit with [vic] " + ", ".join(f"{k} = {v}" for k, v in also.items()) + ":")
        arrays, rep = fit_vic(aligned, VicParams(**also))  # type: ignore[arg-type]
        _print_fit(rep, dmp, t_dmp, t_vic)
        print("  (its own samples above; below on the same samples as the default fit)")
        _like_for_like(aligned, arrays)


def _print_fit(rep, dmp, t_dmp, t_vic) -> None:  # type: ignore[no-untyped-def]
    pe = dmp.report["quality"]["pe_avg_m"]
    print(f"fit: DMP skill {t_dmp:.2f} s, PE_avg {pe * 1e3:.2f} mm (the DMP's path error)")
    print(f"fit: VIC skill {t_vic:.2f} s (3 SEDS + IO models); damping: {rep['damping_source']}")
    print(
        "  DS   phase  fit s   pos RMSE mm (start / held)  path mm  aligned mean/RMSE mm  "
        "vel RMSE mm/s  DTW mm  converged mm"
    )
    for ds, ph in (("ds2", 1), ("ds1", 2), ("ds3", 3)):
        a = rep["ds_accuracy"][ds]
        print(
            f"  {ds}  {ph}      {rep['seds_fit_s'][ds]:5.2f}  {a['pos_rmse_m'] * 1e3:10.2f} "
            f"({a['pos_rmse_start_m'] * 1e3:5.1f} / {a['pos_rmse_held_m'] * 1e3:5.1f})  "
            f"{a['path_m'] * 1e3:7.2f}  {a['aligned_mean_m'] * 1e3:10.2f} / "
            f"{a['aligned_rmse_m'] * 1e3:6.2f}  {a['vel_rmse_m_s'] * 1e3:12.2f}  "
            f"{a['dtw_m'] * 1e3:6.1f}  {a['converged_max_m'] * 1e3:10.4f}"
        )
    va = rep["ds_accuracy"]["ds2"]["va_pos_rmse_m"]
    print(
        f"  ds2 as ffbvi+dsmod+va runs it (DS2's direction at the force -> speed GMR's v_d, "
        f"eqs. (9)-(10)): pos RMSE {va * 1e3:.2f} mm"
    )
    worst = max(a["pos_rmse_m"] for a in rep["ds_accuracy"].values())
    worst_al = max(a["aligned_mean_m"] for a in rep["ds_accuracy"].values())
    print(
        f"  target: every pos RMSE <= DMP PE_avg: worst {worst * 1e3:.2f} mm vs {pe * 1e3:.2f} mm"
        f" ({'met' if worst <= pe else 'missed'}); measured as PE_avg (DTW-aligned mean): "
        f"worst {worst_al * 1e3:.2f} mm ({'met' if worst_al <= pe else 'missed'})"
    )
    if rep.get("seds_selected"):
        print(f"  SEDS chosen from the data: {rep['seds_selected']}")
    print(f"  IO models held-out RMSE: {rep['io_test_rmse']}")


def _rows(sim: VicSim, experiment: str, n: int, loop: LoopParams) -> list[dict]:  # type: ignore[type-arg]
    """The trials of one experiment, run as ``cutpipe simulate --experiments`` runs them."""
    trials = plan(VicSimParams(experiments=(experiment,), trials=n, hardness_n_m=HARDNESS))

    def run(trial: Trial, every: int):  # type: ignore[no-untyped-def]
        return run_trial(sim, trial, replace(loop, trace_every=every))

    return [trial_row(pl, r) for pl, r in run_plan(trials, run)]


def _raw_demos(aligned):  # type: ignore[no-untyped-def]
    """The aligned set's input demos as recorded, with their phases on their own axis."""
    from cutpipe.vic.like_for_like import RawDemo
    from cutpipe.vic.phases import PhaseParams, segment_phases

    out = []
    for ref in aligned.manifest["inputs"].values():
        demo = open_artifact(Path(ref["path"]))
        table = demo.table("demo")
        col = {c: table.column(c).to_numpy() for c in ("t", "x", "y", "z", "fx", "fy", "fz")}
        name = str(demo.report.get("name", demo.path.name))
        x = np.column_stack([col["x"], col["y"], col["z"]])
        f = np.column_stack([col["fx"], col["fy"], col["fz"]])
        out.append(RawDemo(name, col["t"], x, segment_phases(col["t"], x, f, PhaseParams(), name)))
    return tuple(out)


def _like_for_like(aligned, arrays) -> None:  # type: ignore[no-untyped-def]
    """Per phase, on the same samples: the DMP's reference and the SEDS rollouts, four ways.

    See :mod:`cutpipe.vic.like_for_like`: time-indexed and DTW-aligned, against the
    aligned demos and against the demos as recorded. Then the time-free error (nearest
    point) and the SEDS to the model's one attractor, as the DMP has one reference.
    """
    from scipy.spatial import cKDTree

    from cutpipe.learn.demos import demo_set_from_table
    from cutpipe.learn.model import fit_latent_reference
    from cutpipe.vic.demos import phased_demos
    from cutpipe.vic.fit import onset_seconds
    from cutpipe.vic.like_for_like import MEASURES, like_for_like
    from cutpipe.vic.motion import DS_OF_PHASE, PhaseDS, moving_part

    where = str(aligned.path)
    demos = demo_set_from_table(aligned.table("aligned"), where)
    x_ref = fit_latent_reference(demos, FitParams(), where).reference(demos.t_common)[0]
    ref_tree = cKDTree(x_ref)
    vp = VicParams()  # the default fit's samples: its onset and velocities
    pd = phased_demos(aligned, vp.phase_params())
    onset = (vp.seds_smooth_s, onset_seconds(pd, vp)[0])
    models = {}
    for phase, name in DS_OF_PHASE.items():
        a = {k: arrays[f"{name}_{k}"] for k in ("priors", "means", "covariances", "attractor")}
        models[phase] = PhaseDS(
            a["priors"], a["means"], a["covariances"], a["attractor"], np.zeros(0), 0.0
        )
    lfl = like_for_like(pd, models, x_ref, _raw_demos(aligned), *onset)
    print("  like for like, per phase on the same samples (mm; mean / RMS of the distances):")
    print("  (time: sample for sample from the phase's motion onset; dtw: each demo sample")
    print("   against the model point DTW matches it to, PE_avg's construction;")
    print("   aligned: the demos warped onto the common axis; raw: the demos as recorded)")
    print("  DS   way           DMP ref          SEDS")
    for name, f in lfl.items():
        for way in MEASURES:
            cells = [
                f"{f[f'{w}_{way}_mean_m'] * 1e3:5.1f} / {f[f'{w}_{way}_rmse_m'] * 1e3:5.1f}"
                for w in ("ref", "seds")
            ]
            print(f"  {name}  {way:12s}  {cells[0]:>13s}  {cells[1]:>13s}")
    print("  DS   time-free (nearest point): DMP ref  SEDS | SEDS to one attractor, time")
    for phase, name in DS_OF_PHASE.items():
        m = models[phase]
        e: dict[str, list[np.ndarray]] = {k: [] for k in ("one", "dmp_s", "ds_s")}
        for t, x, _v in moving_part(pd, phase, *onset):
            dt = float(np.median(np.diff(t)))
            e["one"].append(np.linalg.norm(m.rollout(x[0], dt, len(t) - 1) - x, axis=1))
            e["dmp_s"].append(ref_tree.query(x)[0])
            e["ds_s"].append(cKDTree(m.rollout(x[0], dt, 20 * len(t), x[-1])).query(x)[0])
        c = {k: np.concatenate(v) * 1e3 for k, v in e.items()}
        cell = {k: f"{v.mean():5.1f} / {np.sqrt(np.mean(v**2)):5.1f}" for k, v in c.items()}
        print(f"  {name}  {cell['dmp_s']:>32s}  {cell['ds_s']} | {cell['one']}")


def bench_table1(sim: VicSim, n: int, loop: LoopParams) -> None:
    t0 = time.perf_counter()
    rows = _rows(sim, "vic-table1", n, loop)
    print(f"Table I ({n} trials per controller and hardness)")
    print("  controller        G N/m  depth %  length %  peak approach N  success %")
    for r in table1(rows):
        print(
            f"  {r['controller']:16s}  {r['hardness_n_m']:5.0f}  {r['cut_depth_pct']:7.1f}"
            f"  {r['cut_length_pct']:8.1f}  {r['peak_contact_force_n']:15.2f}"
            f"  {r['success_pct']:9.1f}   passive {r['passive']}"
        )
    print(f"  Table I took {time.perf_counter() - t0:.0f} s")
    print("Table II (per trial: peak and mean +- std normal force in the cut, N)")
    for f in table2(rows):
        print(
            f"  {f['controller']:16s} G {f['hardness_n_m']:5.0f} trial {f['trial']}: peak "
            f"{f['cut_force_peak_n']:6.2f}  mean {f['cut_force_mean_n']:5.2f} +- "
            f"{f['cut_force_std_n']:4.2f}  length {f['cut_length_pct']:5.1f} %  depth "
            f"{f['cut_depth_pct']:5.1f} %"
        )


def bench_table3(sim: VicSim, n: int, loop: LoopParams) -> None:
    t0 = time.perf_counter()
    rows = _rows(sim, "vic-table3", n, loop)
    print(f"Table III ({n} trials each): peak approach force, N (fail = no success)")
    for r in table3(rows):
        cells = " ".join("fail" if p is None else f"{p:.2f}" for p in r["peak_n"])
        ratio = f"{r['ratio']:.2f}x of expected" if r["ratio"] is not None else ""
        print(f"  {r['controller']:16s} {r['offset_m'] * 1e3:+4.0f} mm: {cells}  {ratio}")
    print(f"  Table III took {time.perf_counter() - t0:.0f} s")


def bench_fig12(sim: VicSim, loop: LoopParams) -> None:
    t0 = time.perf_counter()
    for f in fig12(_rows(sim, "vic-fig12", 1, loop)):
        err = f["return_error_max_mm"]
        print(
            f"Fig. 12: push {f['push_force_n']:.0f} N up for {f['push_duration_s']:g} s in the "
            f"{f['push_mode']}: disturbances {f['disturbances']}, return error "
            f"{'-' if err is None else f'{err:.2f}'} mm, success {f['success']} "
            f"({f['stop_reason'] or 'done'})"
        )
    print(f"  Fig. 12 took {time.perf_counter() - t0:.0f} s")


def _timed(cls, name: str, acc: dict[str, float]):  # type: ignore[no-untyped-def]
    fn = getattr(cls, name)

    def wrapped(*a, **k):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = fn(*a, **k)
        acc[name] = acc.get(name, 0.0) + time.perf_counter() - t0
        return out

    return fn, wrapped


def bench_rate(sim: VicSim, loop: LoopParams) -> None:
    """The fast loop against the reference loop (500 Hz, one rate) and bare pinocchio, same run."""
    import cutpipe.sim.vic_setup as vs
    from cutpipe.sim.contact import ContactModel
    from cutpipe.sim.torque_loop import run_torque_loop
    from cutpipe.sim.torque_loop_ref import run_torque_loop_reference
    from cutpipe.sim.vic_controller import VicController

    m, d = sim.robot.model, sim.robot.data
    q, dq, tau = sim.q0.copy(), np.zeros(sim.robot.nq), np.zeros(sim.robot.nq)
    t0 = time.perf_counter()
    for _ in range(5000):
        pin.computeJointJacobians(m, d, q)
        pin.aba(m, d, q, dq, tau)
    bare = 5000 / (time.perf_counter() - t0)
    ref_loop = LoopParams(rate_hz=500.0, t_max_s=loop.t_max_s)
    print(f"loop rate (bare pinocchio computeJointJacobians + aba: {bare:.0f} steps/s)")
    print("  (x real time: sim time over wall time, in brackets over the process's CPU time)")
    print("  G N/m  loop       Hz   steps/s   x real time  vs ref  steps/bare  mean F  peak F  ok")
    for g in HARDNESS:
        figs = {}
        for name, fn, lp in (("reference", run_torque_loop_reference, ref_loop),
                             ("fast", run_torque_loop, loop)):  # fmt: skip
            vs.run_torque_loop = fn
            c0 = time.process_time()
            try:
                f = run_trial(sim, Trial("ffbvi+dsmod+va", g), lp).figures
            finally:
                vs.run_torque_loop = run_torque_loop
            f["rtf_cpu"] = f["sim_time_s"] / (time.process_time() - c0)
            figs[name] = f
            rate = f["steps"] / f["wall_s"]
            speed = f["real_time_factor"] / figs["reference"]["real_time_factor"]
            rtf = f"{f['real_time_factor']:.2f} ({f['rtf_cpu']:.1f})"
            print(
                f"  {g:5.0f}  {name:9s}  {lp.rate_hz:4.0f}  {rate:8.0f}  {rtf:>14s}"
                f"  {speed:6.2f}  {rate / bare:10.3f}  {f['cut_force_mean_n']:6.2f}"
                f"  {f['cut_force_peak_n']:6.2f}  {f['success']}"
            )
        rtf, cpu = figs["fast"]["real_time_factor"], figs["fast"]["rtf_cpu"]
        print(
            f"         target >= 20x real time: {'met' if rtf >= 20 else 'missed'} ({rtf:.1f}x "
            f"wall clock; {cpu:.1f}x of this process's CPU time)"
        )
    # where the fast loop's time goes (the timers add their own overhead)
    acc: dict[str, float] = {}
    saved = [(ContactModel, *_timed(ContactModel, "step", acc)),
             (VicController, *_timed(VicController, "plan", acc)),
             (VicController, *_timed(VicController, "apply", acc))]  # fmt: skip
    for cls, _fn, w in saved:
        setattr(cls, _fn.__name__, w)
    try:
        f = run_trial(sim, Trial("ffbvi+dsmod+va", HARDNESS[0]), loop).figures
    finally:
        for cls, fn, _w in saved:
            setattr(cls, fn.__name__, fn)
    wall = f["wall_s"]
    shares = ", ".join(f"{k} {100 * v / wall:.0f} %" for k, v in acc.items())
    rest = 100 * (1 - sum(acc.values()) / wall)
    print(f"  fast loop's time: {shares}, the rest of the step (pinocchio, solve) {rest:.0f} %")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("skill", nargs="?", type=Path)
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--rate", type=float, default=LoopParams().rate_hz)
    ap.add_argument("--control", type=float, default=LoopParams().control_hz)
    ap.add_argument("--only", default="fit,table1,table3,fig12,rate")
    ap.add_argument("--also", default="seds_smooth_s=0.2", help="[vic] keys of a second fit")
    a = ap.parse_args()
    skill_dir = a.skill or max(Path("out/store").glob("skill-*"), key=lambda p: p.stat().st_mtime)
    skill = open_artifact(skill_dir, "skill")
    parts = set(a.only.split(","))
    loop = LoopParams(rate_hz=a.rate, control_hz=a.control, t_max_s=25.0)
    if "fit" in parts:
        bench_fit(skill, _vic_keys(a.also))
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
