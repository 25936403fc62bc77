"""``[vic]`` keys of the SEDS fit: per-phase components and the motion onset's window."""

from __future__ import annotations

import pytest

from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ConfigError
from cutpipe.vic.params import VicParams, vic_params


def test_per_phase_components_are_read_and_default_to_one_k() -> None:
    assert VicParams().components() == VicParams().seds_components
    p = vic_params(config_from_dict({"vic": {"seds_components_per_phase": " 1, 3,3"}}, "c.toml"))
    assert p.components() == (1, 3, 3)
    assert vic_params(config_from_dict({"vic": {"seds_onset_s": 0.2}}, "c")).seds_onset_s == 0.2


@pytest.mark.parametrize("bad", ["1,3", "1,0,3", "a,b,c", "1,3,3,3"])
def test_bad_per_phase_components_are_refused_in_one_line(bad: str) -> None:
    with pytest.raises(ConfigError, match=r"c.toml: \[vic\] seds_components_per_phase: expected"):
        vic_params(config_from_dict({"vic": {"seds_components_per_phase": bad}}, "c.toml"))


@pytest.mark.parametrize("bad", [-0.1, "0.2", "tremor", True])
def test_an_onset_window_other_than_auto_or_a_non_negative_number_is_refused(bad) -> None:
    with pytest.raises(ConfigError, match=r'c.toml: \[vic\] seds_onset_s: expected "auto" or a'):
        vic_params(config_from_dict({"vic": {"seds_onset_s": bad}}, "c.toml"))


def test_the_onset_window_defaults_to_auto_and_takes_zero() -> None:
    assert VicParams().seds_onset_s == "auto"
    assert vic_params(config_from_dict({}, "c")).seds_onset_s == "auto"
    assert vic_params(config_from_dict({"vic": {"seds_onset_s": 0}}, "c")).seds_onset_s == 0.0


def test_seds_select_takes_data_or_cv_and_refuses_the_rest() -> None:
    assert VicParams().seds_select == ""
    for how in ("data", "cv"):
        assert vic_params(config_from_dict({"vic": {"seds_select": how}}, "c")).seds_select == how
    with pytest.raises(ConfigError, match=r"c.toml: \[vic\] seds_select: expected '', 'data'"):
        vic_params(config_from_dict({"vic": {"seds_select": "bic"}}, "c.toml"))
