"""The TOML config is validated field by field."""

from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.config import Config, load_config
from cutpipe.core.errors import ConfigError


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "cutpipe.toml"
    p.write_text(text)
    return p


def test_defaults_follow_design():
    c = load_config(None)
    assert c.marker.dictionary == "DICT_6X6_250" and c.marker.marker_id == 123
    assert c.marker.size_m == 0.060
    assert c.topics.wrench == "/ft_sensor/wrench"
    assert c.topics.cam2_image == "/cam2/image_raw/compressed"


def test_file_names_only_what_differs(tmp_path):
    c = load_config(write(tmp_path, '[marker]\nid = 7\n[topics]\nwrench = "/ati/wrench"\n'))
    assert c.marker.marker_id == 7 and c.marker.size_m == 0.060
    assert c.topics.wrench == "/ati/wrench" and c.topics.cam1_info == "/cam1/camera_info"


def test_tool_transform_is_read_and_checked(tmp_path):
    good = "[tool]\nT_flange_sensor = [[1,0,0,0],[0,1,0,0],[0,0,1,0.04],[0,0,0,1]]\n"
    assert np.allclose(load_config(write(tmp_path, good)).flange_sensor()[2, 3], 0.04)
    bad = "[tool]\nT_flange_sensor = [[2,0,0,0],[0,1,0,0],[0,0,1,0.04],[0,0,0,1]]\n"
    with pytest.raises(ConfigError, match=r"\[tool\] T_flange_sensor: not a rigid transform"):
        load_config(write(tmp_path, bad))


def test_flange_sensor_is_required_for_ft():
    with pytest.raises(ConfigError, match="T_flange_sensor is required"):
        Config().flange_sensor()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[marker]\nsze_m = 0.06\n", r"\[marker\] sze_m: unknown key"),
        ("[marker]\nsize_m = -1\n", r"\[marker\] size_m: expected a finite positive number"),
        ('[marker]\ndictionary = "DICT_9X9"\n', r"\[marker\] dictionary: 'DICT_9X9' is not"),
        ("[topics]\nwrench = 3\n", r"\[topics\] wrench: expected a non-empty string"),
        ('[topics]\nwrench = "ft"\n', r"\[topics\] wrench: topic names start with '/'"),
        ('[ingest]\nrequire = ["wrenches"]\n', r"\[ingest\] require: expected a list of roles"),
        ("[calibrat]\n", r"unknown table \[calibrat\]"),
        ("marker = [", "not valid TOML"),
    ],
)
def test_bad_values_name_table_and_key(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(write(tmp_path, text))


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path / "nope.toml")


def test_every_stage_table_the_docs_name_is_accepted_by_the_whole_config_check(tmp_path):
    """``[vic]`` (docs/variable-impedance.md) passed ``fit`` alone but the up-front check of
    every table refused it as a table with no keys, so ``cutpipe fit -c`` never ran with it."""
    from cutpipe.config_check import check_config

    cfg = load_config(write(tmp_path, "[vic]\nenabled = true\nseds_components = 3\n"))
    assert check_config(cfg) is cfg
    with pytest.raises(ConfigError, match=r"\[vic\] enabled: expected bool, got 3"):
        check_config(load_config(write(tmp_path, "[vic]\nenabled = 3\n")))
