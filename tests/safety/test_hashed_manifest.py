"""Everything a later stage reads is inside the content hash: the data files and the
manifest's inputs, params and report. An edit of any of them is refused on opening; the
unhashed ``timing`` (wall-clock seconds, read by no computation) may change freely."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from cutpipe.core.artifacts import ArtifactData, InputRef, Store, open_artifact
from cutpipe.core.errors import ArtifactError
from tests.core.test_artifacts import wrench_table


def _edit(folder: Path, path: tuple[str, ...], value: Any) -> None:
    mfile = folder / "manifest.json"
    m = json.loads(mfile.read_text())
    node = m
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    mfile.write_text(json.dumps(m))


@pytest.fixture()
def recording(tmp_path: Path):
    data = ArtifactData(
        "recording",
        tables={"wrench": wrench_table()},
        report={"wrench": {"gaps": 0, "rate_hz": 1000.0}, "roles_present": ["cam1"]},
        timing={"ingest_s": 1.25},
    )
    art, _ = Store(tmp_path / "store").run(
        "recording", {"topics": {"wrench": "/ft"}}, {"recording": InputRef("x.mcap", "a" * 64)},
        lambda: data,
    )  # fmt: skip
    return art


@pytest.mark.parametrize(
    ("field", "value"),
    [
        (("report", "wrench", "gaps"), 3),
        (("report", "roles_present"), ["cam1", "cam2"]),
        (("params", "topics", "wrench"), "/other"),
        (("inputs", "recording", "content_hash"), "b" * 64),
    ],
)
def test_an_edit_of_a_hashed_manifest_field_is_refused(recording, field, value) -> None:
    _edit(recording.path, field, value)
    with pytest.raises(ArtifactError, match="content_hash does not match"):
        open_artifact(recording.path)


def test_timing_and_an_input_path_are_outside_the_hash(recording) -> None:
    before = recording.content_hash
    _edit(recording.path, ("timing", "ingest_s"), 99.0)
    _edit(recording.path, ("inputs", "recording", "path"), "/moved/x.mcap")
    assert open_artifact(recording.path).content_hash == before


def test_a_manifest_without_its_covers_is_read_as_another_programs(recording) -> None:
    """Without ``content_hash_covers`` the stored hash is that of the files alone (as a
    program following the published v1 manifest writes it): it is read, never reused as a
    cached result, and its identity still covers the report."""
    m = json.loads((recording.path / "manifest.json").read_text())
    del m["content_hash_covers"]
    (recording.path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match="content_hash does not match"):
        open_artifact(recording.path)  # its stored hash covers more than the files
    import hashlib

    files_only = hashlib.sha256(
        json.dumps(m["files"], sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()
    _edit(recording.path, ("content_hash",), files_only)
    art = open_artifact(recording.path)
    assert art.hashed_here and art.content_hash == recording.content_hash
    _edit(recording.path, ("report", "wrench", "gaps"), 3)
    assert open_artifact(recording.path).content_hash != recording.content_hash


@pytest.mark.parametrize(
    "field",
    [("report", "vic", "phases"), ("report", "vic", "seds_onset"), ("report", "admittance")],
)
def test_the_skill_fields_simulate_reads_are_hashed(vic_skill7, tmp_path, field) -> None:
    """``simulate`` reads the phases and the onset window from the skill's report (it placed
    the Fig. 12 push by them): an edit there is refused, not simulated."""
    folder = tmp_path / vic_skill7.path.name
    shutil.copytree(vic_skill7.path, folder)
    m = json.loads((folder / "manifest.json").read_text())
    node = m
    for key in field:
        node = node[key]
    assert node, field  # the field exists and holds something to edit
    _edit(folder, field, {"edited": True})
    with pytest.raises(ArtifactError, match="content_hash does not match"):
        open_artifact(folder)


def _as_foreign(folder: Path, edit: tuple[str, ...], value: Any) -> None:
    """The manifest of another program (no content_hash_covers, the files' hash alone) with
    one report field of the wrong type: read (not refused by the hash), so the typed reads
    must say what is wrong in one line."""
    import hashlib

    m = json.loads((folder / "manifest.json").read_text())
    del m["content_hash_covers"]
    m["content_hash"] = hashlib.sha256(
        json.dumps(m["files"], sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()
    node = m
    for key in edit[:-1]:
        node = node[key]
    node[edit[-1]] = value
    (folder / "manifest.json").write_text(json.dumps(m))


@pytest.mark.parametrize(
    ("field", "value", "name"),
    [
        (("report", "dmp", "tau_s"), {"a": 1}, "report.dmp.tau_s"),
        (("report", "quality"), "high", "report.quality"),
        (("report", "warnings"), 3, "report.warnings"),
    ],
)
def test_a_foreign_skills_mistyped_report_is_one_line_in_its_summary(
    vic_skill7, tmp_path, field, value, name
) -> None:
    from cutpipe.learn.summary import summarize

    folder = tmp_path / vic_skill7.path.name
    shutil.copytree(vic_skill7.path, folder)
    _as_foreign(folder, field, value)
    with pytest.raises(ArtifactError, match=name.replace(".", r"\.")):
        summarize(open_artifact(folder))
