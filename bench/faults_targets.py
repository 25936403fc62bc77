"""Parts 3 and 4 of bench_faults.py: the output-target matrix and the manifest-field tampers.

Part 3 runs every writing command (``run`` with and without ``--scheduler``)
against every target a clumsy user or an attacker might name, in-process
through ``cutpipe.cli.main.main``, each on a fresh copy of a complete store and
of a folder of the user's own files and links. Each cell is classified:

- ``w`` written (exit 0), ``r`` refused (exit 1, one line), and the failures:
- ``X`` a user's file or folder replaced, changed or removed;
- ``B`` an artifact broken (does not open, or its folder gained or lost a file);
- ``L`` a link followed (something written where a link points);
- ``T`` a traceback (or an error of more than one line, or another exit code).

Part 4 tampers with one field of a manifest (or one value of a consistent
artifact) and runs a command that reads it; each case must be refused in one
line (``refused``); ``undetected`` (exit 0) and ``traceback`` are failures. The
robot-side loader gets the tamper corpus of tests/safety/test_runtime_errors.py
and must raise ``SkillError`` only.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cutpipe.core.artifacts import open_artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.npz import npz_bytes

COMMANDS = (
    "ingest", "calibrate", "align", "fit", "simulate", "rollout", "view", "report", "export",
    "synth", "run", "run --stamp", "run -S", "run -S --stamp",
)  # fmt: skip
TARGETS = (
    "new", "user file", "RRF file", "JSON list", "PAR1 file", "user folder", ".",
    "dangling link", "link to file", "link to folder", "in artifact", "artifact", ".locks/x",
)  # fmt: skip
FAILURES = {"X": "user files replaced", "B": "artifacts broken", "T": "tracebacks",
            "L": "links followed"}  # fmt: skip


def cli(args: list[Any], cwd: Path | None = None) -> tuple[int, str]:
    """Run the CLI in-process: (exit code, stderr); -1 and the traceback on an escape."""
    from cutpipe.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    sys.argv = ["cutpipe", *map(str, args)]
    code = 0
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException:  # noqa: BLE001 - what the bench counts
        code, _ = -1, err.write(traceback.format_exc())
    finally:
        os.chdir(old)
    return code, err.getvalue()


def _tree(root: Path) -> dict[str, str]:
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_symlink():
            out[p.relative_to(root).as_posix()] = "-> " + os.readlink(p)
        elif p.is_file():
            out[p.relative_to(root).as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _artifacts(store: Path) -> dict[str, dict[str, str]]:
    return {p.name: _tree(p) for p in sorted(store.iterdir()) if p.is_dir() and p.name[0] != "."}


def _user_files(cell: Path) -> None:
    (cell / "mine.txt").write_text("my notes\n")
    (cell / "notes.rrd").write_text("RRF is what I call my notes\n")
    (cell / "list.json").write_text("[1, 2, 3]\n")
    (cell / "data.parquet").write_bytes(b"PAR1 my own table")
    for d in ("myfolder", "here"):
        (cell / d).mkdir()
        (cell / d / "keep.txt").write_text("keep\n")
    (cell / "dangling").symlink_to(cell / "nowhere")
    (cell / "link-file").symlink_to(cell / "mine.txt")
    (cell / "link-dir").symlink_to(cell / "myfolder")


def _target(cell: Path, store: Path, name: str, suffix: str) -> tuple[Path | str, Path | None]:
    """(the path to give, the working folder) of a target."""
    skill = next(store.glob("skill-*"))
    return {
        "new": (cell / f"new{suffix}", None),
        "user file": (cell / "mine.txt", None),
        "RRF file": (cell / "notes.rrd", None),
        "JSON list": (cell / "list.json", None),
        "PAR1 file": (cell / "data.parquet", None),
        "user folder": (cell / "myfolder", None),
        ".": (".", cell / "here"),
        "dangling link": (cell / "dangling", None),
        "link to file": (cell / "link-file", None),
        "link to folder": (cell / "link-dir", None),
        "in artifact": (skill / f"out{suffix}", None),
        "artifact": (skill, None),
        ".locks/x": (store / ".locks" / f"x{suffix}", None),
    }[name]


def _args(command: str, store: Path, rec: Path, pipe: Path, target: Path | str) -> list[Any]:
    def first(kind: str) -> Path:
        return next(store.glob(f"{kind}-*"))

    cal = next(p for p in store.glob("recording-*") if "cal" in (p / "manifest.json").read_text())
    c = pipe.parent / "cutpipe.toml"
    return {
        "ingest": ["ingest", rec, "--out", target, "-q", "-c", c],
        "calibrate": ["calibrate", cal, "--out", target, "-q", "-c", c],
        "align": ["align", *sorted(rec.parent.glob("*.mcap")), "--calibration",
                  first("calibration"), "--out", target, "-q", "-c", c],
        "fit": ["fit", first("aligned_set"), "--out", target, "-q", "-c", c],
        "simulate": ["simulate", first("skill"), "--out", target, "-q", "-c", c],
        "rollout": ["rollout", first("skill"), "--out", target],
        "view": ["view", first("skill"), "-o", target],
        "report": ["report", first("demo"), "-o", target],
        "export": ["export", "lerobot", first("demo"), "--out", target, "--no-videos", "-q"],
        "synth": ["synth", "demos", "--out", target, "-n", "1", "--scale", "0.1",
                  "--camera-rate", "1", "-q"],
        "run": ["run", pipe, "--out", target, "-q"],
        "run --stamp": ["run", pipe, "--out", store, "--stamp", target, "-q"],
        "run -S": ["run", pipe, "--out", target, "-q", "--scheduler", "local:1"],
        "run -S --stamp": ["run", pipe, "--out", store, "--stamp", target, "-q",
                           "--scheduler", "local:1"],
    }[command]  # fmt: skip


def target_matrix(base_store: Path, pipe: Path, rec: Path, work: Path) -> dict[str, dict[str, str]]:
    """Every command x target cell's letter (see the module docstring)."""
    table: dict[str, dict[str, str]] = {}
    for ci, command in enumerate(COMMANDS):
        row = table.setdefault(command, {})
        suffix = {"rollout": ".parquet", "view": ".rrd"}.get(command, "")
        for ti, name in enumerate(TARGETS):
            cell = work / f"cell-{ci}-{ti}"
            cell.mkdir(parents=True)
            store = cell / "store"
            shutil.copytree(base_store, store, ignore=shutil.ignore_patterns(".*"))
            _user_files(cell)
            user_before = {k: v for k, v in _tree(cell).items() if not k.startswith("store/")}
            arts_before = _artifacts(store)
            target, cwd = _target(cell, store, name, suffix)
            code, err = cli(_args(command, store, rec, pipe, target), cwd)
            user_after = {k: v for k, v in _tree(cell).items() if not k.startswith("store/")}
            letter = "w" if code in (0, 3) else "r"
            if code not in (0, 1, 3) or "Traceback" in err or (code == 1 and err.count("\n") > 1):
                letter = "T"
            if (cell / "nowhere").exists():
                letter = "L"
            elif any(user_after.get(k) != v for k, v in user_before.items()):
                letter = "X"
            arts_after = _artifacts(store)
            for a, files in arts_before.items():
                try:
                    open_artifact(store / a)
                    if arts_after.get(a) != files:
                        letter = "B"
                except ArtifactError:
                    letter = "B"
            row[name] = letter
            if letter in FAILURES:
                print(f"  {command} -> {name}: {letter} {err.strip()[-160:]}", flush=True)
            shutil.rmtree(cell, ignore_errors=True)
        print(f"  {command:15s} " + " ".join(row[t] for t in TARGETS), flush=True)
    return table


