"""Every read verified: an input followed by path has the recorded content hash, in the store."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from cutpipe.core.artifacts import open_artifact
from cutpipe.core.errors import ArtifactError
from cutpipe.core.follow import find_input
from tests.safety.test_outdir import refused


@pytest.fixture
def store(small_store, tmp_path) -> Path:
    """A copy of the whole small store."""
    root = tmp_path / "store"
    shutil.copytree(small_store["skill"].path.parent, root, ignore=shutil.ignore_patterns(".*"))
    return root


def _aligned(store: Path) -> Path:
    return next(store.glob("aligned_set-*"))


def _point(aligned: Path, name: str, path: Path) -> None:
    m = json.loads((aligned / "manifest.json").read_text())
    m["inputs"][name]["path"] = str(path)
    (aligned / "manifest.json").write_text(json.dumps(m))


def _inputs(aligned: Path) -> dict[str, dict[str, str]]:
    return json.loads((aligned / "manifest.json").read_text())["inputs"]


def test_a_copied_store_exports_all_its_demos(cli, store, tmp_path):
    r = cli("export", "lerobot", _aligned(store), "--out", tmp_path / "ds", "--no-videos")
    assert r.code == 0 and "3 episodes" in r.out, r


def test_an_input_pointed_at_another_demo_is_refused_naming_both(cli, store, tmp_path):
    aligned = _aligned(store)
    names = sorted(_inputs(aligned))
    other = Path(_inputs(aligned)[names[0]]["path"]).name
    _point(aligned, names[1], store / other)
    r = cli("export", "lerobot", aligned, "--out", tmp_path / "ds", "--no-videos")
    refused(r, names[1], other, "not the recorded")
    assert not (tmp_path / "ds").exists()
    refused(cli("report", aligned, "-o", tmp_path / "rep"), "not the recorded")
    assert not (tmp_path / "rep").exists()


def test_an_input_pointed_outside_the_store_is_never_read(cli, store, tmp_path):
    aligned = _aligned(store)
    name = sorted(_inputs(aligned))[0]
    src = store / Path(_inputs(aligned)[name]["path"]).name
    outside = tmp_path / "elsewhere" / "my-demo"
    shutil.copytree(src, outside)
    shutil.rmtree(src)  # not in the store any more: only the outside copy is left
    _point(aligned, name, outside)
    r = cli("export", "lerobot", aligned, "--out", tmp_path / "ds", "--no-videos")
    refused(r, "outside the store", "elsewhere/my-demo")
    with pytest.raises(ArtifactError, match="outside the store"):
        find_input(open_artifact(aligned), name, "demo")


def test_a_malformed_input_entry_is_one_line(store):
    aligned = _aligned(store)
    m = json.loads((aligned / "manifest.json").read_text())
    name = sorted(m["inputs"])[0]
    m["inputs"][name]["path"] = 7
    (aligned / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match=rf"inputs.{name}.path must be a string"):
        find_input(open_artifact(aligned), name, "demo")
