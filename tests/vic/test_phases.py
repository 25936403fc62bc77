"""Phase segmentation against the generator's template phases."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.vic.errors import VicError
from cutpipe.vic.phases import PhaseParams, phase_labels, segment_phases
from tests.vic.synthetic import truth_demos


@pytest.mark.parametrize("seed", [0, 3])
def test_phases_match_the_template_knots(seed: int) -> None:
    for d in truth_demos(seed, 3):
        ph = segment_phases(d.t, d.x, d.wrench_flange[:, :3], PhaseParams(), d.name)
        # the slice's segment starts at template phase 0.35 (from rest) and the lift at 0.8:
        # the cut starts once the slice moves, the press before it stays in phase 1
        t_start = d.t[np.argmax(d.phi >= 0.35)]
        t_lift = d.t[np.argmax(d.phi >= 0.8)]
        assert 0.0 < d.t[ph.cut_start] - t_start < 0.6
        assert 0.0 < d.t[ph.cut_end] - t_lift < 0.4
        # in the cut phase the blade is in the tissue
        assert np.all(np.linalg.norm(d.force_world[ph.cut_start : ph.cut_end], axis=1) > 0.5)
        assert abs(ph.cut_dir_world[1]) > 0.99  # the template slices along +y
        lab = phase_labels(ph)
        assert lab[0] == 1 and lab[-1] == 3 and np.all(np.diff(lab) >= 0)


def test_a_demo_without_contact_is_refused_naming_it() -> None:
    d = truth_demos(0, 1)[0]
    with pytest.raises(VicError, match=r"demo demo_00: no contact .* no cut phase"):
        segment_phases(d.t, d.x, np.zeros((len(d.t), 3)), PhaseParams(), d.name)


def test_a_too_short_phase_is_refused() -> None:
    d = truth_demos(0, 1)[0]
    with pytest.raises(
        VicError, match=r"demo demo_00: phase \d has \d+ samples.* too short to fit a DS"
    ):
        segment_phases(d.t, d.x, d.wrench_flange[:, :3], PhaseParams(min_phase_samples=250), d.name)
