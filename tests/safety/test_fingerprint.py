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


def test_every_stage_is_fingerprinted_with_its_libraries() -> None:
    for kind in ("recording", "calibration", "demo", "aligned_set", "skill", "simulation"):
        fp = fingerprint.code_fingerprint(kind)
        assert len(fp["cutpipe.code"]) == 64 and fp["pyarrow"] != "absent"
        mods = fingerprint.code_modules(kind)
        assert "cutpipe.core.artifacts" in mods and "cutpipe.cli" not in mods
    assert "pin" in fingerprint.code_fingerprint("simulation")
    assert "scikit-learn" in fingerprint.code_fingerprint("skill")
    assert "cutpipe.robots" in fingerprint.code_modules("simulation")
    assert "cutpipe.sim.run" not in fingerprint.code_modules("skill")


def _copy_package(tmp_path: Path) -> Path:
    import shutil

    root = tmp_path / "cutpipe"
    shutil.copytree(
        Path(fingerprint.__file__).parents[1], root, ignore=shutil.ignore_patterns("__pycache__")
    )
    return root


def test_an_edit_of_a_module_reached_through_another_package_is_a_new_key(tmp_path) -> None:
    """``vic/phases.py`` is reached by ``demo`` through ``align`` and by ``skill`` through
    ``learn`` → ``vic``: a constant edited there changes both keys, not the recording's."""
    root = _copy_package(tmp_path)
    before = {k: fingerprint.code_fingerprint(k, root) for k in ("recording", "demo", "skill")}
    phases = root / "vic" / "phases.py"
    text = phases.read_text()
    assert "contact_force_n: float = 1.0" in text
    phases.write_text(text.replace("contact_force_n: float = 1.0", "contact_force_n: float = 1.5"))
    fingerprint._fingerprint.cache_clear()
    after = {k: fingerprint.code_fingerprint(k, root) for k in before}
    assert after["demo"] != before["demo"] and after["skill"] != before["skill"]
    assert after["recording"] == before["recording"]
    fingerprint._fingerprint.cache_clear()


def test_a_lazily_imported_and_a_registry_named_module_are_in_the_closure(tmp_path) -> None:
    """Imports inside functions and ``"module:function"`` strings count: an edit of the
    press-push-slice controller (named by the registry only) changes the simulation key."""
    root = _copy_package(tmp_path)
    assert "cutpipe.sim.pps" in fingerprint.code_modules("simulation", root)
    before = fingerprint.code_fingerprint("simulation", root)
    pps = root / "sim" / "pps.py"
    pps.write_text(pps.read_text() + "\n# an edit\n")
    fingerprint._fingerprint.cache_clear()
    assert fingerprint.code_fingerprint("simulation", root) != before
    fingerprint._fingerprint.cache_clear()


def test_the_distribution_map_names_installed_distributions_of_the_stages_imports() -> None:
    from importlib import metadata

    table = metadata.packages_distributions()
    for name, dist in fingerprint.DISTRIBUTION_OF.items():
        if name in table:  # some (pinocchio) do not declare their top-level names
            assert dist in table[name], (name, table[name])
    for kind in fingerprint.KIND_ENTRY:
        for dist, version in fingerprint.code_fingerprint(kind).items():
            if not dist.startswith("cutpipe."):
                assert version != "absent", (kind, dist)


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
