"""One output gate on every path: nothing written into an artifact, no link followed, no guess."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from cutpipe.core.artifacts import open_artifact
from cutpipe.core.outdir import LEDGER
from tests.safety.test_outdir import refused, snapshot


@pytest.fixture
def store(small_store, tmp_path) -> Path:
    """A copy of the small store (its skill, demo and calibration), to be attacked."""
    root = tmp_path / "store"
    root.mkdir()
    for kind in ("skill", "aligned_set", "demo", "calibration", "calibration_recording"):
        src = small_store[kind].path
        shutil.copytree(src, root / src.name)
    return root


def _one(store: Path, kind: str) -> Path:
    return next(store.glob(f"{kind}-*"))


def _commands(store: Path, target: Path, pipeline: Path) -> dict[str, list[object]]:
    skill, demo = _one(store, "skill"), _one(store, "demo")
    rec = _one(store, "recording")
    return {
        "rollout": ["rollout", skill, "--out", target],
        "view": ["view", skill, "-o", target],
        "report": ["report", demo, "-o", target],
        "calibrate": ["calibrate", rec, "--out", target],
        "simulate": ["simulate", skill, "--out", target],
        "fit": ["fit", skill, "--out", target],
        "export": ["export", "lerobot", demo, "--out", target, "--no-videos"],
        "synth": ["synth", "demos", "--out", target, "--count", "1"],
        "run --stamp": ["run", pipeline, "--out", store, "--stamp", target],
        "run --scheduler --stamp": [
            "run",
            pipeline,
            "--out",
            store,
            "--stamp",
            target,
            "--scheduler",
            "local:1",
        ],  # fmt: skip
        "run --scheduler --out": ["run", pipeline, "--out", target, "--scheduler", "local:1"],
    }


@pytest.mark.parametrize(
    "command",
    ["rollout", "view", "report", "calibrate", "simulate", "fit", "export", "synth",
     "run --stamp", "run --scheduler --stamp", "run --scheduler --out"],
)  # fmt: skip
@pytest.mark.parametrize("where", ["inside", "locks"])
def test_no_output_lands_inside_an_artifact_or_the_stores_bookkeeping(
    cli, store, small_pipeline, command, where
):
    skill = _one(store, "skill")
    target = skill / "out.x" if where == "inside" else store / ".locks" / "out.x"
    before = snapshot(store)
    r = cli(*_commands(store, target, small_pipeline)[command])
    refused(r, "inside the")
    assert snapshot(store) == before
    open_artifact(skill)  # intact


@pytest.mark.parametrize(
    "command", ["rollout", "view", "report", "export", "synth", "run --stamp",
                "run --scheduler --stamp", "run --scheduler --out", "fit"],
)  # fmt: skip
def test_a_link_dangling_or_not_is_never_followed(cli, store, small_pipeline, tmp_path, command):
    for kind, dest in (("dangling", tmp_path / "nowhere"), ("live", tmp_path / "mine")):
        if kind == "live":
            dest.write_text("mine\n")
        link = tmp_path / f"{kind}.link"
        link.symlink_to(dest)
        refused(cli(*_commands(store, link, small_pipeline)[command]), "symbolic link")
        assert link.is_symlink() and (dest.read_text() == "mine\n" if kind == "live" else (
            not dest.exists()))  # fmt: skip


@pytest.mark.parametrize("scheduler", [[], ["--scheduler", "local:1"]])
def test_a_users_json_list_is_not_a_stamp(cli, small_pipeline, tmp_path, scheduler):
    mine = tmp_path / "list.json"
    mine.write_text("[1, 2, 3]\n")
    refused(cli("run", small_pipeline, "--stamp", mine, *scheduler), "not a run stamp")
    assert mine.read_text() == "[1, 2, 3]\n"


def test_run_with_scheduler_refuses_an_existing_file_as_store(cli, small_pipeline, tmp_path):
    mine = tmp_path / "file"
    mine.write_text("x")
    refused(cli("run", small_pipeline, "--out", mine, "--scheduler", "local:1"), "not a folder")
    assert mine.read_text() == "x"


def test_a_users_file_starting_rrf_is_not_a_recording(cli, store, tmp_path):
    mine = tmp_path / "notes.rrd"
    mine.write_text("RRF is what I call my notes\n")
    refused(cli("view", _one(store, "skill"), "-o", mine), "not a rerun recording")
    assert mine.read_text().startswith("RRF is")


def test_an_output_cutpipe_wrote_is_replaced_but_not_once_the_user_edited_it(cli, store, tmp_path):
    skill, out = _one(store, "skill"), tmp_path / "cut.parquet"
    assert cli("rollout", skill, "--out", out).code == 0
    assert json.loads((tmp_path / LEDGER).read_text())["files"]["cut.parquet"]["what"]
    assert cli("rollout", skill, "--out", out, "--tau", "3").code == 0
    out.write_bytes(out.read_bytes() + b"mine")
    refused(cli("rollout", skill, "--out", out), "not a rollout Parquet table cutpipe wrote")


def test_view_of_the_current_folder_inside_an_artifact(cli, store, monkeypatch):
    skill = _one(store, "skill")
    monkeypatch.chdir(skill)
    r = cli("view", ".")
    assert r.code == 0, r
    assert (store / f"{skill.name}.rrd").is_file()
    open_artifact(skill)


def test_synth_out_naming_an_existing_file_is_one_line(cli, tmp_path):
    mine = tmp_path / "file"
    mine.write_text("x")
    refused(cli("synth", "demos", "--out", mine), "is a file")


def test_a_config_of_5000_nested_brackets_is_one_line(cli, store, tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    refused(cli("fit", _one(store, "skill"), "--out", tmp_path / "s", "--config", deep), "nested")


def test_an_edited_report_of_a_reused_recording_is_set_aside_and_recomputed(
    cli, small_store, tmp_path
):
    """The report is inside the content hash: the edited folder is no artifact of its key,
    kept aside as ``.damaged-*`` (never deleted, never read) and the recording ingested anew."""
    rec = small_store["calibration_recording"]
    root = tmp_path / "store"
    shutil.copytree(rec.path, root / rec.path.name)
    m = json.loads((root / rec.path.name / "manifest.json").read_text())
    m["report"]["wrench"].pop("gaps")
    (root / rec.path.name / "manifest.json").write_text(json.dumps(m))
    source = Path(m["inputs"]["recording"]["path"])
    config = source.parent.parent / "cutpipe.toml"
    r = cli("ingest", source, "--out", root, "--config", config)
    assert r.code == 0, (r.out, r.err)
    assert len(list(root.glob(f".damaged-{rec.path.name}-*"))) == 1
    fresh = json.loads((root / rec.path.name / "manifest.json").read_text())
    assert isinstance(fresh["report"]["wrench"]["gaps"], int)


def test_another_tools_manifest_does_not_make_a_folder_an_artifact(cli, store, tmp_path):
    theirs = tmp_path / "webapp"
    theirs.mkdir()
    (theirs / "manifest.json").write_text('{"kind": "Deployment", "name": "x"}')
    assert cli("rollout", _one(store, "skill"), "--out", theirs / "cut.parquet").code == 0


def test_an_edited_report_of_a_reused_calibration_is_set_aside_and_recomputed(
    cli, small_store, tmp_path
):
    cal, rec = small_store["calibration"], small_store["calibration_recording"]
    root = tmp_path / "store"
    for art in (cal, rec):
        shutil.copytree(art.path, root / art.path.name)
    m = json.loads((root / cal.path.name / "manifest.json").read_text())
    m["report"]["windows"] = [1, 2]
    (root / cal.path.name / "manifest.json").write_text(json.dumps(m))
    rm = json.loads((rec.path / "manifest.json").read_text())
    config = Path(rm["inputs"]["recording"]["path"]).parent.parent / "cutpipe.toml"
    r = cli("calibrate", root / rec.path.name, "--out", root, "--config", config)
    assert r.code == 0, (r.out, r.err)
    assert len(list(root.glob(f".damaged-{cal.path.name}-*"))) == 1
    fresh = json.loads((root / cal.path.name / "manifest.json").read_text())
    assert isinstance(fresh["report"]["windows"], dict)
