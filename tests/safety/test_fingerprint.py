"""Cache keys include the code's fingerprint: an algorithm change is a new key, no bump needed."""

from __future__ import annotations

from pathlib import Path

from cutpipe.core import artifacts, fingerprint
from cutpipe.core.artifacts import ArtifactData, InputRef, Store
from tests.core.test_artifacts import wrench_table

INPUTS = {"recording": InputRef("x.mcap", "a" * 64)}


def compute() -> ArtifactData:
    return ArtifactData("recording", tables={"wrench": wrench_table()})


def test_source_hash_sees_an_edit_of_any_source_file(tmp_path: Path) -> None:
    pkg = tmp_path / "stage"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "algo.py").write_text("def f(x):\n    return x + 1\n")
    (pkg / "notes.txt").write_text("not code")
    before = fingerprint.source_hash(pkg)
    fingerprint.source_hash.cache_clear()
    (pkg / "notes.txt").write_text("other words")
    assert fingerprint.source_hash(pkg) == before  # not source
    fingerprint.source_hash.cache_clear()
    (pkg / "sub" / "algo.py").write_text("def f(x):\n    return x + 2\n")
    assert fingerprint.source_hash(pkg) != before
    fingerprint.source_hash.cache_clear()


def test_every_stage_package_is_fingerprinted() -> None:
    for kind in ("recording", "calibration", "demo", "aligned_set", "skill", "simulation"):
        fp = fingerprint.code_fingerprint(kind)
        assert fp["cutpipe.core"] and fp["cutpipe.ingest"] and fp["pyarrow"] != "absent"
    assert "cutpipe.sim" in fingerprint.code_fingerprint("simulation")
    assert "scikit-learn" in fingerprint.code_fingerprint("skill")


def test_a_changed_stage_source_is_a_new_key_and_a_recomputation(tmp_path, monkeypatch) -> None:
    store = Store(tmp_path)
    first, skipped = store.run("recording", {}, INPUTS, compute)
    assert not skipped
    again, skipped = store.run("recording", {}, INPUTS, compute)
    assert skipped and again.path == first.path  # unchanged code: reused
    real = fingerprint.code_fingerprint("recording")
    changed = {**real, "cutpipe.ingest": "0" * 64}  # as if a detection algorithm was edited
    monkeypatch.setattr(artifacts, "code_fingerprint", lambda kind: changed)
    other, skipped = store.run("recording", {}, INPUTS, compute)
    assert not skipped and other.manifest["key"] != first.manifest["key"]
    assert (other.path / "wrench.parquet").read_bytes() == (
        first.path / "wrench.parquet"
    ).read_bytes()
