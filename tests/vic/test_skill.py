"""The skill file carries both skills; skill_runtime evaluates the VIC models as cutpipe does."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from cutpipe import skill_runtime
from cutpipe.core.artifacts import ArtifactData, Store
from cutpipe.core.config import Config, load_config
from cutpipe.core.errors import ConfigError
from cutpipe.core.frames import matrix_from_quat
from cutpipe.learn.run import run_fit
from cutpipe.synth.damping import arm_damping
from cutpipe.vic.errors import VicError
from cutpipe.vic.gmr_nd import gmr_condition
from cutpipe.vic.gpr import gpr_mean
from cutpipe.vic.seds import seds_velocity
from tests.learn.synthetic import aligned_arrays


def _aligned_with_damping(root: Path, zero_force: bool = False):
    a = aligned_arrays(0, 3, 200)
    if zero_force:
        for c in ("fx", "fy", "fz", "tx", "ty", "tz"):
            a[c] = np.zeros_like(a[c])
    table = pa.table(a)
    q = np.column_stack([a[c] for c in ("qw", "qx", "qy", "qz")])
    f = np.einsum("nij,nj->ni", matrix_from_quat(q), np.column_stack([a["fx"], a["fy"], a["fz"]]))
    d = arm_damping(f)
    damping = pa.table(
        {"demo": a["demo"], "k": a["k"], "dx": d[:, 0], "dy": d[:, 1], "dz": d[:, 2]}
    )
    return Store(root).write(
        ArtifactData("aligned_set", {"aligned": table, "arm_damping": damping}),
        key=("0" if zero_force else "1") * 64,
        params={},
        inputs={},
    )


@pytest.fixture(scope="module")
def skill(tmp_path_factory):
    root = tmp_path_factory.mktemp("vic_skill")
    aligned = _aligned_with_damping(root)
    art, _ = run_fit(Store(root), aligned.path, Config())
    return art


def test_the_skill_file_has_both_skills_and_the_vic_defaults(skill) -> None:
    assert skill.manifest["schema_version"] == 2
    dmp = skill_runtime.load(skill.path)
    t, x, *_ = skill_runtime.rollout(dmp)
    assert len(t) > 10
    vic = skill_runtime.load_vic(skill.path)
    assert vic is not None
    assert float(vic["v_max_m_s"]) == 0.2 and float(vic["damping_max_n_s_m"]) == 160.0
    rep = skill.report["vic"]
    assert rep["damping_source"].startswith("topic")
    assert set(rep["ds_accuracy"]) == {"ds1", "ds2", "ds3"}
    assert not any(n.endswith(".pkl") for n in skill.manifest["files"])


def test_skill_runtime_evaluates_ds_gmrs_and_gpr_equal_to_cutpipe(skill) -> None:
    vic = skill_runtime.load_vic(skill.path)
    rng = np.random.default_rng(0)
    x = vic["ds1_attractor"] + rng.normal(0, 0.03, size=(25, 3))
    for ds in ("ds1", "ds2", "ds3"):
        ours = seds_velocity(
            vic[f"{ds}_priors"], vic[f"{ds}_means"], vic[f"{ds}_covariances"],
            x - vic[f"{ds}_attractor"],
        )  # fmt: skip
        np.testing.assert_allclose(
            skill_runtime.ds_velocity(vic, ds, x), ours, rtol=1e-9, atol=1e-12
        )
    f = rng.normal(0, 3, size=(25, 3))
    for g, u, fn in (
        ("force_gmr", x, skill_runtime.desired_force),
        ("speed_gmr", f, lambda v, q: skill_runtime.approach_speed(v, q)[:, None]),
    ):
        ours = gmr_condition(vic[f"{g}_priors"], vic[f"{g}_means"], vic[f"{g}_covariances"], u)
        np.testing.assert_allclose(fn(vic, u), ours, rtol=1e-9, atol=1e-12)
    mean, _var = gpr_mean(
        vic["gpr_x_train"], vic["gpr_y_train"], float(vic["gpr_constant"]),
        vic["gpr_length_scale"], float(vic["gpr_noise"]), vic["gpr_y_mean"], vic["gpr_y_std"], f,
    )  # fmt: skip
    np.testing.assert_allclose(skill_runtime.arm_damping_of(vic, f), mean, rtol=1e-9, atol=1e-9)
    # and the GPR learned the generator's law from the topic (at forces the demos had)
    seen = vic["gpr_x_train"][::5]
    err = np.abs(skill_runtime.arm_damping_of(vic, seen) - arm_damping(seen))
    assert err.max() < 2.0


def test_skill_runtime_reads_the_desired_force_in_the_cuts_plane_as_the_controller(skill) -> None:
    """desired_force(in_plane=True) is what VicController reads (the mixture projected onto
    the cut's vertical plane), and it does not change across the cut, where the W reading
    does."""
    from cutpipe.sim.vic_controller import VicController

    vic = skill_runtime.load_vic(skill.path)
    c = VicController(skill.arrays("vic"), "ffbvi+dsmod+va")
    start, end = vic["ds2_attractor"], vic["ds1_attractor"]
    x = start + np.linspace(0.0, 1.0, 15)[:, None] * (end - start)
    ours = np.array([c._force(c._plane @ p)[0] for p in x])
    plane = skill_runtime.desired_force(vic, x, in_plane=True)
    np.testing.assert_allclose(plane, ours, rtol=1e-9, atol=1e-12)
    lateral = c._normal / np.linalg.norm(c._normal)
    for d in (-0.01, 0.01):
        np.testing.assert_allclose(
            skill_runtime.desired_force(vic, x + d * lateral, in_plane=True), plane, atol=1e-12
        )
    in_w = [skill_runtime.desired_force(vic, x + d * lateral) for d in (-0.01, 0.0, 0.01)]
    assert max(float(np.abs(a - in_w[1]).max()) for a in in_w) > 0.1  # W reads the place


def test_a_version_1_skill_still_loads_without_a_vic_part(skill, tmp_path) -> None:
    old = tmp_path / "old"
    shutil.copytree(skill.path, old)
    (old / "vic.npz").unlink()
    m = json.loads((old / "manifest.json").read_text())
    m["schema_version"] = 1
    m["files"] = {"skill.npz": m["files"]["skill.npz"]}  # as a v1 skill's manifest has them
    del m["content_hash_covers"]  # and its content hash over the files alone
    whole = json.dumps(m["files"], sort_keys=True, separators=(",", ":")).encode()
    m["content_hash"] = hashlib.sha256(whole).hexdigest()
    (old / "manifest.json").write_text(json.dumps(m))
    assert skill_runtime.load(old)["x0"].shape == (3,)
    assert skill_runtime.load_vic(old) is None


def test_demos_without_contact_give_the_dmp_skill_and_a_warning_or_a_refusal(tmp_path) -> None:
    aligned = _aligned_with_damping(tmp_path, zero_force=True)
    art, _ = run_fit(Store(tmp_path / "a"), aligned.path, Config())
    assert "vic" not in art.report
    assert any("no variable-impedance skill: demo demo_00: no contact" in w
               for w in art.report["warnings"])  # fmt: skip
    cfg = tmp_path / "c.toml"
    cfg.write_text("[vic]\nrequired = true\n")
    with pytest.raises(VicError, match=r"^demo demo_00: no contact .* no cut phase"):
        run_fit(Store(tmp_path / "b"), aligned.path, load_config(cfg))


def test_an_unknown_vic_key_is_refused(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[vic]\nv_max = 0.3\n")
    with pytest.raises(ConfigError, match=r"\[vic\] v_max: unknown key"):
        run_fit(Store(tmp_path), tmp_path, load_config(cfg))
