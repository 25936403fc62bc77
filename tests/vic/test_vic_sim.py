"""Closed loop on the simulated UR5e: the full method cuts along the tissue, passively."""

from __future__ import annotations

import pytest

from cutpipe.core.artifacts import Store
from cutpipe.learn.run import run_fit
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.params import SimParams
from cutpipe.sim.torque_loop import LoopParams
from cutpipe.sim.vic_setup import Trial, run_trial, vic_sim
from tests.learn.synthetic import aligned_arrays, write_aligned

LOOP = LoopParams(rate_hz=500.0, t_max_s=20.0)


@pytest.fixture(scope="module")
def sim(vic_skill7):
    return vic_sim(vic_skill7, SimParams())


def test_the_full_method_cuts_along_the_tissue_and_stays_passive(sim) -> None:
    run = run_trial(sim, Trial("ffbvi+dsmod+va", 100.0), LOOP)
    f = run.figures
    assert set(run.mode.tolist()) >= {0, 1, 3}, f["stop_reason"]  # approach, cut, leave
    assert f["cut_force_mean_n"] > 1.0  # it cut in contact with the tissue
    assert 0.0 <= f["tank_min_j"] and f["tank_max_j"] <= f["tank_limit_j"] + 1e-9
    assert f["energy_injected_max_j"] <= f["tank_s0_j"] and f["passive"]
    span = run.x[run.mode == 1]
    assert float(span[:, 1].max() - span[:, 1].min()) > 0.05  # along the cut, y in W


def test_a_skill_without_the_vic_part_is_refused(tmp_path, sim) -> None:
    from cutpipe.core.artifacts import open_artifact

    aligned = write_aligned(tmp_path, aligned_arrays(7, 2, 120))
    cfg = tmp_path / "c.toml"
    cfg.write_text("[vic]\nenabled = false\n")
    from cutpipe.core.config import load_config

    skill, _ = run_fit(Store(tmp_path), aligned.path, load_config(cfg))
    with pytest.raises(SimulationError, match="has no variable-impedance part"):
        vic_sim(open_artifact(skill.path), SimParams())
