"""Every -o/--out: a new target, or one cutpipe made; anything else refused, nothing touched."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.errors import OutputError
from cutpipe.core.outdir import REPORT_MARKER
from cutpipe.synth.truth import check_synth_target


def snapshot(root: Path) -> dict[str, str]:
    """Every file below root (relative name -> sha256), hidden ones included."""
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def refused(r, *words: str) -> None:
    assert r.code == 1, (r.out, r.err)
    err = r.err.strip()
    assert err.startswith("error: ") and "\n" not in err, r.err
    for w in words:
        assert w in r.err, r.err
    assert "Traceback" not in r.err


def test_report_into_the_store_is_refused_and_the_store_is_intact(cli, small_store):
    skill: Artifact = small_store["skill"]
    store = skill.path.parent
    before = snapshot(store)
    refused(cli("report", skill.path, "-o", store), "not a report folder cutpipe wrote")
    refused(cli("report", skill.path, "-o", skill.path), "lies inside the artifact")
    assert snapshot(store) == before


def test_report_into_the_current_folder_or_a_file_is_refused(
    cli, small_store, tmp_path, monkeypatch
):
    mine = tmp_path / "notes.txt"
    mine.write_text("my notes\n")
    monkeypatch.chdir(tmp_path)
    refused(cli("report", small_store["demo"].path, "-o", "."), "not a report folder")
    refused(cli("report", small_store["demo"].path, "-o", mine), "is a file")
    assert mine.read_text() == "my notes\n" and sorted(p.name for p in tmp_path.iterdir()) == [
        "notes.txt"
    ]


def test_a_report_folder_cutpipe_wrote_is_replaced(cli, small_store, tmp_path):
    out = tmp_path / "rep"
    assert cli("report", small_store["skill"].path, "-o", out).code == 0
    assert (out / REPORT_MARKER).is_file()
    assert cli("report", small_store["demo"].path, "-o", out).code == 0
    assert (out / "demo.png").is_file() and not (out / "fig3_gmm_gmr.png").exists()
    (out / REPORT_MARKER).unlink()  # no longer marked: a folder of the user's
    refused(cli("report", small_store["demo"].path, "-o", out), REPORT_MARKER)
    assert (out / "demo.png").is_file()


def test_rollout_replaces_only_its_own_table(cli, small_store, tmp_path):
    skill = small_store["skill"].path
    mine = tmp_path / "mine.parquet"
    mine.write_bytes(b"PAR1 not a rollout")
    refused(cli("rollout", skill, "--out", mine), "not a rollout Parquet table")
    assert mine.read_bytes() == b"PAR1 not a rollout"
    refused(cli("rollout", skill, "--out", tmp_path), "is a folder")
    out = tmp_path / "cut.parquet"
    assert cli("rollout", skill, "--out", out).code == 0
    assert cli("rollout", skill, "--out", out, "--tau", "3").code == 0


def test_view_replaces_only_a_rerun_recording(cli, small_store, tmp_path):
    mine = tmp_path / "mine.rrd"
    mine.write_text("not a recording")
    refused(cli("view", small_store["skill"].path, "-o", mine), "not a rerun recording")
    assert mine.read_text() == "not a recording"
    refused(cli("view", small_store["skill"].path, "-o", tmp_path), "is a folder")


@pytest.mark.parametrize("command", ["fit", "ingest", "calibrate", "simulate"])
def test_a_store_out_naming_a_file_is_one_line(cli, small_store, tmp_path, command):
    mine = tmp_path / "store"
    mine.write_text("a file\n")
    source = {
        "fit": small_store["aligned_set"].path,
        "ingest": tmp_path / "none.mcap",
        "calibrate": small_store["calibration_recording"].path,
        "simulate": small_store["skill"].path,
    }[command]
    refused(cli(command, source, "--out", mine), "not a folder")
    assert mine.read_text() == "a file\n"


def test_store_refuses_a_file_root(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        Store(tmp_path / "f")


def test_synth_replaces_only_its_own_recordings(tmp_path):
    rec = tmp_path / "calibration_seed7.mcap"
    check_synth_target(rec)  # new: fine
    rec.write_bytes(b"a recording of the user's")
    with pytest.raises(OutputError, match="not a recording cutpipe synth wrote"):
        check_synth_target(rec)
    (tmp_path / "calibration_seed7.truth.json").write_text("{}")
    check_synth_target(rec)


def test_run_stamp_replaces_only_its_own_files(cli, small_pipeline, tmp_path):
    mine = tmp_path / "notes.md"
    mine.write_text("# my notes\n")
    refused(cli("run", small_pipeline, "--stamp", mine), "not a run stamp")
    assert mine.read_text() == "# my notes\n"
    stamp = tmp_path / "ok.stamp"
    (tmp_path / "ok.stamp.d").write_text("all: mine\n")
    refused(cli("run", small_pipeline, "--stamp", stamp), "not a make dependency file")
