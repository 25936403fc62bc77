"""Cluster runs: the sample batch sequential vs make -j2 vs --scheduler local:2; task
overhead; a model of 100 recordings x 2 cameras x 60 s on 1, 8 and 64 workers.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_cluster.py [--skip-batch]

Every batch run uses a fresh temporary store (the repository's out/ is not touched).
The model's storage and network bandwidths are assumptions (options), printed with it.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PIPES = sorted((ROOT / "pipelines").glob("*.toml"))
CLI = [sys.executable, "-m", "cutpipe.cli.main"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, check=True, capture_output=True, text=True, env=ENV, cwd=ROOT)
    return time.perf_counter() - t0, res.stdout


def batch(tmp: Path, repeat: int) -> list[dict[str, Any]]:
    """The three ways of running every scenario of pipelines/, each on a fresh store.

    With ``repeat`` > 1 the three alternate and each keeps its fastest time (the
    machine is shared: the minimum is the least disturbed).
    """
    stamps = ROOT / "pipelines" / ".stamps"
    cutpipe = " ".join(CLI)
    names = [str(p) for p in PIPES]
    best = {"seq": float("inf"), "make": float("inf"), "cluster": float("inf")}
    rows: list[dict[str, Any]] = []
    for i in range(repeat):
        store = tmp / f"seq{i}"
        seq, rows_i = 0.0, []
        for p in PIPES:
            dt, out = timed([*CLI, "run", str(p), "--out", str(store), "--json", "-q"])
            seq += dt
            rows_i += json.loads(out)["runs"]
        if seq < best["seq"]:
            best["seq"], rows = seq, rows_i
        shutil.rmtree(stamps, ignore_errors=True)
        make = ["make", "-C", "pipelines", "-j2", "all", f"STORE={tmp / f'make{i}'}"]
        best["make"] = min(best["make"], timed([*make, f"CUTPIPE={cutpipe}"])[0])
        shutil.rmtree(stamps, ignore_errors=True)
        cl = [*CLI, "run", *names, "--scheduler", "local:2", "--out", str(tmp / f"cl{i}"), "-q"]
        best["cluster"] = min(best["cluster"], timed(cl)[0])
    seq, mk, cl_s = best["seq"], best["make"], best["cluster"]
    print(
        f"sample batch ({len(PIPES)} scenarios, cold store), this machine "
        f"({os.cpu_count()} cores), best of {repeat}:"
    )
    print(f"  sequential (cutpipe run per file)   {seq:7.1f} s   1.00")
    print(f"  make -C pipelines -j2 all           {mk:7.1f} s   {mk / seq:.2f}")
    print(f"  cutpipe run ... --scheduler local:2 {cl_s:7.1f} s   {cl_s / seq:.2f}  (incl. start)")
    return rows


def overhead(n: int = 400) -> float:
    """Seconds per task on a LocalCluster of 2: n no-op tasks, each on the previous one."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as c,
        Client(c) as client,
    ):
        client.submit(int, 0).result()  # warm
        t0 = time.perf_counter()
        client.gather([client.submit(int, i, pure=False) for i in range(n)])
        fan = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        fut = client.submit(int, 0, pure=False)
        for _ in range(n - 1):
            fut = client.submit(int, fut, pure=False)
        fut.result()
        chain = (time.perf_counter() - t0) / n
    print(
        f"scheduling overhead per task (local:2, no-op): {fan * 1e3:.2f} ms independent, "
        f"{chain * 1e3:.2f} ms in a chain (a dependency each)"
    )
    return fan


def per_frame() -> dict[str, float]:
    """Per frame of a sample demo: reading it from the container, decode + detect, bytes."""
    from cutpipe.core.config import load_config
    from cutpipe.ingest import decode
    from cutpipe.ingest.containers import open_recording
    from cutpipe.ingest.detect_pool import detect_jobs
    from cutpipe.ingest.stage import _camera_models, _present_roles

    path = ROOT / "sample_data" / "demos" / "demo_seed7_00.mcap"
    cfg = load_config(ROOT / "sample_data" / "cutpipe.toml")
    t0 = time.perf_counter()
    with open_recording(path) as rec:
        roles = _present_roles(rec, cfg, path.name)
        cams = _camera_models(rec, cfg, roles, path.name)
        role = {t: r for r, t in roles.items()}
        jobs = [
            decode.image_job_from_msg(
                rec.deserialize(raw, t), rec.topics[t].msgtype, role[t], t, ""
            )
            if role[t] in cams
            else None
            for t, _, raw in rec.raw_messages(list(roles.values()))
        ]
    read = time.perf_counter() - t0
    images = [j for j in jobs if j is not None]
    t0 = time.perf_counter()
    rows = detect_jobs(images, cams, cfg.marker, workers=1)
    detect = time.perf_counter() - t0
    n = len(images)
    img_bytes = sum(len(j.data) for j in images) / n
    print(
        f"per frame (960x540 jpeg, {n} frames of {path.name}): read {read / n * 1e3:.2f} ms "
        f"(container + deserialize, all topics), decode+detect {detect / n * 1e3:.2f} ms, "
        f"{img_bytes / 1e3:.0f} kB image, {path.stat().st_size / n / 1e3:.0f} kB of file"
    )
    assert len(rows) == n
    return {
        "read": read / n,
        "detect": detect / n,
        "file_bytes": path.stat().st_size / n,
        "img_bytes": img_bytes,
        "row_bytes": len(pickle.dumps(rows)) / n,
    }


