"""What the export refuses, what it never deletes, and how it goes on without images."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from lerobot_doctor.dataset_loader import load_dataset
from lerobot_doctor.runner import Severity, run_checks

import cutpipe.export.run as export_run
from cutpipe.export import ExportError, ExportParams
from cutpipe.export.run import run_export
from tests.cli.conftest import cli  # noqa: F401  (the fixture)
from tests.export.conftest import Demos


def test_an_existing_folder_that_is_not_an_export_is_refused_and_kept(
    demos: Demos, tmp_path: Path
) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    with pytest.raises(ExportError, match=r"--out .*mine: exists and is not a cutpipe LeRobot"):
        run_export([demos.demos[0].path], out, ExportParams(videos=False))
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # no temporary left


def test_the_cli_refuses_in_one_line(cli, demos: Demos, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    (tmp_path / "f").write_text("x")
    r = cli("export", "lerobot", demos.demos[0].path, "--out", tmp_path / "f", "--no-videos")
    assert r.code == 1
    assert r.err.count("\n") == 1 and r.err.startswith("error: --out")
    r = cli("export", "lerobot", demos.demos[0].path, "--out", tmp_path / "d", "--codec", "vp9")
    assert r.code == 1 and "--codec 'vp9'" in r.err


def test_help_has_an_example(cli) -> None:  # type: ignore[no-untyped-def]  # noqa: F811
    r = cli("export", "lerobot", "--help")
    assert r.code == 0 and "cutpipe export lerobot out/store/aligned_set-*" in r.out


def _foreign_demo(demos: Demos, where: Path, phases: bool) -> Path:
    """A demo as another program writes it: manifest with kind and schema version only,
    no inputs (so no recording to take images from), a phase column."""
    src = demos.demos[1].path
    dst = where / "demo-foreign"
    dst.mkdir()
    table = pq.read_table(src / "demo.parquet")
    if phases:
        n = table.num_rows
        labels = ["approach"] * (n // 3) + ["slice"] * (n - n // 3)
        table = table.append_column("phase", pa.array(labels))
    pq.write_table(table, dst / "demo.parquet")
    (dst / "manifest.json").write_text(json.dumps({"kind": "demo", "schema_version": 1}))
    return dst


def test_without_its_recording_a_demo_needs_no_videos_and_keeps_its_phases(
    demos: Demos, tmp_path: Path
) -> None:
    foreign = _foreign_demo(demos, tmp_path, phases=True)
    with pytest.raises(ExportError, match=r"demo-foreign.* is not found.*--no-videos"):
        run_export([foreign], tmp_path / "ds", ExportParams())
    res = run_export([foreign, demos.demos[0].path], tmp_path / "ds", ExportParams(videos=False))
    assert res.videos == () and res.episodes == 2
    info = json.loads((tmp_path / "ds/meta/info.json").read_text())
    assert info["video_path"] is None
    assert not any(f["dtype"] == "video" for f in info["features"].values())
    side = json.loads((tmp_path / "ds/meta/cutpipe.json").read_text())
    n = side["episodes"][0]["frames"]
    assert side["episodes"][0]["phases"][0] == {"phase": "approach", "from_frame": 0,
                                                "to_frame": n // 3}  # fmt: skip
    assert side["episodes"][0]["recording"] is None
    report = run_checks(load_dataset(str(tmp_path / "ds")))
    assert report.overall_severity != Severity.FAIL


def test_a_failed_export_leaves_an_earlier_one_as_it_was(
    demos: Demos, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "ds"
    run_export([demos.demos[0].path], out, ExportParams(videos=False, task="découper la mousse"))
    before = (out / "meta/info.json").read_text()
    assert pd.read_parquet(out / "meta/tasks.parquet").index.tolist() == ["découper la mousse"]
    ep = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet")
    assert ep.column("tasks").to_pylist() == [["découper la mousse"]]

    def boom(tasks: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(export_run.layout, "tasks_table", boom)
    with pytest.raises(OSError, match="disk full"):
        run_export([demos.demos[1].path], out, ExportParams(videos=False, fps=25))
    assert (out / "meta/info.json").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]
