"""``cutpipe run --scheduler``: same store as a sequential run; detection split; failures."""

from __future__ import annotations

import json
import os
import shutil
import signal
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from cutpipe.cli.run_cmd import run
from cutpipe.cluster.detect import detect_on_cluster
from cutpipe.cluster.engine import run_pipelines
from cutpipe.core.artifacts import Store, open_artifact
from cutpipe.core.locks import Holder
from cutpipe.ingest.containers import open_recording
from cutpipe.ingest.detect_pool import detect_jobs
from cutpipe.pipeline import load_pipeline

APP = typer.Typer()
APP.command()(run)


def _cli(*args: str) -> Any:
    return CliRunner().invoke(APP, [*args, "--json", "-q"])


def _hashes(store: Path) -> dict[str, str]:
    """Every artifact of a consistent store by name, with its content hash."""
    hidden = sorted(p.name for p in store.iterdir() if p.name.startswith("."))
    assert hidden == [".locks"], hidden  # no temporary or damaged folder left
    assert sorted(p.name for p in (store / ".locks").iterdir()) == []  # no lock left
    return {p.name: open_artifact(p).content_hash for p in Store(store).artifact_paths()}


@pytest.fixture(scope="module")
def two_scenarios(small_pipeline: Path) -> list[Path]:
    other = small_pipeline.with_name("k2.toml")
    other.write_text(
        small_pipeline.read_text().replace('"small"', '"k2"') + "[scenario.fit]\ncomponents = 2\n"
    )
    return [small_pipeline, other]


