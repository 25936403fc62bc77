"""``cutpipe simulate`` with the variable-impedance controllers and Wu & Billard's experiments.

The tables are checked on hand-made rows against their definitions; one small
stage run (1 trial, 2 s per trial) checks the artifact, its summary, report
page and view end to end.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.artifacts import Artifact, Store, open_artifact
from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ConfigError
from cutpipe.learn.run import run_fit
from cutpipe.sim.params import sim_params
from cutpipe.sim.registry import TORQUE_LEVEL, parse_controllers
from cutpipe.sim.run import run_simulate
from cutpipe.sim.summary import summarize
from cutpipe.sim.vic_controller import VIC_CONTROLLERS
from cutpipe.sim.vic_experiments import plan
from cutpipe.sim.vic_params import VicSimParams, parse_experiments
from cutpipe.sim.vic_tables import table1, table2, table3
from tests.learn.synthetic import aligned_arrays, write_aligned


def _row(exp: str, ctrl: str, g: float, off: float, i: int, **kw: object) -> dict[str, object]:
    base: dict[str, object] = {
        "experiment": exp, "controller": ctrl, "hardness_n_m": g, "offset_m": off, "trial": i,
        "cut_depth_pct": 100.0, "cut_length_pct": 100.0, "peak_approach_force_n": 5.0,
        "cut_force_peak_n": 9.0, "cut_force_mean_n": 4.0, "cut_force_std_n": 1.0,
        "success": True, "stop_reason": "", "passive": True, "tank_min_j": 0.5,
    }  # fmt: skip
    return base | kw


def test_the_registry_lists_the_five_controllers_of_the_paper() -> None:
    assert TORQUE_LEVEL == VIC_CONTROLLERS
    assert parse_controllers("ffbvi+dsmod+va,ivac") == ("ffbvi+dsmod+va", "ivac")
    assert set(parse_controllers("all")) >= set(VIC_CONTROLLERS)


def test_table1_averages_each_cell_and_counts_success() -> None:
    rows = [
        _row("table1", "ffbvi", 100.0, 0.0, 1, cut_depth_pct=50.0, success=False),
        _row("table1", "ffbvi", 100.0, 0.0, 2, peak_approach_force_n=8.0),
        _row("table1", "ffbvi", 200.0, 0.0, 1, passive=False, tank_min_j=0.1),
        _row("table3", "ffbvi", 100.0, 0.0, 1, cut_depth_pct=0.0),  # not Table I
    ]
    t = {(r["controller"], r["hardness_n_m"]): r for r in table1(rows)}
    assert set(t) == {("ffbvi", 100.0), ("ffbvi", 200.0)}
    a = t[("ffbvi", 100.0)]
    assert a["trials"] == 2 and a["cut_depth_pct"] == 75.0 and a["success_pct"] == 50.0
    assert a["peak_contact_force_n"] == 8.0 and a["passive"]
    assert not t[("ffbvi", 200.0)]["passive"] and t[("ffbvi", 200.0)]["tank_min_j"] == 0.1
    assert [r["controller"] for r in table2(rows)] == ["ffbvi"] * 3


def test_table3_marks_failures_and_the_ratio_to_the_expected_height() -> None:
    rows = [
        _row("table3", "ffbvi+dsmod+va", 100.0, 0.0, 1, peak_approach_force_n=4.0),
        _row("table3", "ffbvi+dsmod+va", 100.0, 0.025, 1, peak_approach_force_n=6.0),
        _row("table3", "ffbvi+dsmod+va", 100.0, 0.025, 2, success=False),
        _row("table3", "ffbvi+dsmod", 100.0, 0.0, 1, success=False),
        _row("table3", "ffbvi+dsmod", 100.0, -0.025, 1),
    ]
    t = {(r["controller"], r["offset_m"]): r for r in table3(rows)}
    up = t[("ffbvi+dsmod+va", 0.025)]
    assert up["peak_n"] == [6.0, None] and up["success_pct"] == 50.0 and up["ratio"] == 1.5
    assert t[("ffbvi+dsmod", -0.025)]["ratio"] is None  # nothing at the expected height


def test_the_plan_has_every_cell_and_is_reproducible() -> None:
    p = VicSimParams(experiments=parse_experiments(["vic"], "x"), trials=3)
    trials = plan(p)
    assert len(trials) == 5 * 2 * 3 + 2 * 3 * 3 + 3
    t1 = [q for q in trials if q.experiment == "table1"]
    assert {(q.trial.controller, q.hardness_n_m) for q in t1} == {
        (c, g) for c in VIC_CONTROLLERS for g in (100.0, 200.0)
    }
    g = np.array([q.trial.toughness_n_m / q.hardness_n_m for q in t1])
    assert ((g >= 0.9) & (g <= 1.1)).all() and g.std() > 0  # randomised, within +-10 %
    key = [(q.trial.controller, q.trial.toughness_n_m, q.trial.surface_offset_m) for q in trials]
    again = plan(p)
    assert [
        (q.trial.controller, q.trial.toughness_n_m, q.trial.surface_offset_m) for q in again
    ] == key
    assert [q.trial.push.mode for q in trials if q.trial.push] == ["approach", "cut", "cut"]


def test_experiment_names_and_the_config_table_are_checked() -> None:
    assert parse_experiments(["vic-table2"], "x") == ("vic-table1", "vic-table2")
    assert parse_experiments(["none"], "x") == ()
    with pytest.raises(ConfigError, match="--experiments: unknown experiment 'table9'"):
        sim_params(config_from_dict({}, "c.toml"), experiments="table9")
    bad = config_from_dict({"simulate": {"vic": {"trails": 2}}}, "c.toml")
    with pytest.raises(ConfigError, match=r"c.toml: \[simulate.vic\] trails"):
        sim_params(bad)
    zero = config_from_dict({"simulate": {"vic": {"trials": 0}}}, "c.toml")
    with pytest.raises(ConfigError, match=r"\[simulate.vic\] trials: expected at least 1"):
        sim_params(zero)
    p = sim_params(config_from_dict({"simulate": {"vic": {"experiments": ["vic-fig12"]}}}, "c"))
    assert p.vic.experiments == ("vic-fig12",)


@pytest.fixture(scope="module")
def vic_skill(vic_skill7: Artifact) -> Artifact:
    return vic_skill7


@pytest.fixture(scope="module")
def vic_sim(tmp_path_factory: pytest.TempPathFactory, vic_skill: Artifact) -> Artifact:
    cfg = config_from_dict({"simulate": {"vic": {"t_max_s": 2.0}}}, "t.toml")
    store = Store(tmp_path_factory.mktemp("vic_sim"))
    art, _ = run_simulate(
        store, vic_skill.path, cfg, offsets="0", controller="ivac,ffbvi+dsmod+va",
        experiments="vic", trials=1,
    )  # fmt: skip
    return open_artifact(art.path, "simulation")


def test_the_simulation_carries_every_run_and_experiment(vic_sim: Artifact) -> None:
    assert vic_sim.manifest["schema_version"] == 3
    rows = vic_sim.table("vic_runs").to_pylist()
    cells = {(r["experiment"], r["controller"], r["hardness_n_m"], r["offset_m"]) for r in rows}
    assert cells == (
        {("run", "ffbvi+dsmod+va", 100.0, 0.0)}
        | {("table1", c, g, 0.0) for c in VIC_CONTROLLERS for g in (100.0, 200.0)}
        | {("table3", c, 100.0, o) for c in ("ffbvi+dsmod+va", "ffbvi+dsmod")
           for o in (0.0, 0.025, -0.025)}
        | {("fig12", "ffbvi+dsmod+va", 100.0, 0.0)}
    )  # fmt: skip
    for r in rows:  # passivity, per run
        assert 0.0 <= r["tank_min_j"] <= r["tank_max_j"] <= r["tank_limit_j"] + 1e-9
        assert r["passive"] == (r["energy_injected_max_j"] <= r["tank_s0_j"] * 1.001 + 1e-9)
        assert r["sim_time_s"] <= 2.0 + 1e-9
        if r["cut_length_pct"] >= 99.9:  # cut through along its length: so in depth too
            assert r["cut_depth_pct"] >= 99.9, r
    push = [r for r in rows if r["push_mode"] == "approach"][0]
    assert push["push_start_s"] == pytest.approx(0.5)  # the loop's own start, traced every step
    tr = vic_sim.table("vic_traces").to_pydict()
    t_run = np.asarray(tr["t"])[np.asarray(tr["experiment"]) == "run"]
    assert len(t_run) > 50 and np.all(np.diff(t_run) > 0)
    assert vic_sim.table("runs").num_rows == 1  # ivac still runs beside them


def test_summary_report_and_view_show_the_tables(vic_sim: Artifact, tmp_path: Path) -> None:
    from cutpipe.report import write_report
    from cutpipe.viz import write_rrd

    v = summarize(vic_sim)["vic"]
    assert len(v["table1"]) == 10 and len(v["table3"]) == 6 and len(v["fig12"]) == 3
    assert [r["controller"] for r in v["runs"]] == ["ffbvi+dsmod+va"]
    res = write_report(vic_sim, tmp_path / "rep")
    page = (tmp_path / "rep" / "index.html").read_text()
    for title in ("Table I:", "Table II:", "Table III:", "Fig. 12:", "Table 2:"):
        assert title in page
    assert {p.name for p in res.pictures} >= {"vic_fig12.png", "vic_passivity.png"}
    from rerun.chunk import RrdReader

    out = write_rrd([vic_sim], tmp_path / "v.rrd").path
    ents = RrdReader(out).stream().collect().schema().entity_paths()
    assert any(e.endswith("/vic/tables") for e in ents)
    assert any("/vic/push/fig12/" in e for e in ents)


def test_the_view_and_the_page_show_tables_i_and_ii_with_the_same_columns_and_figures(
    vic_sim: Artifact,
) -> None:
    import html

    from cutpipe.core.numfmt import fmt_value
    from cutpipe.report.vic_page import vic_html
    from cutpipe.sim.vic_columns import TABLE1, TABLE2
    from cutpipe.viz.rrd_vic import vic_markdown

    v = summarize(vic_sim)["vic"]
    md, page = vic_markdown(v), vic_html(v, fmt_value)
    for key, cols, lead in (("table1", TABLE1, 2), ("table2", TABLE2, 3)):
        head = next(ln for ln in md.splitlines() if ln.startswith("| controller") and
                    len(ln.split("|")) - 2 == lead + len(cols))  # fmt: skip
        assert [c.strip() for c in head.split("|")[1 + lead : -1]] == [
            f"{h} {u}".strip() for _k, h, u in cols
        ]
        for r in v[key]:
            cells = [fmt_value(r[k], u) for k, _h, u in cols]
            assert "| " + " | ".join(cells) + " |" in md
            assert "".join(f"<td>{html.escape(c)}</td>" for c in cells) in page


def test_a_skill_without_vic_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from cutpipe.cli.main import main

    aligned = write_aligned(tmp_path, aligned_arrays(7, 2, 120))
    cfg = config_from_dict({"vic": {"enabled": False}}, "t.toml")
    skill, _ = run_fit(Store(tmp_path / "s"), aligned.path, cfg)
    monkeypatch.delenv("CUTPIPE_DEBUG", raising=False)
    argv = ["cutpipe", "simulate", str(skill.path), "--out", str(tmp_path / "s"), "-q"]
    monkeypatch.setattr(sys, "argv", [*argv, "--controller", "ffbvi"])
    with pytest.raises(SystemExit) as e:
        main()
    err = capsys.readouterr().err.strip()
    assert e.value.code == 1 and len(err.splitlines()) == 1
    assert skill.path.name in err and "--controller ffbvi" in err and "[vic] enabled" in err
    # ``all`` is every controller the skill can run: the DMP ones, with a warning
    monkeypatch.setattr(
        sys, "argv", [*argv, "--controller", "all", "--plate-offset", "0", "--print-path"]
    )
    with pytest.raises(SystemExit) as e:
        main()
    assert e.value.code in (0, None)
    sim = open_artifact(Path(capsys.readouterr().out.strip().splitlines()[-1]), "simulation")
    assert set(sim.table("runs").column("controller").to_pylist()) == {
        "ivac", "position", "press-push-slice"
    }  # fmt: skip
    assert any("vic.npz" in w for w in sim.report["warnings"])


def test_a_version_2_simulation_still_reads_and_reports(vic_sim: Artifact, tmp_path: Path) -> None:
    import json
    import shutil

    from cutpipe.core.artifacts import _content_hash
    from cutpipe.report import write_report

    copy = tmp_path / vic_sim.path.name
    shutil.copytree(vic_sim.path, copy)
    m = json.loads((copy / "manifest.json").read_text())
    m["schema_version"] = 2
    for name in ("vic_runs", "vic_traces"):
        del m["tables"][name], m["files"][f"{name}.parquet"]
        (copy / f"{name}.parquet").unlink()
    m["report"].pop("vic")
    m["content_hash"] = _content_hash(m["files"], m)
    (copy / "manifest.json").write_text(json.dumps(m))
    old = open_artifact(copy, "simulation")
    assert summarize(old)["vic"] is None
    write_report(old, tmp_path / "rep")
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "Table I:" not in page and "Table 2:" in page
