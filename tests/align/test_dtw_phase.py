"""DTW aligns the phase of the cut: against the generator's truth; the tool point in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cutpipe.align import AlignParams
from cutpipe.align.dtw import dtw_align
from cutpipe.align.params import params_from_mapping
from cutpipe.align.toolpoint import tool_point
from cutpipe.core.errors import ConfigError
from cutpipe.synth.demos import DemoParams
from tests.align.phase import cut_progress, cut_spread, phase_spread, truth_tables

STRONG = DemoParams(warp_amplitude=0.9, speed_jitter=0.3)


@pytest.mark.parametrize(
    ("seed", "params"), [(1, DemoParams()), (2, STRONG)], ids=["default", "strong"]
)
def test_dtw_aligns_the_true_cut_progress_within_one_percent(seed: int, params: DemoParams) -> None:
    # Six demos, different speed profiles, offsets of 3-20 mm and tilts of 1-4 degrees.
    series, phases = truth_tables(seed, 6, params)
    p = AlignParams()
    res = dtw_align(series, p.dtw_features, lowpass_s=p.dtw_lowpass_s)
    after = float(np.median(cut_spread(res.j_of_i, phases, res.reference)))
    # The flange's path, unfiltered (the former DTW): the tilt's lever arm shifts the slice.
    old = dtw_align(series, p.dtw_features, lowpass_s=0.0, tool_point_iterations=0)
    before = float(np.median(cut_spread(old.j_of_i, phases, old.reference)))
    assert after <= 0.0065 < before
    assert np.median(phase_spread(res.j_of_i, phases, res.reference)) <= 0.003
    # The estimated tool point lies towards the blade (0.08, 0, 0.10) m from the flange.
    assert 0.03 < res.tool_point[0] < 0.1 and 0.05 < res.tool_point[2] < 0.12


def test_cut_progress_runs_from_zero_to_one_over_the_slice() -> None:
    np.testing.assert_allclose(cut_progress(np.array([0.0, 0.35, 0.575, 0.8, 1.0])),
                               [0.0, 0.0, 0.5, 1.0, 1.0])  # fmt: skip


def test_tool_point_is_recovered_exactly_from_matched_poses() -> None:
    # Closed form: demos x_k = c(t) + b_k - R_k(t) p of one tool point path c(t), tilted.
    rng = np.random.default_rng(4)
    t = np.linspace(0.0, 1.0, 200)
    c = np.column_stack([0.1 * t, np.sin(t), 0.05 * t**2])
    p_true = np.array([0.08, -0.01, 0.1])
    # The tool turns about two axes along the path (about one only, the component of p
    # along that axis never moves, and the constant offsets absorb it).
    pitch = Rotation.from_rotvec(np.column_stack([0.15 * t, 0.1 * t**2, 0 * t]))
    series = []
    for _ in range(4):
        R = Rotation.from_rotvec(rng.normal(0.0, 0.05, 3)) * pitch
        x = c + rng.normal(0.0, 0.01, 3) - R.apply(p_true)
        q = R.as_quat(scalar_first=True)
        series.append({**{a: x[:, i] for i, a in enumerate("xyz")},
                       **{a: q[:, i] for i, a in enumerate(("qw", "qx", "qy", "qz"))}})  # fmt: skip
    same = np.column_stack([np.arange(200), np.arange(200)])
    np.testing.assert_allclose(tool_point(series, 0, [same] * 4), p_true, atol=1e-9)
    # No orientation change at all: the tool point is not observable, the flange is kept.
    still = [{**s, "qw": np.ones(200), "qx": np.zeros(200), "qy": np.zeros(200),
              "qz": np.zeros(200)} for s in series]  # fmt: skip
    np.testing.assert_array_equal(tool_point(still, 0, [same] * 4), np.zeros(3))


def test_dtw_keys_are_validated() -> None:
    p = params_from_mapping({"dtw_tool_point": False, "dtw_lowpass_s": 0.0})
    assert p.dtw_tool_point is False and p.dtw_lowpass_s == 0.0
    with pytest.raises(ConfigError, match=r"\[align\] dtw_tool_point: expected true or false"):
        params_from_mapping({"dtw_tool_point": 1})
    with pytest.raises(ConfigError, match=r"\[align\] dtw_lowpass_s: expected a number >= 0"):
        params_from_mapping({"dtw_lowpass_s": -0.1})