@pytest.fixture(scope="module")
def sequential(two_scenarios: list[Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    store = tmp_path_factory.mktemp("sequential") / "store"
    for p in two_scenarios:
        res = _cli(str(p), "--out", str(store))
        assert res.exit_code == 0, res.output
    return store


def test_two_scenarios_on_the_cluster_give_the_sequential_store(
    cluster: Any, two_scenarios: list[Path], sequential: Path, tmp_path: Path
) -> None:
    store = tmp_path / "store"
    args = [str(p) for p in two_scenarios]
    res = _cli(*args, "--out", str(store), "--scheduler", cluster.scheduler_address)
    assert res.exit_code == 0, res.output
    runs = json.loads(res.output)["runs"]
    # The shared calibration, its recording and the alignment are one task each.
    stages = [r["stage"] for r in runs]
    assert stages.count("ingest") == 4 and stages.count("calibrate") == 1
    assert stages.count("align") == 1 and stages.count("fit") == 2
    assert not any(r["skipped"] for r in runs)
    assert _hashes(store) == _hashes(sequential)
    again = _cli(*args, "--out", str(store), "--scheduler", cluster.scheduler_address)
    assert all(r["skipped"] for r in json.loads(again.output)["runs"])


def test_detection_split_across_workers_equals_the_local_detection(
    cluster: Any, small_pipeline: Path
) -> None:
    from distributed import Client

    pipe = load_pipeline(small_pipeline)
    cfg = pipe.base_config()
    assert pipe.calibration is not None
    with open_recording(pipe.calibration) as rec:
        from cutpipe.ingest.stage import _camera_models, _present_roles

        roles = _present_roles(rec, cfg, "cal")
        cams = _camera_models(rec, cfg, roles, "cal")
        from cutpipe.ingest import decode

        topics = [roles["cam1"], roles["cam2"]]
        role = {t: r for r, t in roles.items()}
        jobs = [
            decode.image_job_from_msg(
                rec.deserialize(raw, t), rec.topics[t].msgtype, role[t], t, ""
            )
            for t, _, raw in rec.raw_messages(topics)
        ][: 5 * 32 + 7]
    assert len(jobs) == 5 * 32 + 7  # six chunks, the last one short
    local = detect_jobs(jobs, cams, cfg.marker, workers=1)
    with Client(cluster.scheduler_address):
        split = detect_on_cluster(jobs, cams, cfg.marker, chunk_frames=32)
    assert [(r.t_ns, r.camera, r.status) for r in split] == [
        (r.t_ns, r.camera, r.status) for r in local
    ]
    for a, b in zip(split, local, strict=True):
        for field in ("corners_px", "p_cam_marker", "quat_wxyz"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        assert a.reproj_px == b.reproj_px or (np.isnan(a.reproj_px) and np.isnan(b.reproj_px))
    assert sum(r.detected for r in local) > len(local) // 2


def _kill_an_ingesting_worker(locks: Path, stop: threading.Event) -> list[int]:
    """Kill the worker process that first holds an ingest lock (mid-task)."""
    killed: list[int] = []
    while not stop.is_set() and not killed:
        for lock in locks.glob("recording-*.lock") if locks.is_dir() else []:
            holder = Holder.read(lock)
            if holder is not None and holder.pid != os.getpid():
                os.kill(holder.pid, signal.SIGKILL)
                killed.append(holder.pid)
                break
        time.sleep(0.02)
    return killed


def test_a_worker_killed_mid_task_leaves_no_partial_artifact_and_the_run_completes(
    cluster: Any, two_scenarios: list[Path], sequential: Path, tmp_path: Path
) -> None:
    store = tmp_path / "store"
    pipe = load_pipeline(two_scenarios[0])
    stop = threading.Event()
    killed: list[int] = []
    killer = threading.Thread(
        target=lambda: killed.extend(_kill_an_ingesting_worker(store / ".locks", stop))
    )
    killer.start()
    try:
        result = run_pipelines([pipe], store, cluster.scheduler_address, quiet=True)
    finally:
        stop.set()
        killer.join()
    assert killed, "no worker was killed"
    # Dask ran the killed task again; its dead lock was broken, nothing partial is left.
    assert result.failures == []
    got = _hashes(store)
    assert got == {k: v for k, v in _hashes(sequential).items() if k in got}
    assert len(got) == 4 + 1 + 3 + 1 + 1 + 1  # recordings, calibration, demos, set, skill, sim
    rerun = run_pipelines([pipe], store, cluster.scheduler_address, quiet=True)
    assert rerun.failures == [] and all(r["skipped"] for r in rerun.rows)


def test_a_failed_task_names_its_stage_and_input_and_the_rerun_finishes_the_rest(
    cluster: Any, small_pipeline: Path, sequential: Path, tmp_path: Path
) -> None:
    store = tmp_path / "store"
    shutil.copytree(sequential, store)
    for p in store.iterdir():  # keep the recordings and the calibration only
        if p.name.split("-")[0] in ("demo", "aligned_set", "skill", "simulation"):
            shutil.rmtree(p)
    demos = sorted((small_pipeline.parent / "demos").glob("*.mcap"))
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    pipe = tmp_path / "pipeline.toml"
    base = small_pipeline.parent
    pipe.write_text(
        f'config = "{base / "cutpipe.toml"}"\n'
        f'calibration = "{load_pipeline(small_pipeline).calibration}"\n'
        f'[[scenario]]\nname = "good"\ndemos = ["{demos[0]}", "{demos[1]}"]\n'
        f'[[scenario]]\nname = "bad"\ndemos = ["{demos[0]}", "{bad}"]\n'
    )
    res = CliRunner().invoke(
        APP, [str(pipe), "--out", str(store), "-q", "--scheduler", cluster.scheduler_address]
    )
    assert res.exit_code == 1
    message = str(res.exception)
    assert message.startswith(f"ingest {bad}:"), message
    assert "failed: align bad: not run (ingest" in res.output
    got = _hashes(store)
    kinds = sorted(n.split("-")[0] for n in got)
    assert kinds.count("aligned_set") == 1 and kinds.count("simulation") == 1  # "good" finished
    # The recording is repaired: the rerun does only the tasks of "bad".
    shutil.copy(demos[2], bad)
    again = CliRunner().invoke(
        APP,
        [str(pipe), "--out", str(store), "--json", "-q"],
        env={"CUTPIPE_SCHEDULER": cluster.scheduler_address},
    )
    assert again.exit_code == 0, again.output
    done = [
        (r["stage"], r["scenario"]) for r in json.loads(again.output)["runs"] if not r["skipped"]
    ]
    assert done == [("align", "bad"), ("fit", "bad"), ("simulate", "bad")]


def test_a_local_cluster_needs_a_worker_count(small_pipeline: Path, tmp_path: Path) -> None:
    res = CliRunner().invoke(
        APP, [str(small_pipeline), "--out", str(tmp_path), "--scheduler", "local:0"]
    )
    assert res.exit_code == 1
    assert "local:N needs N >= 1" in str(res.exception)