def print_matrix(table: dict[str, dict[str, str]]) -> None:
    print("\noutput targets (w written, r refused; failures X replaced, B broken, T traceback, "
          "L link followed)")  # fmt: skip
    for i, t in enumerate(TARGETS):
        print(f"  {chr(ord('a') + i)} = {t}")
    print(f"{'command':15s} " + " ".join(chr(ord("a") + i) for i in range(len(TARGETS))))
    for command, row in table.items():
        print(f"{command:15s} " + " ".join(row[t] for t in TARGETS))
    for sched, label in ((False, "without --scheduler"), (True, "with --scheduler")):
        rows = [r for c, r in table.items() if ("-S" in c) == sched]
        counts = {k: sum(v == k for r in rows for v in r.values()) for k in FAILURES}
        print(f"{label:20s}: " + ", ".join(f"{counts[k]} {v}" for k, v in FAILURES.items()))


# -- part 4: manifest-field tampers -------------------------------------------------------


def _edit(folder: Path, fn: Callable[[dict[str, Any]], None]) -> None:
    m = json.loads((folder / "manifest.json").read_text())
    fn(m)
    (folder / "manifest.json").write_text(json.dumps(m))


def _rehash(folder: Path) -> None:
    files = {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.suffix in (".npz", ".parquet")
    }
    from cutpipe.core.artifacts import _content_hash

    def lie(m: dict[str, Any]) -> None:  # a consistent one: the hash over the edited manifest
        m.update(files=files)
        m["content_hash"] = _content_hash(files, m if "content_hash_covers" in m else None)

    _edit(folder, lie)


