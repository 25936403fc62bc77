"""Demos that cut shallower than the sample: the trials' tissue is thinner than the contact
model's through-cut ligament (δ_y + tol), and the cut is still measured against what the
skill's own reference cuts.

On the generator's seed 3 with 10 mm deep demos the tissue is 3.3 mm high (the demos' first
contact above the cut's deepest point) against δ_y + tol = 6 mm: ``through_cut`` held for every
kerf bin before any cut, the expected cut was the whole block (the reference enters 57 % of
it), and the full method failed at 78 % long, 0 % deep, with an empty stop reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.core.artifacts import Store
from cutpipe.core.config import Config
from cutpipe.learn.run import run_fit
from cutpipe.sim.params import SimParams
from cutpipe.sim.torque_loop import LoopParams
from cutpipe.sim.vic_setup import (
    Trial,
    _contact,
    cut_through,
    run_trial,
    short_cut_reason,
    vic_sim,
)
from cutpipe.synth.demos import DemoParams
from tests.learn.synthetic import aligned_arrays, write_aligned


@pytest.fixture(scope="module")
def shallow(tmp_path_factory):
    root = tmp_path_factory.mktemp("vic_shallow")
    aligned = write_aligned(root, aligned_arrays(3, 3, 300, DemoParams(depth_m=0.01)))
    skill, _ = run_fit(Store(root), aligned.path, Config())
    return vic_sim(skill, SimParams())


def test_an_uncut_thin_tissue_is_not_cut_through(shallow) -> None:
    p = shallow.params
    assert shallow.box0.size[2] < p.tissue_yield_m + p.through_tol_m  # what this file is about
    cm = _contact(p, shallow.box0, 0.0, 100.0)
    assert cm.through_cut(p.through_tol_m).all()  # the contact model's ligament alone
    assert not cut_through(cm, p.through_tol_m).any()
    # the expected cut is what the reference cuts, not the whole block
    assert 0 < shallow.expected.sum() < 0.9 * len(shallow.expected)


def test_the_full_method_cuts_through_a_tissue_from_shallow_demos(shallow) -> None:
    f = run_trial(shallow, Trial("ffbvi+dsmod+va", 100.0), LoopParams()).figures
    assert f["success"], (f["stop_reason"], f["cut_length_pct"], f["cut_depth_pct"])
    assert f["passive"] and f["stop_reason"] == ""


def test_a_cut_that_ends_short_says_so(shallow) -> None:
    p = shallow.params
    cm = _contact(p, shallow.box0, 0.0, 100.0)
    fig = {"cut_length_pct": 0.0, "cut_depth_pct": 0.0}
    missed = shallow.expected & ~cut_through(cm, p.through_tol_m)
    reason = short_cut_reason(cm, missed, fig)
    assert reason.startswith("the cut ended short: 0.0 % long, 0.0 % deep;")
    j = np.flatnonzero(shallow.expected)
    assert f"{1e3 * cm.u_centres[j[0]]:+.1f} to {1e3 * cm.u_centres[j[-1]]:+.1f} mm" in reason