def stage_costs(rows: list[dict[str, Any]]) -> dict[str, float]:
    """Seconds per calibration, per aligned demo, per fit and per simulation (sequential run)."""
    done = [r for r in rows if not r["skipped"]]

    def mean(stage: str) -> float:
        v = [r["seconds"] for r in done if r["stage"] == stage]
        return sum(v) / max(1, len(v))

    demos_per_scenario = 2  # pipelines/*.toml
    costs = {
        "calibrate": mean("calibrate"),
        "align_demo": mean("align") / demos_per_scenario,
        "fit": mean("fit"),
        "simulate": mean("simulate"),
    }
    print("per stage (sequential run): " + ", ".join(f"{k} {v:.2f} s" for k, v in costs.items()))
    return costs


def model(pf: dict[str, float], st: dict[str, float], task_s: float, args: Any) -> None:
    """Max of the bounds: CPU / W, the critical path, storage, scheduler network and CPU."""
    n_rec, hz, secs, cams = 100, 30.0, 60.0, 2
    per_rec = int(hz * secs * cams)
    frames = n_rec * per_rec
    scen, demos = 10, n_rec // 10
    chunks = frames // 64
    cal_frames = int(38.6 * 10 * cams)  # the sample calibration session
    cpu = (
        frames * (pf["read"] + pf["detect"])
        + st["calibrate"]
        + scen * (demos * st["align_demo"] + st["fit"] + st["simulate"])
    )
    file_b = (frames + cal_frames) * pf["file_bytes"]
    img_b = frames * pf["img_bytes"]
    print(
        f"\nmodel: {n_rec} recordings x {cams} cameras x {secs:.0f} s at {hz:.0f} Hz = "
        f"{frames} frames ({file_b / 1e9:.0f} GB), {scen} scenarios of {demos}, one calibration; "
        f"{chunks} detection tasks"
    )
    print(
        f"  assumed: shared storage {args.storage_gbs} GB/s, scheduler link {args.net_gbs} GB/s, "
        f"lock round trip {args.rtt_ms} ms"
    )
    names = ("cpu/W", "critical", "storage", "sched-net", "sched-cpu", "gather", "locks")
    print(f"  {'workers':>7} " + " ".join(f"{k:>9}" for k in names) + f" {'wall':>8}  bound")
    for w in (1, 8, 64):
        terms = {
            "cpu/W": cpu / w,
            # one recording is read by one task; then calibrate, align 10, fit, simulate
            "critical": max(per_rec, cal_frames) * pf["read"]
            + 64 * pf["detect"]
            + st["calibrate"]
            + demos * st["align_demo"]
            + st["fit"]
            + st["simulate"],
            "storage": file_b / (args.storage_gbs * 1e9),
            # image bytes go reader -> scheduler -> worker (task arguments): twice over its link
            "sched-net": 2 * img_b / (args.net_gbs * 1e9),
            "sched-cpu": (chunks + n_rec + 1 + 3 * scen) * task_s,
            # the rows of each recording gathered by its ingest task (worker to worker)
            "gather": frames * pf["row_bytes"] / (args.net_gbs * 1e9 * min(w, n_rec)),
            # ~6 metadata round trips per artifact lock; per key, so spread over W writers
            "locks": (n_rec * 2 + 1 + 2 * scen) * 6 * args.rtt_ms * 1e-3 / w,
        }
        wall = max(terms.values())
        bound = max(terms, key=lambda k: terms[k])
        cells = " ".join(f"{terms[k]:9.1f}" for k in names)
        print(f"  {w:>7} {cells} {wall:8.0f}  {bound}")
    others = {k: v for k, v in terms.items() if k not in ("cpu/W", "locks")}
    top = max(others, key=lambda k: others[k])
    print(
        f"  (seconds) It stops scaling near {cpu / others[top]:.0f} workers, where cpu/W falls "
        f"to the {top} term ({others[top]:.0f} s); the store's lock is per key and never binds."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--skip-batch", action="store_true", help="model only (stage costs: defaults)")
    ap.add_argument("--repeat", type=int, default=1, help="batch runs of each kind (best kept)")
    ap.add_argument("--storage-gbs", type=float, default=1.0)
    ap.add_argument("--net-gbs", type=float, default=1.25)
    ap.add_argument("--rtt-ms", type=float, default=1.0)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    if args.skip_batch:
        rows: list[dict[str, Any]] = []
    else:
        with tempfile.TemporaryDirectory() as tmp:
            rows = batch(Path(tmp), args.repeat)
    task_s = overhead()
    pf = per_frame()
    st = (
        stage_costs(rows)
        if rows
        else {"calibrate": 1.0, "align_demo": 1.5, "fit": 3.0, "simulate": 12.0}
    )
    model(pf, st, task_s, args)


if __name__ == "__main__":
    main()
