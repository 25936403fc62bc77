"""The robot-side loader raises one error type, SkillError (a ValueError), for every bad skill."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cutpipe import skill_runtime
from tests.safety.rewrite import copy_artifact, drop_array, rehash, set_array


def _manifest(text: str) -> Callable[[Path], None]:
    return lambda f: (f / "manifest.json").write_text(text)


def _edit(**changes: object) -> Callable[[Path], None]:
    def edit(f: Path) -> None:
        m = json.loads((f / "manifest.json").read_text())
        m.update(changes)
        (f / "manifest.json").write_text(json.dumps(m))

    return edit


#: name -> a tampering of a copy of a good skill folder.
CORPUS: dict[str, Callable[[Path], None]] = {
    "manifest a list": _manifest("[1, 2, 3]"),
    "manifest a string": _manifest('"skill"'),
    "manifest a number": _manifest("2"),
    "manifest not JSON": _manifest("{kind: skill"),
    "manifest not UTF-8": lambda f: (f / "manifest.json").write_bytes(b"\xff\xfe{}"),
    "manifest missing": lambda f: (f / "manifest.json").unlink(),
    "manifest a folder": lambda f: ((f / "manifest.json").unlink(), (f / "manifest.json").mkdir()),
    "manifest 5000 nested brackets": _manifest("[" * 5000 + "]" * 5000),
    "kind recording": _edit(kind="recording"),
    "kind a list": _edit(kind=["skill"]),
    "schema_version true": _edit(schema_version=True),
    "schema_version a string": _edit(schema_version="2"),
    "schema_version 3": _edit(schema_version=3),
    "files missing": _edit(files=None),
    "files a list": _edit(files=["skill.npz"]),
    "files a number as hash": _edit(files={"skill.npz": 7}),
    "files naming another file": _edit(files={"skill.npz": "0" * 64, "../x.npz": "0" * 64}),
    "content_hash wrong": _edit(content_hash="0" * 64),
    "skill.npz missing": lambda f: (f / "skill.npz").unlink(),
    "skill.npz not a zip": lambda f: ((f / "skill.npz").write_bytes(b"not a zip"), rehash(f)),
    "skill.npz truncated": lambda f: (
        (f / "skill.npz").write_bytes((f / "skill.npz").read_bytes()[:500]),
        rehash(f),
    ),
    "array x0 missing": lambda f: drop_array(f, "skill", "x0"),
    "array ref_wrench missing": lambda f: drop_array(f, "skill", "ref_wrench"),
    "NaN in dmp_weights_pos": lambda f: set_array(f, "skill", "dmp_weights_pos", np.nan, (0, 0)),
    "inf in tau_s": lambda f: set_array(f, "skill", "tau_s", np.inf),
    "x_goal of shape (2,)": lambda f: set_array(f, "skill", "x_goal", np.zeros(2)),
    "dt_s zero": lambda f: set_array(f, "skill", "dt_s", 0.0),
    "x0 complex": lambda f: set_array(f, "skill", "x0", np.zeros(3, dtype=complex)),
    "x0 of strings": lambda f: set_array(f, "skill", "x0", np.array(["a", "b", "c"])),
}


@pytest.mark.parametrize("case", sorted(CORPUS))
def test_every_bad_skill_raises_skill_error_in_one_line(small_store, tmp_path, case):
    folder = copy_artifact(small_store["skill"].path, tmp_path / "skill")
    CORPUS[case](folder)
    with pytest.raises(skill_runtime.SkillError) as info:
        skill_runtime.load(folder)
    msg = str(info.value)
    assert "\n" not in msg and str(folder) in msg, msg
    assert len(msg.replace(str(folder), "F")) <= 160, msg
    if case.startswith(("manifest", "kind", "schema", "files", "content")):
        with pytest.raises(skill_runtime.SkillError):
            skill_runtime.load_vic(folder)


def test_skill_error_is_a_value_error_and_a_good_skill_loads(small_store):
    assert issubclass(skill_runtime.SkillError, ValueError)
    arrays = skill_runtime.load(small_store["skill"].path)
    assert set(skill_runtime.SHAPES) <= set(arrays)
