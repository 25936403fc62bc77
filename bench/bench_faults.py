"""Fault injection: random SIGKILLs of ingest, fit and run; mutated recordings per container.

Part 1 (kills): ``--kills`` times, one of ``cutpipe ingest``, ``fit`` and
``run`` (on small generated recordings) is started in its own process group
and SIGKILLed (the main process only, as the OOM killer or a closed terminal
does) after a random delay. Then: live processes left in its group
(*orphans*), artifact folders that do not open (*corrupt*), artifacts made
before the kill that are gone (*lost*), ``.tmp-*`` folders left once the store
is opened again (*leftovers*). Target: 0 in each.

Part 2 (fuzz): ``--mutations`` mutated copies of one small demo per container
(MCAP ROS 2, ROS 1 bag, ROS 2 sqlite3 bag): random byte flips, a truncation or
a zeroed range. Each is ingested (in-process, 20 s alarm) and classified:

- ``refused``: one-line IngestError;
- ``equal``: every table equal to the clean ingest;
- ``counted``: different, and every difference is counted in the report
  (rows dropped as implausible, images corrupt/undecodable, chunks lost);
- ``traceback``: any other exception; ``hang``: the alarm;
- ``silent``: a value differs from the clean ingest without a count. Its
  worst deviation is printed in robust standard deviations of the stream's
  sample-to-sample change (a flip in a float's low mantissa bits, or in a
  JPEG's entropy-coded data, gives a valid value no container without a
  checksum can tell from the true one).

Part 3 (targets) and part 4 (tampers): bench/faults_targets.py. Part 3 runs every
writing command (``run`` with and without ``--scheduler``) against 13 output targets
(new, a user's file, folder, ``.``, links, inside an artifact, the store's ``.locks``)
and counts user files replaced, artifacts broken, tracebacks and links followed;
part 4 edits one manifest field (or one value, consistently rehashed) and counts
the tampers not refused; the robot loader must raise SkillError only.

Usage: .venv/bin/python bench/bench_faults.py [--kills N] [--mutations N] [--seed S]
       [--no-targets] [--no-tampers] [--export-kills N]

Part 5: ``--export-kills`` times, ``cutpipe export lerobot`` is SIGKILLed while its
temporary folder exists; then one export runs to the end: nothing may be left.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.faults_targets import COMMANDS, TARGETS, print_matrix, print_tampers  # noqa: E402
from cutpipe.core.artifacts import Store, open_artifact  # noqa: E402
from cutpipe.core.config import Config, IngestParams  # noqa: E402
from cutpipe.core.errors import ArtifactError, CutpipeError  # noqa: E402
from cutpipe.ingest.stage import ingest_recording  # noqa: E402
from cutpipe.synth import DemoParams, generate_demos  # noqa: E402

FUZZ_DEMO = DemoParams(
    duration_s=2.0, pad_s=0.3, camera_rate_hz=2.0, wrench_rate_hz=200.0, scale=0.3
)
CONTAINERS = {"mcap": "mcap", "bag1": "bag1", "bag2-sqlite3": "bag2"}


def group(pgid: int) -> list[int]:
    """Live (not zombie) processes of a process group, from /proc."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                pids.append(int(d.name))
    return pids


def store_state(root: Path) -> tuple[set[str], int]:
    """(names of artifacts that open, folders that do not)."""
    ok, bad = set(), 0
    if root.is_dir():
        for p in root.iterdir():
            if p.is_dir() and not p.name.startswith("."):
                try:
                    open_artifact(p)
                    ok.add(p.name)
                except ArtifactError:
                    bad += 1
    return ok, bad


def base(work: Path) -> tuple[Path, Path]:
    """The small recordings and their complete store (built once): (pipeline file, store)."""
    from tests.viz.small import write_recordings

    store = work / "rec" / "store"
    pipe = work / "rec" / "pipeline.toml"
    if not store.is_dir():
        pipe = write_recordings(work / "rec")
        env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
        cli = [sys.executable, "-m", "cutpipe.cli.main", "run", str(pipe)]
        subprocess.run(cli, env=env, check=True, capture_output=True)
    return pipe, store


