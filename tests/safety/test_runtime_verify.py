"""The robot-side loader verifies a skill's bytes against its manifest before use."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from cutpipe import skill_runtime
from cutpipe.core.npz import npz_bytes


def copy_skill(small_store, tmp_path: Path) -> Path:
    folder = tmp_path / "skill"
    shutil.copytree(small_store["skill"].path, folder)
    return folder


def test_a_skill_whose_goal_was_moved_is_refused(small_store, tmp_path):
    folder = copy_skill(small_store, tmp_path)
    arrays = skill_runtime.load(folder)
    with np.load(io.BytesIO((folder / "skill.npz").read_bytes()), allow_pickle=False) as npz:
        moved = {k: npz[k] for k in npz.files}
    moved["x_goal"] = moved["x_goal"] + np.array([0.5, 0.0, 0.0])
    (folder / "skill.npz").write_bytes(npz_bytes(moved))
    with pytest.raises(ValueError, match="do not match their manifest hashes"):
        skill_runtime.load(folder)
    np.testing.assert_array_equal(arrays["x_goal"], small_store["skill"].arrays("skill")["x_goal"])


def test_a_pinned_content_hash_is_checked(small_store, tmp_path):
    folder = copy_skill(small_store, tmp_path)
    good = small_store["skill"].content_hash
    assert skill_runtime.load(folder, content_hash=good)["x_goal"].shape == (3,)
    with pytest.raises(ValueError, match="is not the expected"):
        skill_runtime.load(folder, content_hash="0" * 64)


def test_a_skill_npz_that_is_a_link_is_refused(small_store, tmp_path):
    folder = copy_skill(small_store, tmp_path)
    (folder / "skill.npz").rename(tmp_path / "elsewhere.npz")
    (folder / "skill.npz").symlink_to(tmp_path / "elsewhere.npz")
    with pytest.raises(ValueError, match="do not match"):
        skill_runtime.load(folder)