def _set_array(folder: Path, name: str, value: float, index: Any) -> None:
    with np.load(io.BytesIO((folder / "skill.npz").read_bytes()), allow_pickle=False) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    arrays[name][index] = value
    (folder / "skill.npz").write_bytes(npz_bytes(arrays))
    _rehash(folder)


def _bomb(folder: Path) -> None:
    with np.load(io.BytesIO((folder / "skill.npz").read_bytes()), allow_pickle=False) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    arrays["pad"] = np.zeros(300 << 17)  # 300 MiB of zeros: a few hundred kB deflated
    (folder / "skill.npz").write_bytes(npz_bytes(arrays))
    _rehash(folder)


def _set_cell(folder: Path, table: str, column: str, value: float) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pq.read_table(folder / f"{table}.parquet")
    v = t.column(column).to_pylist()
    v[3] = value
    t = t.set_column(t.column_names.index(column), column, pa.array(v, pa.float64()))
    pq.write_table(t, folder / f"{table}.parquet")
    _rehash(folder)


def tampers(base_store: Path, pipe: Path, work: Path) -> dict[str, str]:
    """Each tamper's outcome: refused, undetected or traceback."""
    cfg = pipe.parent / "cutpipe.toml"

    def first(store: Path, kind: str, n: int = 0) -> Path:
        return sorted(store.glob(f"{kind}-*"))[n]

    def inputs_to(kind: str, what: str) -> Callable[[Path], list[Any]]:
        def case(store: Path) -> list[Any]:
            aligned = first(store, "aligned_set")
            names = sorted(json.loads((aligned / "manifest.json").read_text())["inputs"])
            if what == "another demo":
                other = first(store, "demo", 1)
                _edit(aligned, lambda m: m["inputs"][names[0]].update(path=str(other)))
                # make sure the named one is not the recorded one
                if (
                    json.loads((other / "manifest.json").read_text())["content_hash"]
                    == (
                        json.loads((aligned / "manifest.json").read_text())["inputs"][names[0]][
                            "content_hash"
                        ]
                    )
                ):
                    _edit(aligned, lambda m: m["inputs"][names[0]].update(
                        path=str(first(store, "demo", 2))))  # fmt: skip
            elif what == "outside":
                src = Path(json.loads((aligned / "manifest.json").read_text())["inputs"][names[0]][
                    "path"])  # fmt: skip
                outside = work / "outside-demo"
                shutil.rmtree(outside, ignore_errors=True)
                shutil.copytree(store / src.name, outside)
                shutil.rmtree(store / src.name)
                _edit(aligned, lambda m: m["inputs"][names[0]].update(path=str(outside)))
            else:
                _edit(aligned, lambda m: m["inputs"][names[0]].update(content_hash="0" * 64))
            return ["export", "lerobot", aligned, "--out", work / "ds", "--no-videos", "-q"]

        return case

    def rec_report(edit: Callable[[dict[str, Any]], None], command: str) -> Callable[[Path], list]:
        def case(store: Path) -> list[Any]:
            rec = next(p for p in store.glob("recording-*") if "wrench" in (p / "manifest.json")
                       .read_text())  # fmt: skip
            _edit(rec, edit)
            src = json.loads((rec / "manifest.json").read_text())["inputs"]["recording"]["path"]
            if command == "ingest":
                return ["ingest", src, "--out", store, "-q", "-c", cfg]
            return ["inspect", rec]

        return case

    def on_skill(fn: Callable[[Path], None], command: str) -> Callable[[Path], list]:
        def case(store: Path) -> list[Any]:
            skill = first(store, "skill")
            fn(skill)
            if command == "rollout":
                return ["rollout", skill, "--out", work / "r.parquet"]
            if command == "simulate":
                return ["simulate", skill, "--out", store, "-q", "-c", cfg]
            return [command, skill] + (["-o", work / "v.rrd"] if command == "view" else [])

        return case

    def on(kind: str, fn: Callable[[Path], None], command: list[str]) -> Callable[[Path], list]:
        def case(store: Path) -> list[Any]:
            art = first(store, kind)
            fn(art)
            extra = {
                "view": ["-o", work / "v.rrd"],
                "export": ["--out", work / "ds", "--no-videos"],
            }
            if command[0] == "export":
                return ["export", "lerobot", art, *extra["export"]]
            return [*command, art, *extra.get(command[0], [])]

        return case

    cases: dict[str, Callable[[Path], list[Any]]] = {
        "aligned inputs.<demo>.path -> another demo (export)": inputs_to("demo", "another demo"),
        "aligned inputs.<demo>.path -> outside the store (export)": inputs_to("demo", "outside"),
        "aligned inputs.<demo>.content_hash changed (export)": inputs_to("demo", "hash"),
        "recording report.wrench.gaps removed (ingest, reused)": rec_report(
            lambda m: m["report"]["wrench"].pop("gaps"), "ingest"),
        "recording report.wrench.gaps a string (inspect)": rec_report(
            lambda m: m["report"]["wrench"].update(gaps="many"), "inspect"),
        "recording report.cameras a list (ingest, reused)": rec_report(
            lambda m: m["report"].update(cameras=[1]), "ingest"),
        "recording tables.<t>.rows a string (inspect)": rec_report(
            lambda m: next(iter(m["tables"].values())).update(rows="7"), "inspect"),
        "skill schema_version true (inspect)": on_skill(
            lambda f: _edit(f, lambda m: m.update(schema_version=True)), "inspect"),
        "skill kind a list (inspect)": on_skill(
            lambda f: _edit(f, lambda m: m.update(kind=["skill"])), "inspect"),
        "skill inputs.<x>.content_hash a number (inspect)": on_skill(
            lambda f: _edit(f, lambda m: next(iter(m["inputs"].values())).update(
                content_hash=7)), "inspect"),
        "skill NaN in dmp_weights_pos, consistent (rollout)": on_skill(
            lambda f: _set_array(f, "dmp_weights_pos", np.nan, (3, 1)), "rollout"),
        "skill inf in x_goal, consistent (simulate)": on_skill(
            lambda f: _set_array(f, "x_goal", np.inf, 0), "simulate"),
        "skill.npz inflating to 300 MiB, consistent (view)": on_skill(_bomb, "view"),
        "demo NaN in x, consistent (export)": on("demo", lambda f: _set_cell(f, "demo", "x",
                                                 float("nan")), ["export"]),
        "aligned_set inf in fz, consistent (fit)": on(
            "aligned_set", lambda f: _set_cell(f, "aligned", "fz", float("inf")),
            ["fit", "--out", str(work / "s2"), "-q"]),
        "calibration NaN in T_world_cam1, consistent (view)": on(
            "calibration", lambda f: _calibration_nan(f), ["view"]),
    }  # fmt: skip
    out = {}
    for i, (name, case) in enumerate(cases.items()):
        store = work / f"tamper-{i}"
        shutil.copytree(base_store, store, ignore=shutil.ignore_patterns(".*"))
        code, err = cli(case(store))
        if code == -1 or "Traceback" in err or code not in (0, 1) or err.count("\n") > 1:
            out[name] = "traceback"
        else:
            out[name] = "refused" if code == 1 else "undetected"
        print(f"  {out[name]:10s} {name}: {err.strip()[:150]}", flush=True)
        shutil.rmtree(store, ignore_errors=True)
        shutil.rmtree(work / "ds", ignore_errors=True)
    return out