def kills(n: int, rng: random.Random, work: Path) -> dict[str, int]:
    pipe, store = base(work)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
    cli = [sys.executable, "-m", "cutpipe.cli.main"]
    aligned = next(p for p in store.iterdir() if p.name.startswith("aligned_set-"))
    demo = next((work / "rec" / "demos").glob("*.mcap"))
    cfg = work / "rec" / "cutpipe.toml"
    totals = {"kills": 0, "orphans": 0, "corrupt": 0, "lost": 0, "leftovers": 0}
    for k in range(n):
        what = ("ingest", "fit", "run")[k % 3]
        target = work / f"store{k}"
        if what == "run":
            shutil.copytree(store, target)  # a half-done store: kill while it completes
            for p in target.iterdir():
                if p.name.startswith(("skill-", "simulation-")):
                    shutil.rmtree(p)
            args = [*cli, "run", str(pipe), "--out", str(target)]
        elif what == "fit":
            args = [*cli, "fit", str(aligned), "--out", str(target), "-q", "--components", "4"]
        else:
            cfg2 = work / "ingest.toml"
            cfg2.write_text(cfg.read_text().replace("workers = 1", "workers = 2"))
            args = [*cli, "ingest", str(demo), "--out", str(target), "-c", str(cfg2), "-q"]
        before, _ = store_state(target)
        proc = subprocess.Popen(
            args,
            env=env,
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        time.sleep(rng.uniform(1.0, 8.0))
        with contextlib.suppress(ProcessLookupError):
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 10
        while group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = group(proc.pid)
        for pid in left:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        Store(target)  # opening sweeps the dead writer's temporary folder
        after, bad = store_state(target)
        tmps = (
            [p for p in target.iterdir() if p.name.startswith(".tmp-")] if target.is_dir() else []
        )
        totals["kills"] += 1
        totals["orphans"] += len(left)
        totals["corrupt"] += bad
        totals["lost"] += len(before - after)
        totals["leftovers"] += len(tmps)
        print(
            f"  kill {k + 1:2d} {what:6s}: {len(left)} orphans, {bad} corrupt, "
            f"{len(before - after)} lost, {len(tmps)} leftovers",
            flush=True,
        )
    return totals


def mutate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    b = bytearray(data)
    kind = rng.choice(("flip", "flip", "truncate", "zero"))
    if kind == "flip":
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
    elif kind == "truncate":
        b = b[: rng.randrange(len(b))]
    else:
        i = rng.randrange(len(b))
        n = rng.randint(1, 256)
        b[i : i + n] = bytes(len(b[i : i + n]))
    return kind, bytes(b)


def _timeout(signum: int, frame: Any) -> None:
    raise TimeoutError


def compare(clean: Any, got: Any) -> tuple[str, float]:
    """Classify an accepted ingest against the clean one; worst silent deviation in sigmas."""
    counted = 0
    rep = got.report
    for key in ("wrench", "flange_pose"):
        counted += sum(rep.get(key, {}).get("dropped", {}).values())
    for cam, c in rep.get("cameras", {}).items():
        base = clean.report.get("cameras", {}).get(cam, {})
        counted += (c["corrupt"] + c["undecodable"]) - (
            base.get("corrupt", 0) + base.get("undecodable", 0)
        )
    counted += int("recovered" in rep)
    worst, silent = 0.0, False
    lost = set(clean.tables) - set(got.tables)
    named = all(any(t in w for w in rep.get("warnings", [])) for t in lost)
    if lost and named:  # a stream gone, and the warnings say which (a damaged topic record)
        counted += 1
    if set(got.tables) != set(clean.tables):
        return ("counted" if counted and named else "silent"), float("inf")
    # A camera whose topic the warnings name as gone: its rows are a counted loss.
    gone = [c for c in ("cam1", "cam2") if any(w.startswith(f"{c}: ") for w in rep["warnings"])]
    counted += len(gone)
    equal = True
    for name, t in clean.tables.items():
        ct, gt = t.to_pandas(), got.tables[name].to_pandas()
        if gone and "camera" in ct.columns:
            ct = ct[~ct["camera"].isin(gone)].reset_index(drop=True)
            if ct.equals(gt):
                equal = False
                continue
        with contextlib.suppress(ValueError, TypeError):
            if ct.equals(gt):  # NaN in the same places counts as equal
                continue
        equal = False
        if name in ("camera_info",):
            silent = True
            worst = float("inf")
            continue
        if name == "marker_observations":
            m = ct.merge(gt, on=["t_ns", "camera"], suffixes=("", "_g"))
            same = m["status"] == m["status_g"]
            m = m[same & (m["status"] == "ok")]
            for c in ("reproj_px",):
                d = np.abs(m[c] - m[f"{c}_g"]).to_numpy()
                if np.any(d > 1e-9):
                    silent = True
                    worst = max(worst, float(np.nanmax(d)))  # px
            continue
        m = ct.merge(gt, on="t_ns", suffixes=("", "_g"))
        for c in ct.columns:
            if c in ("t_ns", "frame_id", "name") or f"{c}_g" not in m:
                continue
            a, b = m[c].to_numpy(), m[f"{c}_g"].to_numpy()
            if a.dtype == object:
                if any(not np.array_equal(x, y) for x, y in zip(a, b, strict=True)):
                    silent = True
                continue
            diff = np.abs(a - b)
            if np.any(diff > 0):
                dd = np.diff(a)
                sigma = 1.4826 * np.median(np.abs(dd - np.median(dd))) or 1e-12
                silent = True
                worst = max(worst, float(diff.max() / sigma))
        if len(gt) < len(ct) and not counted:
            silent = True
    if equal:
        return "equal", 0.0
    if silent:
        return "silent", worst
    return ("counted" if counted else "silent"), worst


def fuzz(n: int, rng: random.Random, work: Path) -> dict[str, dict[str, Any]]:
    cfg = replace(Config(), ingest=IngestParams(workers=1))
    results: dict[str, dict[str, Any]] = {}
    signal.signal(signal.SIGALRM, _timeout)
    for name, fmt in CONTAINERS.items():
        src = generate_demos(work / f"fuzz-{name}", seed=5, fmt=fmt, n_demos=1, params=FUZZ_DEMO)[0]
        clean = ingest_recording(src, cfg)
        target_file = src if src.is_file() else next(src.glob("*.db3"))
        data = target_file.read_bytes()
        counts = dict.fromkeys(("refused", "equal", "counted", "traceback", "hang", "silent"), 0)
        worst: list[float] = []
        examples: list[str] = []
        for _ in range(n):
            kind, mutated = mutate(data, rng)
            target_file.write_bytes(mutated)
            signal.alarm(20)
            try:
                got = ingest_recording(src, cfg)
                cls, dev = compare(clean, got)
                if cls == "silent":
                    worst.append(dev)
            except CutpipeError:
                cls = "refused"
            except TimeoutError:
                cls = "hang"
            except Exception as err:  # noqa: BLE001 - what the bench counts
                cls = "traceback"
                if len(examples) < 3:
                    examples.append(f"{kind}: {err!r}"[:160])
            finally:
                signal.alarm(0)
            counts[cls] += 1
        target_file.write_bytes(data)
        results[name] = {**counts, "silent_worst": worst, "tracebacks": examples}
        print(f"  {name:13s} " + " ".join(f"{k}={v}" for k, v in counts.items()), flush=True)
    return results


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=6, help="random SIGKILLs (default 6)")
    ap.add_argument("--mutations", type=int, default=200, help="per container (default 200)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-targets", action="store_true", help="skip part 3 (output targets)")
    ap.add_argument("--no-tampers", action="store_true", help="skip part 4 (tampers)")
    ap.add_argument("--export-kills", type=int, default=10, help="part 5 (default 10)")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory(prefix="cutpipe-faults-") as tmp:
        work = Path(tmp)
        t0 = time.perf_counter()
        print(f"part 1: {args.kills} random SIGKILLs of ingest / fit / run", flush=True)
        k = kills(args.kills, rng, work) if args.kills else {}
        print(f"part 2: {args.mutations} mutated recordings per container", flush=True)
        f = fuzz(args.mutations, rng, work)
        matrix, tampered, runtime, ek = {}, {}, {}, {}
        if not args.no_targets or not args.no_tampers or args.export_kills:
            from bench.faults_targets import export_kills, runtime_corpus, tampers, target_matrix

            pipe, store = base(work)
            rec = next((work / "rec" / "demos").glob("*.mcap"))
            if not args.no_targets:
                print(f"part 3: {len(COMMANDS)} commands x {len(TARGETS)} output targets")
                matrix = target_matrix(store, pipe, rec, work / "targets")
            if not args.no_tampers:
                print("part 4: manifest-field and value tampers; the robot loader's corpus")
                tampered = tampers(store, pipe, work / "tampers")
                runtime = runtime_corpus(store, work / "runtime")
            if args.export_kills:
                print(f"part 5: {args.export_kills} SIGKILLs of export lerobot, then an export")
                ek = export_kills(args.export_kills, store, work / "export-kills", args.seed)
        print(f"\n({time.perf_counter() - t0:.0f} s)")
    print("\nkills      orphans  corrupt  lost  leftovers   (target: 0 0 0 0)")
    if k:
        print(
            f"{k['kills']:5d}      {k['orphans']:7d}  {k['corrupt']:7d}  {k['lost']:4d}  "
            f"{k['leftovers']:9d}"
        )
    print("\ncontainer      refused  equal  counted  traceback  hang  silent   (target: 0 0 0)")
    for name, r in f.items():
        print(
            f"{name:13s}  {r['refused']:7d}  {r['equal']:5d}  {r['counted']:7d}  "
            f"{r['traceback']:9d}  {r['hang']:4d}  {r['silent']:6d}"
        )
    for name, r in f.items():
        if r["silent_worst"]:
            w = np.array(r["silent_worst"])
            print(
                f"{name}: silent deviations, robust sigmas (px for markers): median "
                f"{np.median(w):.3g}, max {w.max():.3g}"
            )
        for e in r["tracebacks"]:
            print(f"{name}: traceback example: {e}")
    if matrix:
        print_matrix(matrix)
    if tampered or runtime:
        print_tampers(tampered, runtime)
    if ek:
        print(
            f"\nexport lerobot: {ek['kills']} SIGKILLs, {ek['left']} left temporaries, "
            f"{ek['leftovers']} left after the next export (target: 0)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
