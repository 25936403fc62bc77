"""Batch retraining sees the store: a changed, moved or other store, or a new demo, reruns."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _make(folder: Path, store: Path, *flags: str) -> subprocess.CompletedProcess[str]:
    shim = folder / "cutpipe"
    return subprocess.run(
        ["make", "-C", str(folder), f"CUTPIPE={shim}", f"STORE={store}", *flags, "all"],
        capture_output=True,
        text=True,
        timeout=600,
    )


def _stale(folder: Path, store: Path) -> bool:
    """make -q: exit 1 when a target would be rebuilt."""
    r = _make(folder, store, "-q")
    assert r.returncode in (0, 1), r.stderr
    return r.returncode == 1


def test_make_reruns_for_a_new_demo_a_changed_store_or_another_store(
    small_pipeline: Path, tmp_path: Path
) -> None:
    src = small_pipeline.parent
    batch = tmp_path / "pipelines"
    shutil.copytree(src / "calibration", tmp_path / "calibration")
    shutil.copytree(src / "demos", tmp_path / "demos")
    shutil.copy(src / "cutpipe.toml", tmp_path / "cutpipe.toml")
    batch.mkdir()
    shutil.copy(ROOT / "pipelines" / "Makefile", batch / "Makefile")
    text = small_pipeline.read_text().replace(
        'config = "cutpipe.toml"', 'config = "../cutpipe.toml"'
    )
    text = text.replace('"calibration/', '"../calibration/').replace('"demos/', '"../demos/')
    (batch / "small.toml").write_text(text)
    shim = batch / "cutpipe"
    shim.write_text(
        f'#!/bin/sh\nPYTHONPATH={ROOT} exec {sys.executable} -m cutpipe.cli.main "$@"\n'
    )
    shim.chmod(0o755)
    store = tmp_path / "store"

    r = _make(batch, store)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (store / ".stamps" / "small.done").is_file()
    assert not _stale(batch, store)  # nothing changed: nothing to do

    assert _stale(batch, tmp_path / "other")  # another store has no skill yet
    moved = tmp_path / "moved"
    store.rename(moved)
    assert _stale(batch, store)  # the store moved away
    moved.rename(store)
    assert not _stale(batch, store)

    skill = next(store.glob("skill-*"))
    shutil.rmtree(skill)  # an artifact removed from the store
    assert _stale(batch, store)
    r = _make(batch, store)  # reruns: fit again (the rest is reused)
    assert r.returncode == 0 and skill.is_dir(), r.stderr[-2000:]
    assert not _stale(batch, store)

    time.sleep(1.1)  # coarse file-system timestamps
    demo = next((tmp_path / "demos").glob("*.mcap"))
    shutil.copy(demo, demo.with_name("new_demo.mcap"))  # a new demo matching the glob
    assert _stale(batch, store)