def _calibration_nan(folder: Path) -> None:
    with np.load(io.BytesIO((folder / "calibration.npz").read_bytes()), allow_pickle=False) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    arrays["T_world_cam1"][0, 3] = np.nan
    (folder / "calibration.npz").write_bytes(npz_bytes(arrays))
    _rehash(folder)


def runtime_corpus(base_store: Path, work: Path) -> dict[str, str]:
    """skill_runtime.load over the tamper corpus of the tests: the exception type per case."""
    from cutpipe import skill_runtime
    from tests.safety.test_runtime_errors import CORPUS

    out = {}
    skill = next(base_store.glob("skill-*"))
    for i, (name, tamper) in enumerate(sorted(CORPUS.items())):
        folder = work / f"rt-{i}"
        shutil.copytree(skill, folder)
        tamper(folder)
        try:
            skill_runtime.load(folder)
            out[name] = "accepted"
        except skill_runtime.SkillError:
            out[name] = "SkillError"
        except Exception as err:  # noqa: BLE001 - what the bench counts
            out[name] = type(err).__name__
        shutil.rmtree(folder, ignore_errors=True)
    return out


def print_tampers(t: dict[str, str], rt: dict[str, str]) -> None:
    print("\nmanifest-field and value tampers (target: every one refused)")
    for name, outcome in t.items():
        print(f"  {outcome:10s}  {name}")
    n = {k: sum(v == k for v in t.values()) for k in ("refused", "undetected", "traceback")}
    print(f"{len(t)} tampers: {n['refused']} refused, {n['undetected']} undetected, "
          f"{n['traceback']} tracebacks")  # fmt: skip
    kinds: dict[str, int] = {}
    for v in rt.values():
        kinds[v] = kinds.get(v, 0) + 1
    print(f"skill_runtime.load over {len(rt)} bad skills: "
          + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())))  # fmt: skip


