"""A manifest is verified, not trusted: every tampering case is refused, naming no outside path."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store, open_artifact
from cutpipe.core.errors import ArtifactError
from tests.core.test_artifacts import wrench_table

INPUTS = {"recording": InputRef("x.mcap", "a" * 64)}
KEY = "k" * 64


def written(tmp_path: Path) -> Artifact:
    data = ArtifactData("recording", tables={"wrench": wrench_table()}, report={"n": 5})
    return Store(tmp_path / "store").write(data, key=KEY, params={}, inputs=INPUTS)


def edit_manifest(art: Artifact, edit) -> None:
    m = json.loads((art.path / "manifest.json").read_text())
    edit(m)
    (art.path / "manifest.json").write_text(json.dumps(m))


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_an_edited_table_without_files_gets_a_new_content_hash_or_is_refused(tmp_path):
    art = written(tmp_path)
    old = art.content_hash
    pq.write_table(wrench_table(seed=3), art.path / "wrench.parquet")
    edit_manifest(art, lambda m: m.pop("files"))
    with pytest.raises(ArtifactError, match="content_hash does not match its data files"):
        open_artifact(art.path)
    edit_manifest(art, lambda m: m.pop("content_hash"))  # a minimal manifest: hashed here
    back = open_artifact(art.path)
    assert back.content_hash != old and len(back.content_hash) == 64
    # ... and the store does not reuse it under the old key: it is recomputed.
    store = Store(art.path.parent)
    assert store.lookup("recording", KEY) is None


def test_an_edited_content_hash_is_refused(tmp_path):
    art = written(tmp_path)
    edit_manifest(art, lambda m: m.update(content_hash="0" * 64))
    with pytest.raises(ArtifactError, match="content_hash does not match"):
        open_artifact(art.path)


def test_a_data_file_left_out_of_files_is_still_verified(tmp_path):
    art = written(tmp_path)
    pq.write_table(wrench_table(seed=3), art.path / "wrench.parquet")
    edit_manifest(art, lambda m: m.update(files={}))
    with pytest.raises(ArtifactError, match="not listed in the manifest"):
        open_artifact(art.path)


@pytest.mark.parametrize(
    "name",
    ["/etc/passwd", "../../outside.parquet", "../x", "sub/wrench.parquet", "..", "", "a\\b"],
)
def test_a_files_name_outside_the_folder_is_refused_and_not_named(tmp_path, name):
    art = written(tmp_path)
    outside = tmp_path / "outside.parquet"
    outside.write_bytes(b"secret")
    digest = sha(Path("/etc/passwd")) if name == "/etc/passwd" else sha(outside)
    edit_manifest(art, lambda m: m["files"].update({name: digest}))
    with pytest.raises(ArtifactError, match="not a plain file name") as err:
        open_artifact(art.path)
    msg = str(err.value).replace(str(art.path), "ART")
    assert "passwd" not in msg and "outside" not in msg and ".." not in msg


def test_a_wrong_digest_of_an_outside_file_gives_the_same_message(tmp_path):
    """No hash oracle: right or wrong digest of an outside file, one and the same refusal."""
    art = written(tmp_path)
    outside = tmp_path / "outside.parquet"
    outside.write_bytes(b"secret")
    msgs = []
    for digest in (sha(outside), "0" * 64):
        edit_manifest(art, lambda m, d=digest: m["files"].update({"../outside.parquet": d}))
        with pytest.raises(ArtifactError) as err:
            open_artifact(art.path)
        msgs.append(str(err.value))
    assert msgs[0] == msgs[1]


def test_a_data_file_that_is_a_symlink_to_outside_is_refused(tmp_path):
    art = written(tmp_path)
    outside = tmp_path / "elsewhere.parquet"
    (art.path / "wrench.parquet").rename(outside)
    os.symlink(outside, art.path / "wrench.parquet")  # same bytes, same digest: still refused
    with pytest.raises(ArtifactError, match="is a link") as err:
        open_artifact(art.path)
    assert "elsewhere" not in str(err.value).replace(str(art.path), "ART")
    edit_manifest(art, lambda m: (m.pop("files"), m.pop("content_hash")))
    with pytest.raises(ArtifactError, match="is a link"):
        open_artifact(art.path)


def test_an_untampered_artifact_still_reads(tmp_path):
    art = written(tmp_path)
    assert open_artifact(art.path).content_hash == art.content_hash
