"""The fit stage end to end: foreign inputs, bad inputs, reruns, the skill file and its runtime."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from cutpipe import skill_runtime
from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import Config, config_from_dict
from cutpipe.core.errors import ArtifactError, ConfigError, SchemaVersionError
from cutpipe.learn.errors import FitError
from cutpipe.learn.params import fit_params
from cutpipe.learn.run import run_fit
from cutpipe.learn.skill import load_skill
from cutpipe.learn.summary import SUMMARY_KEYS, summarize
from tests.learn.synthetic import write_aligned


def test_skill_meets_the_quality_targets_and_reports_table_1(skill4: Artifact) -> None:
    s = summarize(skill4)
    assert set(SUMMARY_KEYS) <= set(s)
    assert s["pca_recon_m"] <= 1e-3 and s["rollout_rmse_m"] < 0.15e-3
    assert s["goal_error_m"] < 0.01e-3 and np.rad2deg(s["rollout_rmse_rad"]) < 0.05
    one = s["quality_1d"]
    assert one["latent_dim"] == 1 and 0.2 < one["explained_ratio"] < 0.5
    assert one["pe_avg_m"] > s["pe_avg_m"]  # the paper's 1-D latent loses the cut's shape
    assert s["gmr_vs_mean_m"] <= 1e-3  # the default: K chosen for it, see below
    assert s["components_rule"] == "auto" and s["gmm_method"] == "slices_em"
    assert skill4.report["provenance"]["calibration"] == "c" * 64
    assert "calibration" in skill4.manifest["inputs"]


def test_a_set_written_by_another_program_fits_the_same(
    tmp_path: Path, arrays4: dict, skill4: Artifact, store: Store
) -> None:
    foreign = write_aligned(tmp_path / "other", arrays4, foreign=True)
    art, _ = run_fit(store, foreign.path, Config())
    a, b = art.arrays("skill"), skill4.arrays("skill")
    assert abs(summarize(art)["pe_avg_m"] - summarize(skill4)["pe_avg_m"]) < 1e-6
    np.testing.assert_allclose(a["ref_x"], b["ref_x"], atol=1e-6)  # float32 columns


def test_rerun_is_byte_identical(tmp_path: Path, aligned4: Artifact, skill4: Artifact) -> None:
    art, skipped = run_fit(Store(tmp_path / "again"), aligned4.path, Config())
    assert not skipped
    assert (art.path / "skill.npz").read_bytes() == (skill4.path / "skill.npz").read_bytes()
    assert run_fit(Store(tmp_path / "again"), aligned4.path, Config())[1]


def test_runtime_rollout_equals_cutpipes(skill4: Artifact) -> None:
    arrays = skill_runtime.load(skill4.path)
    for kw in ({}, {"tau": 5.0, "x_goal": arrays["x_goal"] + 0.01}):
        t, x, q, s, w = skill_runtime.rollout(arrays, **kw)
        r = load_skill(skill4).rollout(tau=kw.get("tau"), x_goal=kw.get("x_goal"))
        np.testing.assert_allclose(x, r.x_world, atol=1e-10)
        np.testing.assert_allclose(q, r.quat_wxyz, atol=1e-10)
        np.testing.assert_allclose(w, r.wrench, atol=1e-10)
    assert len(Path(skill_runtime.__file__).read_text().splitlines()) < 200


def test_runtime_refuses_another_schema_version(tmp_path: Path, skill4: Artifact) -> None:
    folder = tmp_path / "v3"
    folder.mkdir()
    m = dict(skill4.manifest, schema_version=3)
    (folder / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ValueError, match="not a skill v2"):
        skill_runtime.load(folder)


def _broken(arrays4: dict, **changes: object) -> dict:
    out = {k: np.array(v, copy=True) for k, v in arrays4.items()}
    out.update(changes)  # type: ignore[arg-type]
    return out


def test_nan_is_refused_naming_the_column(tmp_path: Path, arrays4: dict, store: Store) -> None:
    fz = arrays4["fz"].copy()
    fz[300] = np.nan
    # An aligned set holding a NaN is never written (nor opened): docs/data-safety.md.
    with pytest.raises(ArtifactError, match=r"column 'fz' of table 'aligned' holds nan at row 300"):
        write_aligned(tmp_path / "nan", _broken(arrays4, fz=fz))
    assert not store.root.exists() or not any(
        p for p in store.root.iterdir() if not p.name.startswith(".")
    )  # nothing partial; the store's own .locks may exist


def test_too_few_samples_say_how_many_are_needed(tmp_path: Path, arrays4: dict) -> None:
    keep = (arrays4["demo"] == "demo_00") & (arrays4["k"] < 12)
    art = write_aligned(tmp_path / "few", {k: v[keep] for k, v in arrays4.items()})
    with pytest.raises(
        FitError, match=r"12 samples \(1 demos x 12\) are too few .* need at least 30"
    ):
        run_fit(Store(tmp_path / "s"), art.path, Config(), latent_dim=1, components="paper")


def test_unknown_schema_version_is_refused(tmp_path: Path, aligned4: Artifact) -> None:
    import shutil

    folder = tmp_path / "newer"
    shutil.copytree(aligned4.path, folder)
    m = json.loads((folder / "manifest.json").read_text())
    (folder / "manifest.json").write_text(json.dumps({**m, "schema_version": 9}))
    with pytest.raises(SchemaVersionError, match="version 9 is newer"):
        run_fit(Store(tmp_path / "s"), folder, Config())


def test_single_demo_fits_with_a_warning(tmp_path: Path, arrays4: dict) -> None:
    keep = arrays4["demo"] == "demo_02"
    art = write_aligned(tmp_path / "one", {k: v[keep] for k, v in arrays4.items()})
    skill, _ = run_fit(Store(tmp_path / "s"), art.path, Config())
    assert any("single demo" in w for w in summarize(skill)["warnings"])


def test_fit_config_is_validated_key_by_key() -> None:
    cfg = config_from_dict({"fit": {"components": "bic", "admittance": {"K": 300.0}}})
    p = fit_params(cfg, latent_dim="3")
    assert p.components == "bic" and p.latent_dim == 3 and p.admittance_K == (300.0,) * 6
    with pytest.raises(ConfigError, match=r"\[fit\] n_basi: unknown key"):
        fit_params(config_from_dict({"fit": {"n_basi": 3}}))
    with pytest.raises(ConfigError, match=r"\[fit\] admittance.M: expected a number or 6"):
        fit_params(config_from_dict({"fit": {"admittance": {"M": [1, 2]}}}))
    with pytest.raises(ConfigError, match="--latent-dim"):
        fit_params(Config(), latent_dim="two")


def test_cli_fit_then_rollout_writes_the_columns(
    tmp_path: Path, aligned4: Artifact, skill4: Artifact
) -> None:
    import shutil

    import typer

    from cutpipe.cli.fit_cmd import fit
    from cutpipe.cli.rollout_cmd import COLUMNS, rollout

    app = typer.Typer()
    app.command("fit")(fit)
    app.command("rollout")(rollout)
    shutil.copytree(skill4.path, tmp_path / skill4.path.name)  # the session's fit, found by key
    r = CliRunner().invoke(app, ["fit", str(aligned4.path), "--out", str(tmp_path), "-q", "--json"])
    assert r.exit_code == 0, r.output
    path = json.loads(r.output)["path"]
    assert path == str(tmp_path / skill4.path.name)
    out = tmp_path / "r.parquet"
    r = CliRunner().invoke(app, ["rollout", path, "--tau", "4", "--out", str(out)])
    assert r.exit_code == 0, r.output
    table = pq.read_table(out)
    assert tuple(table.column_names) == COLUMNS
    assert table.column("t").to_numpy()[-1] == pytest.approx(4.0)


def test_default_components_bring_the_reference_within_a_millimetre_of_the_mean(
    aligned4: Artifact, skill4: Artifact, store: Store
) -> None:
    # The paper's K = 10 k-means + EM misses the 1 mm target on the generator's demos: EM
    # places its components where the joint density needs them (the contact phase), not
    # where the mean curves (the fast free-space approach and retreat). The default starts
    # EM from equal time slices and searches K ("auto") for the target.
    s = summarize(skill4)
    assert s["gmr_vs_mean_m"] <= 1e-3 and 10 < s["n_components"] <= 20
    # K walks up on the time slices alone (no EM) to the first K they bring within 1 mm,
    # then EM runs from there to the first K within 1 mm.
    trace = skill4.report["bic_trace"]
    slices = [r for r in trace if r["em"] == 0.0]
    em = [r for r in trace if r["em"] == 1.0]
    assert [r["k"] for r in slices] == list(range(2, slices[-1]["k"] + 1))
    assert [r["k"] for r in em] == list(range(slices[-1]["k"], s["n_components"] + 1))
    assert all(r["gmr_vs_mean_m"] > 1e-3 for r in slices[:-1] + em[:-1])
    assert slices[-1]["gmr_vs_mean_m"] <= 1e-3 and em[-1]["gmr_vs_mean_m"] <= 1e-3
    assert s["rollout_rmse_m"] < 0.15e-3 and s["goal_error_m"] < 0.01e-3
    no_vic = config_from_dict({"vic": {"enabled": False}})  # the DMP's GMM alone is tested
    art, _ = run_fit(store, aligned4.path, no_vic, components="paper")
    paper = summarize(art)
    assert paper["n_components"] == 10 and paper["gmm_method"] == "kmeans_em"
    assert paper["components_rule"] == "paper" and 1e-3 < paper["gmr_vs_mean_m"] < 5e-3
    assert art.manifest["params"]["fit"]["components"] == "paper"


def test_fit_config_names_the_gmm_method() -> None:
    assert fit_params(config_from_dict({"fit": {"gmm": "slices_em"}})).gmm_method == "slices_em"
    assert fit_params(Config(), components="paper").gmm_method == "kmeans_em"
    with pytest.raises(ConfigError, match=r"\[fit\] gmm: expected one of 'slices'"):
        fit_params(config_from_dict({"fit": {"gmm": "em"}}))
    with pytest.raises(ConfigError, match="--components: expected 'auto' or 'bic' or 'paper'"):
        fit_params(Config(), components="papers")


def test_fit_admittance_stiffness_words_are_parsed_and_refused_in_one_line() -> None:
    adm = {"K": [300, 300, "height", 20, 20, 20], "height_uncertainty_m": 0.02}
    p = fit_params(config_from_dict({"fit": {"admittance": adm}}))
    assert p.admittance_K == (300.0, 300.0, "height", 20.0, 20.0, 20.0)
    assert p.admittance_height_uncertainty_m == 0.02
    p = fit_params(config_from_dict({"fit": {"admittance": {"K": "demos"}}}))
    assert p.admittance_K == ("demos",) * 6
    for bad, needle in (
        ("hieght", "expected a positive number, 'demos' or 'height', or 6 of them"),
        ([500, 500, 500, "height", 20, 20], "'demos' or 'height' go on x, y, z"),
        (-3.0, "expected a positive number"),
    ):
        with pytest.raises(ConfigError, match=r"\[fit\] admittance.K: " + needle):
            fit_params(config_from_dict({"fit": {"admittance": {"K": bad}}}))
    with pytest.raises(ConfigError, match=r"admittance.height_uncertainty_m: expected a pos"):
        fit_params(config_from_dict({"fit": {"admittance": {"height_uncertainty_m": 0}}}))
    with pytest.raises(ConfigError, match=r"admittance_height_uncertainty_m: expected 0.0001"):
        fit_params(config_from_dict({"fit": {"admittance": {"height_uncertainty_m": 5.0}}}))


def test_fit_with_the_height_rule_writes_the_demos_stiffness(
    tmp_path: Path, aligned4: Artifact
) -> None:
    from cutpipe.learn.demo_stiffness import demo_stiffness, height_stiffness
    from cutpipe.learn.demos import demo_set_from_table

    d = demo_set_from_table(aligned4.table("aligned"), "aligned4")
    h = height_stiffness(d.x_world, d.quat_wxyz, d.wrench_flange, 0.03)
    no_vic = {"vic": {"enabled": False}}  # the admittance alone is tested
    cfg = config_from_dict({"fit": {"admittance": {"K": "height"}}, **no_vic})
    skill, _ = run_fit(Store(tmp_path / "s"), aligned4.path, cfg)
    K = skill.arrays("skill")["admittance_K"]
    want = np.array([500.0, 500.0, 500.0, 20.0, 20.0, 20.0])
    want[h.axis] = h.K
    assert np.allclose(K, want) and 10.0 < h.K < 500.0
    rep = skill.report["admittance"]
    assert rep["spec"] == "height" and rep["normal_axis"] == h.axis
    assert np.isclose(rep["sigma_f_n"], h.sigma_f_n) and rep["height_uncertainty_m"] == 0.03
    cfg = config_from_dict({"fit": {"admittance": {"K": "demos"}}, **no_vic})
    skill, _ = run_fit(Store(tmp_path / "d"), aligned4.path, cfg)
    k_s = demo_stiffness(d.x_world, d.quat_wxyz, d.wrench_flange)
    assert np.allclose(skill.arrays("skill")["admittance_K"], [*k_s, 20.0, 20.0, 20.0])


def test_the_height_rule_on_a_single_demo_keeps_the_default_with_a_warning(
    tmp_path: Path, arrays4: dict
) -> None:
    keep = arrays4["demo"] == "demo_02"
    art = write_aligned(tmp_path / "one", {k: v[keep] for k, v in arrays4.items()})
    cfg = config_from_dict({"fit": {"admittance": {"K": "height"}}, "vic": {"enabled": False}})
    skill, _ = run_fit(Store(tmp_path / "s"), art.path, cfg)
    assert np.allclose(skill.arrays("skill")["admittance_K"], [500.0] * 3 + [20.0] * 3)
    assert any("kept the default numbers" in w for w in summarize(skill)["warnings"])
