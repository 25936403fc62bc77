"""``cutpipe run``: a rerun of an unchanged pipeline does no work; parallel jobs are safe."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import typer
from typer.testing import CliRunner

from cutpipe.cli.run_cmd import run
from cutpipe.core.artifacts import Store, open_artifact

APP = typer.Typer()
APP.command()(run)
CLI = [sys.executable, "-c", "from cutpipe.cli.main import main; main()"]


def _run(pipeline: Path, store: Path, *extra: str) -> dict:  # type: ignore[type-arg]
    res = CliRunner().invoke(APP, [str(pipeline), "--out", str(store), "--json", "-q", *extra])
    assert res.exit_code == 0, res.output
    return json.loads(res.output)  # type: ignore[no-any-return]


def _consistent(store: Path) -> list[str]:
    hidden = sorted(p.name for p in store.iterdir() if p.name.startswith("."))
    assert hidden in ([], [".locks"]), hidden  # no temporary or damaged folder left
    names = [p.name for p in Store(store).artifact_paths()]
    for n in names:
        open_artifact(store / n)  # manifest, schema version and every file hash checked
    return names


def test_a_rerun_of_an_unchanged_pipeline_does_no_work(
    small_pipeline: Path, tmp_path: Path
) -> None:
    first = _run(small_pipeline, tmp_path / "store", "--stamp", str(tmp_path / "s.done"))
    stages = [r["stage"] for r in first["runs"]]
    assert stages == ["ingest"] * 4 + ["calibrate", "align", "fit", "simulate"]
    assert not any(r["skipped"] for r in first["runs"])
    second = _run(small_pipeline, tmp_path / "store")
    assert all(r["skipped"] for r in second["runs"])
    assert [r["artifact"] for r in second["runs"]] == [r["artifact"] for r in first["runs"]]
    dep = (tmp_path / "s.done.d").read_text()
    assert "pipeline.toml" in dep and "cal.mcap" in dep and "cutpipe.toml" in dep
    _consistent(tmp_path / "store")


def test_a_scenario_fit_override_refits_only(small_pipeline: Path, tmp_path: Path) -> None:
    store = tmp_path / "store"
    _run(small_pipeline, store)
    other = small_pipeline.with_name("k3.toml")
    other.write_text(
        small_pipeline.read_text().replace('"small"', '"k3"') + "[scenario.fit]\ncomponents = 3\n"
    )
    runs = _run(other, store)["runs"]
    assert [r["stage"] for r in runs if not r["skipped"]] == ["fit", "simulate"]


def test_two_parallel_jobs_leave_a_consistent_store(small_pipeline: Path, tmp_path: Path) -> None:
    store = tmp_path / "store"
    other = small_pipeline.with_name("k2.toml")
    other.write_text(
        small_pipeline.read_text().replace('"small"', '"k2"') + "[scenario.fit]\ncomponents = 2\n"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    procs = [
        subprocess.Popen(
            [*CLI, "run", str(p), "--out", str(store), "--json", "-q"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for p in (small_pipeline, other)
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    names = _consistent(store)
    kinds = [n.split("-")[0] for n in names]
    assert kinds.count("recording") == 4 and kinds.count("calibration") == 1
    assert kinds.count("aligned_set") == 1 and kinds.count("skill") == 2


def test_two_processes_ingesting_one_recording_share_one_artifact(
    small_pipeline: Path, tmp_path: Path
) -> None:
    rec = next((small_pipeline.parent / "demos").glob("*.mcap"))
    store = tmp_path / "store"
    procs = [
        subprocess.Popen(
            [*CLI, "ingest", str(rec), "--out", str(store), "-q"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    paths = {o[0].strip().splitlines()[-1] for o in outs}
    assert len(paths) == 1
    assert len(_consistent(store)) == 1
