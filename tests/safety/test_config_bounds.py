"""Bounds for the config keys that size work or memory; bool is not an int."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from cutpipe.config_check import check_config
from cutpipe.core.artifacts import open_artifact
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ArtifactError, ConfigError


@pytest.mark.parametrize(
    ("doc", "match"),
    [
        ({"ingest": {"workers": 100000}}, r"\[ingest\] workers: expected 0\.\.\d+ \(this machine"),
        ({"marker": {"id": 99999999999}}, r"\[marker\] id: expected 0\.\.249 \(the ids of"),
        ({"marker": {"dictionary": "DICT_4X4_50", "id": 50}}, r"expected 0\.\.49"),
        ({"marker": {"size_m": 1e300}}, r"\[marker\] size_m: expected at most 10 m"),
        ({"align": {"rate_hz": 1e-9}}, r"\[align\] rate_hz: expected 1\.\.10000"),
        ({"simulate": {"plate_stiffness_n_m": 1e300}}, r"plate_stiffness_n_m: expected <= 1e\+12"),
        ({"fit": {"stiffness": 1e300}}, r"\[fit\] stiffness: expected <= 1e\+06"),
        ({"ingest": {"workers": True}}, r"\[ingest\] workers: expected an integer"),
    ],
)
def test_a_key_beyond_its_bound_is_refused_in_one_line(doc, match):
    with pytest.raises(ConfigError, match=match):
        check_config(config_from_dict(doc, "c.toml"))


def test_keys_within_their_bounds_pass():
    most = (os.cpu_count() or 1) * 4
    doc = {"ingest": {"workers": most}, "marker": {"id": 249}, "align": {"rate_hz": 1.0}}
    check_config(config_from_dict(doc, "c.toml"))


def test_schema_version_true_is_not_a_version(small_store, tmp_path):
    folder = tmp_path / "rec"
    shutil.copytree(small_store["recording"].path, folder)
    m = json.loads((folder / "manifest.json").read_text())
    m["schema_version"] = True
    (folder / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ArtifactError, match="schema_version missing or not an integer"):
        open_artifact(folder)
