"""Press, push, slice on the simulated arm: separation, the force held, energy, decomposition."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cutpipe.core.artifacts import Artifact
from cutpipe.core.errors import ConfigError
from cutpipe.sim.params import MATERIALS, SimParams, parse_controllers
from cutpipe.sim.registry import names, register, runner
from cutpipe.sim.stage import simulate


@pytest.fixture(scope="module")
def pps_runs(sim_skill: Artifact) -> dict[str, tuple[dict, dict]]:
    out = {}
    for material, mu in MATERIALS.items():
        p = replace(SimParams(), controllers=("press-push-slice",), plate_offsets_m=(0.0,), mu=mu)
        data = simulate(sim_skill, p)
        traces = data.tables["traces"].to_pydict()
        out[material] = (data.report["runs"][0], traces)
    return out


@pytest.mark.parametrize("material", list(MATERIALS))
def test_press_push_slice_separates_the_block_holding_f_d(
    pps_runs: dict[str, tuple[dict, dict]], material: str
) -> None:
    run, tr = pps_runs[material]
    assert run["status"] == "ok", run["stop_reason"]
    assert run["separated"]  # the kerf runs through the whole cross-section
    assert run["cut_length_pct"] == pytest.approx(100.0)
    assert run["slice_force_err_pct"] < 10.0  # within 10 % of f_d after settling
    phase = np.asarray(tr["phase"])
    assert set(np.unique(phase)) == {1, 2, 3, 4}  # press, push, slice, lift in order
    assert (np.diff(phase) >= 0).all()
    # the energy balance: knife work = G x new surface + friction + board (+ stored)
    assert abs(run["energy_residual_pct"]) < 2.0
    assert run["fracture_energy_j"] == pytest.approx(100.0 * 0.10 * 0.04, rel=0.02)


def test_the_sensor_reads_the_sum_of_the_modelled_forces(
    pps_runs: dict[str, tuple[dict, dict]],
) -> None:
    _, tr = pps_runs["onion"]
    col = {k: np.asarray(v, dtype=np.float64) for k, v in tr.items() if k not in ("controller",)}
    for a in "xyz":
        parts = col[f"fracture_f{a}"] + col[f"friction_f{a}"] + col[f"board_f{a}"]
        assert col[f"contact_f{a}"] == pytest.approx(parts, abs=1e-9)
    # the sensor (E) rotated to W is the contact force
    quat = np.column_stack([col[q] for q in ("qw", "qx", "qy", "qz")])
    f_e = np.column_stack([col[a] for a in ("fx", "fy", "fz")])
    w, x, y, z = quat.T
    R = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        1,
    )
    f_w = np.einsum("nij,nj->ni", R, f_e)
    contact = np.column_stack([col[f"contact_f{a}"] for a in "xyz"])
    assert f_w == pytest.approx(contact, abs=1e-6)
    assert np.abs(col["friction_fx"]).max() > 0.0 and col["board_fz"].max() > 0.0


def test_controllers_dispatch_through_the_registry() -> None:
    assert {"ivac", "position", "press-push-slice"} <= set(names())
    assert parse_controllers("both") == ("ivac", "position")
    assert parse_controllers("press-push-slice,ivac") == ("press-push-slice", "ivac")
    with pytest.raises(ConfigError, match="--controller: unknown controller vic"):
        parse_controllers("vic")
    register("test-copy", "cutpipe.sim.controller:run_position")
    try:
        assert "test-copy" in parse_controllers("all")
        assert runner("test-copy").__name__ == "run_position"
    finally:
        from cutpipe.sim.registry import RUNNERS

        del RUNNERS["test-copy"]
