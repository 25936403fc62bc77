"""Finite or refused: a NaN in a consistent artifact never reaches a stage, a rollout or a robot."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from cutpipe import skill_runtime
from cutpipe.core import finite
from cutpipe.core.artifacts import ArtifactData, Store, open_artifact
from cutpipe.core.errors import ArtifactError
from tests.safety.rewrite import copy_artifact, rehash, set_array, set_cell
from tests.safety.test_outdir import refused


def test_a_nan_skill_with_a_consistent_manifest_is_refused_everywhere(small_store, tmp_path, cli):
    folder = copy_artifact(small_store["skill"].path, tmp_path / "skill")
    set_array(folder, "skill", "dmp_weights_pos", np.nan, (3, 1))
    with pytest.raises(ArtifactError, match=r"'dmp_weights_pos' holds nan at \[3, 1\]"):
        open_artifact(folder)
    with pytest.raises(skill_runtime.SkillError, match=r"'dmp_weights_pos' is nan at index \[3, 1"):
        skill_runtime.load(folder)
    out = tmp_path / "cut.parquet"
    refused(cli("rollout", folder, "--out", out), "dmp_weights_pos", "skill.npz")
    assert not out.exists()


def test_an_infinite_scalar_of_a_calibration_is_refused(small_store, tmp_path):
    folder = copy_artifact(small_store["calibration"].path, tmp_path / "cal")
    set_array(folder, "calibration", "T_world_cam1", np.inf, (0, 3))
    with pytest.raises(ArtifactError, match=r"calibration.npz: array 'T_world_cam1' holds inf"):
        open_artifact(folder)


@pytest.mark.parametrize(
    ("kind", "table", "column"),
    [("demo", "demo", "x"), ("aligned_set", "aligned", "fz")],
)
def test_a_nan_cell_of_a_demo_or_aligned_set_is_refused_naming_the_row(
    small_store, tmp_path, kind, table, column
):
    folder = copy_artifact(small_store[kind].path, tmp_path / kind)
    set_cell(folder, table, column, 7, float("nan"))
    with pytest.raises(ArtifactError, match=rf"column '{column}' of table '{table}' .* row 7"):
        open_artifact(folder)


def test_a_zip_bomb_npz_is_refused_before_it_inflates(small_store, tmp_path, monkeypatch):
    folder = copy_artifact(small_store["skill"].path, tmp_path / "skill")
    size = sum(i.file_size for i in zipfile.ZipFile(folder / "skill.npz").infolist())
    monkeypatch.setitem(finite.NPZ_MAX_BYTES, "skill", size - 1)
    with pytest.raises(ArtifactError, match="over the skill bound"):
        open_artifact(folder)
    monkeypatch.setattr(skill_runtime, "MAX_NPZ_BYTES", size - 1)
    with pytest.raises(skill_runtime.SkillError, match="inflates to"):
        skill_runtime.load(folder)


def test_an_npy_header_claiming_more_than_its_member_is_refused(small_store, tmp_path):
    folder = copy_artifact(small_store["skill"].path, tmp_path / "skill")
    buf = io.BytesIO()
    with zipfile.ZipFile(folder / "skill.npz") as src, zipfile.ZipFile(buf, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "x0.npy":  # a header of 10^12 float64 over 24 bytes of data
                head = np.lib.format.header_data_from_array_1_0(np.zeros(3))
                head["shape"] = (10**12,)
                out = io.BytesIO()
                np.lib.format.write_array_header_1_0(out, head)
                data = out.getvalue() + np.zeros(3).tobytes()
            dst.writestr(info.filename, data)
    (folder / "skill.npz").write_bytes(buf.getvalue())
    rehash(folder)
    with pytest.raises(ArtifactError, match=r"x0.npy claims shape \(1000000000000,\)"):
        open_artifact(folder)
    with pytest.raises(skill_runtime.SkillError):
        skill_runtime.load(folder)


def test_a_stage_result_with_a_nan_is_never_written(small_store, tmp_path):
    demo = small_store["demo"]
    tables = {t.name: demo.table(t.name) for t in demo.spec.tables if demo.has_table(t.name)}
    fx = tables["demo"].column("fx").to_pylist()
    fx[2] = float("inf")
    tables["demo"] = tables["demo"].set_column(tables["demo"].column_names.index("fx"), "fx", [fx])
    store = Store(tmp_path / "store")
    with pytest.raises(ArtifactError, match="column 'fx' of table 'demo' holds inf at row 2"):
        store.write(ArtifactData("demo", tables=tables), key="k" * 64, params={}, inputs={})
    assert store.artifact_paths() == [] and not list(store.root.glob(".tmp-*"))


def test_inspect_shows_a_nan_skill_as_refused(small_store, tmp_path, cli):
    folder = copy_artifact(small_store["skill"].path, tmp_path / "skill")
    set_array(folder, "skill", "x_goal", np.nan, 1)
    r = cli("inspect", folder)
    assert r.code == 0 and "values" in r.out and "'x_goal' holds nan at [1]" in r.out, r
