"""The simulate stage on a fitted synthetic skill: artifact, figures, refusals."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.artifacts import Artifact, Store, open_artifact
from cutpipe.core.config import Config, config_from_dict
from cutpipe.core.errors import ConfigError, SchemaVersionError
from cutpipe.sim.errors import SimulationError
from cutpipe.sim.metrics import ringing_fraction
from cutpipe.sim.params import parse_offsets, sim_params
from cutpipe.sim.run import run_simulate
from cutpipe.sim.summary import summarize


@pytest.fixture(scope="module")
def sim(tmp_path_factory: pytest.TempPathFactory, sim_skill: Artifact) -> Artifact:
    store = Store(tmp_path_factory.mktemp("sim"))
    art, skipped = run_simulate(store, sim_skill.path, Config(), offsets="-0.01:0.02:0.01")
    assert not skipped
    return art


def test_simulation_artifact_has_every_run_and_no_nan(sim: Artifact) -> None:
    runs = sim.table("runs").to_pylist()
    assert {(r["controller"], r["offset_m"]) for r in runs} == {
        (c, o) for c in ("ivac", "position", "press-push-slice") for o in (-0.01, 0.0, 0.01, 0.02)
    }
    traces = sim.table("traces")
    for name in traces.column_names:
        col = traces.column(name).to_numpy(zero_copy_only=False)
        if col.dtype.kind == "f":
            assert np.isfinite(col).all(), name
    assert sim.table("kerf").num_rows > 0


def test_ivac_bounds_the_peak_force_where_the_position_baseline_grows(sim: Artifact) -> None:
    s = summarize(sim)
    peaks = s["peak_force_n"]  # offsets -0.01, 0, +0.01, +0.02
    # the rise from offset 0 to +0.02 (the cutting force itself is the same for both)
    rise = {c: v[-1] - v[1] for c, v in peaks.items()}
    assert rise["position"] > 2.5 * rise["ivac"]
    g = s["peak_force_growth_n_per_m"]
    assert g["position"] > 2.5 * g["ivac"]
    by = {(r["controller"], r["offset_m"]): r for r in s["runs"]}
    # a rigid board (1e5 N/m): the position baseline pushes 20 mm into it until the stop
    assert by[("position", 0.02)]["status"] == "stopped"
    assert by[("position", 0.02)]["peak_plate_force_n"] >= 300.0  # the force limit
    # IVAC gives way on its own spring: F_ff + K times the 20 mm the board stops it early
    assert by[("ivac", 0.02)]["status"] == "ok"
    assert (
        by[("ivac", 0.02)]["peak_plate_force_n"]
        < 0.1 * by[("position", 0.02)]["peak_plate_force_n"]
    )
    assert s["admittance_update"] == "implicit"
    assert s["plate_stiffness_max_n_m"] > 1e9 > 1e4 > s["plate_stiffness_max_explicit_n_m"]
    assert by[("position", 0.0)]["cut_length_pct"] == pytest.approx(100.0)
    assert by[("position", -0.01)]["cut_length_pct"] < 100.0  # plate too low: not through
    assert set(s["table2"]["ivac"]) == {"fx", "fy", "fz", "tx", "ty", "tz"}


def test_ivac_does_not_chatter_on_the_default_tissue_and_plate(sim: Artifact) -> None:
    """Sign changes of delta-fz per second of contact: up to 49 for a loop ringing at 25 Hz.

    On the 1e5 N/m board they reach 3.2 per second at -10 mm with K_z = 500 N/m, 4.1 with
    the default height rule (K_z 44 N/m here: a compliant axis lets the knife follow the
    cutting force's roughness, the kerf's bins engaging one by one; its spectrum has 0.8 %
    above 12.5 Hz). The spectrum decides: a loop ringing at 25 Hz puts over half the contact
    force's power above 12.5 Hz (test_controller: the explicit update above its bound), white
    roughness half; the count only has to stay far below a ringing loop's.
    """
    ivac = [r for r in summarize(sim)["runs"] if r["controller"] == "ivac"]
    assert any(r["plate_chatter_per_s"] > 0.0 for r in ivac)  # the plate is met
    for r in ivac:
        assert r["chatter_per_s"] < 5.0, r  # a loop ringing at 25 Hz: up to 49
        assert r["plate_chatter_per_s"] < 3.0, r
        assert r["stability_index_max"] < 1.5, r
    traces = sim.table("traces").to_pydict()
    ctrl = np.array(traces["controller"])
    off = np.array(traces["offset_m"])
    fz = np.array(traces["contact_fz"])
    for o in np.unique(off):
        sel = (ctrl == "ivac") & (off == o)
        f = fz[sel]
        assert ringing_fraction(f, np.abs(f) > 0.0, 0.02) < 0.05, o


def test_rerun_reuses_the_simulation(sim: Artifact, sim_skill: Artifact) -> None:
    art, skipped = run_simulate(
        Store(sim.path.parent), sim_skill.path, Config(), offsets="-0.01:0.02:0.01"
    )
    assert skipped and art.path == sim.path


def test_simulate_refuses_a_plate_above_the_start_pose(tmp_path: Path, sim_skill: Artifact) -> None:
    with pytest.raises(SimulationError, match=r"plate offset \+0\.300 m puts the plate at z="):
        run_simulate(Store(tmp_path), sim_skill.path, Config(), offsets="0.3")
    assert not list(Store(tmp_path).artifact_paths())  # the store's lock file aside


def test_simulate_refuses_an_unreachable_workspace(tmp_path: Path, sim_skill: Artifact) -> None:
    cfg = config_from_dict({"simulate": {"base_xyz_m": [3.0, 0.0, 0.0]}}, "far.toml")
    with pytest.raises(SimulationError, match=r"cannot follow the skill: the start pose .* out of"):
        run_simulate(Store(tmp_path), sim_skill.path, cfg, offsets="0")


def test_simulate_refuses_a_skill_of_another_schema_version(
    tmp_path: Path, sim_skill: Artifact
) -> None:
    copy = tmp_path / "skill"
    shutil.copytree(sim_skill.path, copy)
    m = json.loads((copy / "manifest.json").read_text())
    m["schema_version"] = 99
    (copy / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(SchemaVersionError, match="newer than this cutpipe reads"):
        run_simulate(Store(tmp_path / "store"), copy, Config(), offsets="0")


def test_plate_offsets_parse_as_an_inclusive_range() -> None:
    assert parse_offsets("-0.03:0.03:0.01") == (-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03)
    assert parse_offsets("0.01") == (0.01,)
    with pytest.raises(ConfigError, match="--plate-offset: expected start:stop:step"):
        parse_offsets("0.03:-0.03:0.01")


def test_simulate_table_is_validated_field_by_field() -> None:
    with pytest.raises(ConfigError, match=r"bad.toml: \[simulate\] mu: expected a positive"):
        sim_params(config_from_dict({"simulate": {"mu": -1}}, "bad.toml"))
    with pytest.raises(ConfigError, match=r"\[simulate\] plate: unknown key"):
        sim_params(config_from_dict({"simulate": {"plate": 1}}, "bad.toml"))
    with pytest.raises(ConfigError, match="--robot: unknown robot 'kuka'"):
        sim_params(Config(), robot="kuka")
    assert sim_params(Config(), controller="ivac").controllers == ("ivac",)


def test_a_board_too_stiff_for_the_explicit_update_is_refused(
    tmp_path: Path, sim_skill: Artifact
) -> None:
    cfg = config_from_dict({"simulate": {"admittance_update": "explicit"}}, "ex.toml")
    with pytest.raises(
        SimulationError,
        match=r"\[simulate\] plate_stiffness_n_m = 100000 N/m is above the \d+(\.\d+)? N/m the "
        r"explicit admittance update holds",
    ):
        run_simulate(Store(tmp_path), sim_skill.path, cfg, offsets="0")
    with pytest.raises(ConfigError, match=r"admittance_update: expected one of implicit, explicit"):
        sim_params(config_from_dict({"simulate": {"admittance_update": "rk4"}}, "bad.toml"))


def test_opened_simulation_passes_its_schema(sim: Artifact) -> None:
    art = open_artifact(sim.path, "simulation")
    assert art.table("runs").num_rows == 12