# -- part 5: SIGKILL of export lerobot, then the next export --------------------------------


def export_kills(n: int, base_store: Path, work: Path, seed: int = 0) -> dict[str, int]:
    """SIGKILL ``export lerobot`` ``n`` times while its temporary exists; then export again.

    Counts the kills that left something beside ``--out`` (``left``) and what is still
    there after the next, complete export (``leftovers``; target 0).
    """
    import random
    import signal
    import subprocess
    import time

    rng = random.Random(seed)
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root), "OPENBLAS_NUM_THREADS": "1"}
    aligned = next(base_store.glob("aligned_set-*"))
    work.mkdir(parents=True, exist_ok=True)
    out = work / "ds"
    args = [sys.executable, "-m", "cutpipe.cli.main", "export", "lerobot", str(aligned)]
    args += ["--out", str(out), "-q"]

    def beside() -> list[str]:
        return [p.name for p in work.iterdir() if p.name.startswith(".ds.")]

    totals = {"kills": 0, "left": 0, "leftovers": 0}
    for k in range(n):
        proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 120
        while not beside() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.5))  # somewhere while it writes
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            totals["kills"] += 1
        proc.wait()
        totals["left"] += bool(beside())
        code, err = cli(["export", "lerobot", aligned, "--out", out, "-q"])
        left = beside()
        totals["leftovers"] += len(left)
        print(f"  kill {k + 1:2d} export: exit {code} after, {len(left)} leftovers", flush=True)
    return totals
