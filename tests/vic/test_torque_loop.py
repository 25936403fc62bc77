"""The fast torque loop against closed forms and the reference loop it replaced.

* the controller's cached models are the same bits as the library functions;
* the linearised step's stability against the Jury condition of one mass;
* the fast loop at the reference's settings (one rate, 500 Hz, explicit
  contact) against the reference loop (:mod:`cutpipe.sim.torque_loop_ref`):
  the same trial to rounding; at its defaults (200 Hz, the controller at
  every step, θ = 0.25) within the tolerances docs/torque-loop.md states (a
  20 Hz controller or θ = 1 at 100 Hz fails them, and so, on the seed-7 skill,
  does a 100 Hz controller: mean cut force +4.1 %);
* the default trials' figures on the seed-7 skill within the one-key tolerance (2 %), which
  holds on every BLAS kernel (bench/bench_kernels.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.artifacts import Store
from cutpipe.core.config import Config
from cutpipe.learn.run import run_fit
from cutpipe.sim.params import SimParams
from cutpipe.sim.torque_loop import MODES, LoopParams, Push, run_torque_loop
from cutpipe.sim.torque_loop_ref import run_torque_loop_reference
from cutpipe.sim.torque_stability import spectral_radius, step_matrix
from cutpipe.sim.vic_controller import STALL_M_S, VicController
from cutpipe.sim.vic_models import GmrField, SedsField
from cutpipe.sim.vic_setup import _contact, vic_sim
from cutpipe.vic.gmr_nd import gmr_condition
from cutpipe.vic.seds import seds_velocity
from tests.learn.synthetic import aligned_arrays, write_aligned


def _gmm(rng: np.random.Generator, k: int, dim: int) -> tuple[np.ndarray, ...]:
    priors = rng.dirichlet(np.ones(k))
    means = rng.normal(size=(k, dim)) * 0.05
    a = rng.normal(size=(k, dim, dim))
    covs = a @ np.transpose(a, (0, 2, 1)) * 1e-3 + 1e-4 * np.eye(dim)
    return priors, means, covs


@pytest.mark.parametrize("seed", range(4))
def test_the_cached_models_give_the_same_bits_as_the_library(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pri, mu, cov = _gmm(rng, 1 + seed, 6)
    xi = rng.normal(size=(5, 3)) * 0.05
    assert np.array_equal(SedsField(pri, mu, cov)(xi), seds_velocity(pri, mu, cov, xi))
    u = rng.normal(size=(5, 3)) * 0.05
    assert np.array_equal(GmrField(pri, mu, cov, 3)(u), gmr_condition(pri, mu, cov, u))


@pytest.mark.parametrize("seed", range(4))
def test_the_models_at_one_point_are_the_models_to_rounding(seed: int) -> None:
    """The loop's one-point paths (``at``, the GPR's expanded kernel) against the library
    functions, to 1e-12 relative (the GPR 1e-9: its exponent rounds to ~1e-16 of
    ‖x/ℓ‖², forces of tens of N over ℓ ~ 0.4 N)."""
    from cutpipe.sim.vic_models import GprField
    from cutpipe.vic.gpr import GPRModel, gpr_mean

    rng = np.random.default_rng(seed)
    pri, mu, cov = _gmm(rng, 1 + seed, 6)
    seds, gmr = SedsField(pri, mu, cov), GmrField(pri, mu, cov, 3)
    gmr_1 = GmrField(*_gmm(rng, 2, 4), 3)  # a speed GMR: 3 in, 1 out
    for xi in rng.normal(size=(5, 3)) * 0.05:
        for f in (seds, gmr, gmr_1):
            want = f(xi[None])[0]
            np.testing.assert_allclose(
                f.at(tuple(xi)), want, rtol=1e-12, atol=1e-12 * abs(want).max()
            )
    X = rng.uniform(-30.0, 30.0, (60, 3))
    y = np.column_stack([np.abs(X[:, 0]), X[:, 1] ** 2 / 30.0, np.sin(X[:, 2])])
    ls, ym, ys = np.array([0.4, 0.5, 0.6]) * (1 + seed), y.mean(0), y.std(0)
    g = GprField(GPRModel(X, y, 2.0, ls, 1e-3, ym, ys))
    F = np.vstack([X[:3] + 0.1, rng.uniform(-40.0, 40.0, (3, 3))])
    want = gpr_mean(X, y, 2.0, ls, 1e-3, ym, ys, F)[0]
    np.testing.assert_allclose(g(F), want, rtol=1e-9, atol=1e-12)


def _jury_stable(h: float, m: float, k: float, d: float) -> bool:
    return h * h * k / m + 2.0 * h * d / m < 4.0


@pytest.mark.parametrize(("m", "k", "d"), [(2.0, 1e4, 5.0), (0.5, 2e3, 40.0), (1.0, 0.0, 160.0)])
def test_the_step_matrix_of_one_mass_is_stable_exactly_where_jury_says(m, k, d) -> None:
    # one joint moving the flange along x: M = m, J_v = e_x, no rotation; all explicit
    M, J = np.array([[m]]), np.zeros((6, 1))
    J[0, 0] = 1.0
    D = np.diag([d, 0.0, 0.0])
    rows, kk = np.array([[1.0]]), np.array([k])
    # the critical step: h² k/m + 2 h d/m = 4
    h_c = (-2 * d + np.sqrt(4 * d * d + 16 * k * m)) / (2 * k) if k > 0 else 2 * m / d
    for h in (0.9 * h_c, 1.1 * h_c):
        S = step_matrix(M, J, h, D, 0.0, np.zeros((1, 1)), rows, kk, None, theta=0.0)
        assert (spectral_radius(S) <= 1.0 + 1e-9) == _jury_stable(h, m, k, d)
    # the spring implicit (θ = 1): stable beyond the explicit bound
    S = step_matrix(M, J, 1.1 * h_c, D * 0, 0.0, np.zeros((1, 1)), rows, kk, None, theta=1.0)
    assert k == 0 or spectral_radius(S) <= 1.0 + 1e-9


@pytest.fixture(scope="module")
def sim(vic_skill7):
    return vic_sim(vic_skill7, SimParams())


def _run(sim, fn, loop: LoopParams, ctrl: str = "ffbvi+dsmod+va", push: Push | None = None):
    p = sim.params
    cm = _contact(p, sim.box0, 0.0, 100.0)
    c = VicController(sim.vic, ctrl)
    run = fn(sim.robot, sim.q0, sim.R_d, cm, c, loop, push)
    return run, cm


def test_the_fast_loop_at_the_references_settings_is_the_reference(sim) -> None:
    loop = LoopParams(rate_hz=500.0, control_hz=500.0, contact_theta=0.0, t_max_s=3.0)
    push = Push("approach", 0.5, 0.2, np.array([0.0, 0.0, 10.0]))
    ref, cm_ref = _run(sim, run_torque_loop_reference, loop, push=push)
    fast, cm_fast = _run(sim, run_torque_loop, loop, push=push)
    assert fast.figures["steps"] == ref.figures["steps"]
    np.testing.assert_allclose(fast.x, ref.x, atol=1e-9)
    np.testing.assert_allclose(fast.force_world, ref.force_world, atol=1e-6)
    np.testing.assert_allclose(fast.tank_j, ref.tank_j, atol=1e-9)
    assert np.array_equal(fast.mode, ref.mode)
    np.testing.assert_allclose(cm_fast.z_cut, cm_ref.z_cut, atol=1e-9)
    for key in ("peak_approach_force_n", "cut_force_peak_n"):
        assert fast.figures[key] == pytest.approx(ref.figures[key], abs=1e-6)


def _path_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance of a point of path ``a`` (n, 3) to the polyline ``b`` (m, 3)."""
    p, q = b[:-1], b[1:]
    d = q - p
    t = np.clip(
        np.einsum("nmk,mk->nm", a[:, None] - p[None], d) / np.maximum((d * d).sum(1), 1e-18), 0, 1
    )
    near = p[None] + t[..., None] * d[None]
    return float(np.sqrt(((a[:, None] - near) ** 2).sum(-1)).min(axis=1).max())


def test_the_fast_loop_at_its_defaults_keeps_the_references_physics(sim) -> None:
    ref, cm_ref = _run(sim, run_torque_loop_reference, LoopParams(rate_hz=500.0, t_max_s=20.0))
    fast, cm_fast = _run(sim, run_torque_loop, LoopParams(t_max_s=20.0))
    fr, ff = ref.figures, fast.figures
    assert ff["stop_reason"] == fr["stop_reason"]
    assert set(fast.mode.tolist()) == set(ref.mode.tolist())
    assert abs(ff["sim_time_s"] - fr["sim_time_s"]) < 0.05 * fr["sim_time_s"]
    assert _path_error(fast.x, ref.x) < 1e-3 and _path_error(ref.x, fast.x) < 1e-3
    assert ff["cut_force_mean_n"] == pytest.approx(fr["cut_force_mean_n"], rel=0.03)
    assert ff["cut_force_peak_n"] == pytest.approx(fr["cut_force_peak_n"], rel=0.15)
    assert ff["tank_min_j"] == pytest.approx(fr["tank_min_j"], abs=0.05)
    assert ff["passive"] and fr["passive"]
    # the kerf: the same bins cut through
    tol = sim.params.through_tol_m
    assert np.mean(cm_fast.through_cut(tol) != cm_ref.through_cut(tol)) < 0.01


@pytest.mark.parametrize("height", [0.025, -0.025, 0.004])
def test_the_va_contact_shift_starts_ds1_and_f_d_at_the_contact(sim, height: float) -> None:
    """Eq. (11)'s e_target = x_contact − x_r* (x_r* DS2's target, the cut start), along n:
    at a contact ``height`` above the cut start, DS1 and F_d read the cut start."""
    c = VicController(sim.vic, "ffbvi+dsmod+va")
    start = np.asarray(sim.vic["ds2_attractor"], dtype=np.float64)
    x = start + np.array([0.0, 0.0, height])
    c.plan(x, np.zeros(3), np.array([0.0, 0.0, 3.0]), 0.01)  # the first contact, 3 N
    n = np.asarray(sim.vic["surface_normal"], dtype=np.float64)
    np.testing.assert_allclose(c.ds.e_target, -height * n, atol=1e-12)
    # the contact before DS2's target ends the approach: the cut starts at the contact
    assert c.ds.mode == "cut" and np.array_equal(c.ds.xi_m, x)
    target = c.ds.cut_end + c.ds.e_target
    np.testing.assert_allclose(
        c.ds.ds1(x[None], target), c.ds.ds1(start[None], c.ds.cut_end), atol=1e-12
    )
    np.testing.assert_allclose(
        c._desired_force(x - c.ds.e_target), c._desired_force(start), atol=1e-12
    )


def test_the_modulation_presses_only_in_contact(sim) -> None:
    """Eq. (13) keeps the contact: in the cut at the same point it is −(F_d·e2)/‖D_d e2‖ e2
    in contact and zero once the tissue no longer touches the knife (cut through)."""
    start = np.asarray(sim.vic["ds2_attractor"], dtype=np.float64)
    x = start + 0.3 * (np.asarray(sim.vic["ds1_attractor"]) - start)
    plans = {}
    moving = 0.02 * np.asarray(sim.vic["cut_dir"], dtype=np.float64)  # advancing: not held
    for name, f_r, v in (
        ("touching", np.array([0.0, -3.0, 10.0]), moving),
        ("free", np.zeros(3), moving),
        ("held", np.array([0.0, -3.0, 10.0]), np.zeros(3)),
    ):
        c = VicController(sim.vic, "ffbvi+dsmod+va")
        c.contacted, c.ds.mode, c.ds.xi_m = True, "cut", x.copy()
        for _ in range(40 if name == "held" else 1):  # held 0.4 s > HOLD_S
            plans[name] = c.plan(x, v, f_r, 0.01)
    p = plans["touching"]
    # along e2 (⊥ e1) eq. (13); along e1 only forward, the implied velocity of the demos'
    # resisting force F_d·e1 < 0 over the arm's damping
    normal = p.f_n - (p.f_n @ p.e1) * p.e1
    assert np.linalg.norm(normal) > 1e-3 and p.f_n @ p.e1 >= 0.0
    c = VicController(sim.vic, "ffbvi+dsmod+va")
    F_d = c._desired_force(x)
    d1 = max(np.linalg.norm(c._dampings(F_d[None])[0] * p.e1), c.lo)
    assert p.f_n @ p.e1 == pytest.approx(max(-(F_d @ p.e1), 0.0) / d1, rel=1e-9, abs=1e-12)
    np.testing.assert_array_equal(plans["free"].f_n, np.zeros(3))
    # held with λ1 at its cap: the along-cut command takes the rest of the 0.2 m/s limit
    h, v_max = plans["held"], float(sim.vic["v_max_m_s"])
    assert h.lambda1 == pytest.approx(c.hi)
    assert np.linalg.norm(h.f + h.f_n) == pytest.approx(v_max, rel=1e-9)
    assert (h.f + h.f_n) @ h.e1 > (p.f + p.f_n) @ p.e1


def test_f_d_on_the_cut_is_the_demos_force_wherever_across_the_block_it_runs(sim) -> None:
    """The seed-7 demos cut the block 20 mm apart across it (x 547.3, 548.4, 568.3 mm), each
    a line under 1 mm wide in the position -> force GMR; the skill's cut runs between them.
    F_d on the straight cut, and 5 or 10 mm to either side of it, is the same, and at least
    half the demos' least mean force in contact. (Before: the GMR read in W, 2.3 N at the
    cut's start and 0.55 N at 80 % of it, where the free air's component took the weight; on
    the generator's seed 11 with 3 demos 0 N all along, and the full method's cut ended
    short at G = 200.)"""
    from tests.vic.synthetic import truth_demos

    least = min(
        float(d.force_world[np.linalg.norm(d.force_world, axis=1) > 1.0, 2].mean())
        for d in truth_demos(7, 3)
    )
    c = VicController(sim.vic, "ffbvi+dsmod+va")
    start, end = (
        np.asarray(sim.vic[k], dtype=np.float64) for k in ("ds2_attractor", "ds1_attractor")
    )
    lateral = c._normal / np.linalg.norm(c._normal)
    for s in np.linspace(0.0, 1.0, 11):
        x = start + s * (end - start)
        F_d = c._desired_force(x)
        assert F_d[2] >= 0.5 * least, (s, F_d, least)
        for d in (-0.01, -0.005, 0.005, 0.01):
            # to 0.01 N: the floor of _force_point is the straight line, not along cut_dir
            np.testing.assert_allclose(c._desired_force(x + d * lateral), F_d, atol=0.01)


def test_the_mid_cut_push_comes_at_a_share_of_the_skills_own_cut(sim) -> None:
    """Fig. 12's mid-cut push: FIG12_MID_CUT of the skill's cut phase after the cut began,
    so a skill with a longer cut is pushed later in it; the loop's push lifts the knife out
    (a return) right after it."""
    from dataclasses import replace
    from types import SimpleNamespace

    from cutpipe.sim.vic_experiments import FIG12_MID_CUT, FIG12_PUSHES, Planned, trial_row
    from cutpipe.sim.vic_setup import CUT_S_DEFAULT, Trial, run_trial, skill_cut_s

    assert FIG12_PUSHES[-1] == ("cut", 0.0, FIG12_MID_CUT)
    # the skill's own cut: its demos' mean phase 2 on the common axis (8 s over 401 samples)
    phases = {"a": {"cut_start": 100, "cut_end": 200, "n": 401}}
    phases["b"] = {"cut_start": 120, "cut_end": 260, "n": 401}
    skill = SimpleNamespace(manifest={"report": {"vic": {"phases": phases}}}, path=Path("s"))
    ref = SimpleNamespace(t=np.linspace(0.0, 8.0, 801))
    assert skill_cut_s(skill, ref) == pytest.approx(120 * 0.02)  # type: ignore[arg-type]
    bare = SimpleNamespace(manifest={"report": {}}, path=Path("s"))
    assert skill_cut_s(bare, ref) == CUT_S_DEFAULT  # type: ignore[arg-type]
    assert sim.cut_s > 0.5
    up = np.array([0.0, 0.0, 25.0])
    starts = []
    for cut_s in (1.0, 2.0):
        s = replace(sim, cut_s=cut_s)
        push = Push("cut", 0.0, 0.3, up)
        trial = Trial("ffbvi+dsmod+va", 100.0, push=push, push_cut_fraction=0.3)
        r = run_trial(s, trial, LoopParams(trace_every=1, t_max_s=12.0))
        cut = np.flatnonzero(r.mode == 1)
        entered = float(r.t[cut[0]])
        start = trial_row(Planned("fig12", 100.0, 0.0, 1, trial), r)["push_start_s"]
        assert start == pytest.approx(entered + 0.3 * cut_s, abs=2.0 / LoopParams().rate_hz)
        ret = np.flatnonzero(r.mode == 2)
        assert ret.size and start < r.t[ret[0]] < start + 0.6
        starts.append(start - entered)
    assert starts[1] == pytest.approx(2 * starts[0], abs=0.02)


@pytest.fixture(scope="module")
def sim_other(tmp_path_factory):
    """A second skill unlike the sample: the generator's seed 6 (its first contact 4 mm above
    the cut start, its DS1 attractor 17 mm above the knife on the board)."""
    root = tmp_path_factory.mktemp("torque_loop_6")
    aligned = write_aligned(root, aligned_arrays(6, 3, 300))
    skill, _ = run_fit(Store(root), aligned.path, Config())
    return vic_sim(skill, SimParams())


@pytest.mark.parametrize("toughness", [100.0, 200.0])
def test_the_full_method_cuts_through_skills_unlike_the_sample(sim, sim_other, toughness) -> None:
    """Table I's claim on skills from other demos: the full method cuts through both
    hardnesses within the trial time, passively. (Before: on ``sim`` the knife stuck at the
    cut's start on G = 200, the drive λ1‖f_DS1‖ short of the tissue's resistance; on
    ``sim_other`` the modulation, read off the demos below their path, pressed the knife into
    the board: a protective stop at 113 N.)"""
    from cutpipe.sim.vic_setup import Trial, run_trial

    for s in (sim, sim_other):
        r = run_trial(s, Trial("ffbvi+dsmod+va", toughness), LoopParams())
        f = r.figures
        assert f["success"], (f["stop_reason"], f["cut_length_pct"], f["cut_depth_pct"])
        assert f["sim_time_s"] < LoopParams().t_max_s and f["passive"]


def test_the_command_keeps_the_papers_speed_limit_below_the_cut(sim) -> None:
    """The paper's 0.2 m/s is on ẋ_d = f + ẋ_n (eq. (12)): 20 mm below the cut's path, in
    contact, the modulation does not take the command past it, and F_d is the path's."""
    start = np.asarray(sim.vic["ds2_attractor"], dtype=np.float64)
    end = np.asarray(sim.vic["ds1_attractor"], dtype=np.float64)
    on = start + 0.5 * (end - start)
    below = on - np.array([0.0, 0.0, 0.02])
    c = VicController(sim.vic, "ffbvi+dsmod+va")
    c.contacted, c.ds.mode, c.ds.xi_m = True, "cut", below.copy()
    p = c.plan(below, np.zeros(3), np.array([0.0, -3.0, 30.0]), 0.01)
    assert np.linalg.norm(p.f + p.f_n) <= float(sim.vic["v_max_m_s"]) + 1e-12
    q = c._force_point(below)  # straight up from the knife onto the path
    assert np.array_equal(q[:2], below[:2])
    d = (end - start) / np.linalg.norm(end - start)
    assert np.linalg.norm(np.cross(q - start, d)) < 1e-12
    assert np.array_equal(c._force_point(on + [0.0, 0.0, 0.01]), on + [0.0, 0.0, 0.01])


def test_a_held_knife_uses_the_papers_force_budget(tmp_path, sim) -> None:
    """The generator's seed 7 with 5 s demos at G = 200: λ1 at its 160 cap and ‖ẋ_d‖ ≈ 40 mm/s
    gave ~7 N of drive, and the knife stuck 48 % into the cut; on ``sim`` (seed 7) at
    G = 220, surface +1 mm, λ1 below the cap, it stuck at 21 %. With the along-cut command
    raised towards the 0.2 m/s limit while held (≤ 160 × 0.2 ≈ 30 N), both cut through,
    passively."""
    from cutpipe.sim.vic_setup import Trial, run_trial
    from cutpipe.synth.demos import DemoParams

    aligned = write_aligned(tmp_path, aligned_arrays(7, 3, 300, DemoParams(duration_s=5.0)))
    skill, _ = run_fit(Store(tmp_path), aligned.path, Config())
    s = vic_sim(skill, SimParams())
    f = run_trial(s, Trial("ffbvi+dsmod+va", 200.0), LoopParams()).figures
    assert f["success"], (f["stop_reason"], f["cut_length_pct"], f["cut_depth_pct"])
    assert f["passive"] and f["tank_min_j"] >= 0.0
    f = run_trial(sim, Trial("ffbvi+dsmod+va", 220.0, 0.001), LoopParams()).figures
    assert f["success"], (f["stop_reason"], f["cut_length_pct"], f["cut_depth_pct"])
    assert f["passive"] and f["tank_min_j"] >= 0.0


#: The seed-7 skill's two trials at the default loop: steps, mean and peak cut force (N),
#: lowest tank (J), most energy injected (J), and the sums of the x, |F| and λ1 traces and of
#: the kerf's z_cut; measured on the versions constraints.txt pins. Across the OpenBLAS kernels
#: of this machine (Haswell, Zen, Sandybridge, Nehalem) and 1-4 threads they agree to 1e-9
#: relative (bench/bench_kernels.py); a change of the model moves them by far more than the
#: tolerance (a 100 Hz controller: the mean cut force by 4.1 %, the joint SEDS fit: 1270
#: steps against 1481).
_FIGURES = {
    "ffbvi+dsmod+va": (
        1481, 6.846177335024712, 21.264770195750096, 0.6484352872099906, 0.4127023702834431,
        104.94729408580122, 694.4021094286484, 17958.958874204465, 99.52623724633472,
    ),
    "fixed-impedance": (
        1578, 0.0692313492603876, 0.6034112920033122, 0.8132897767701776, 0.146070253821528,
        110.31798702888099, 39.16740338023481, 14252.98551989622, 102.86761393133187,
    ),
}  # fmt: skip


@pytest.mark.parametrize("ctrl", sorted(_FIGURES))
def test_the_loop_gives_its_figures_within_the_one_key_tolerances(sim, ctrl: str) -> None:
    """The loop on the seed-7 skill gives its figures within 2 % (the one-key tolerance of
    steps and cut figures on any BLAS kernel), with no stop; the full method presses on the
    cut (mean force > 1 N) where fixed impedance does not (< 0.5 N)."""
    run, cm = _run(sim, run_torque_loop, LoopParams(), ctrl)
    f = run.figures
    got = (
        f["steps"], f["cut_force_mean_n"], f["cut_force_peak_n"], f["tank_min_j"],
        f["energy_injected_max_j"], float(run.x.sum()), float(np.abs(run.force_world).sum()),
        float(run.lambda1.sum()), float(cm.z_cut.sum()),
    )  # fmt: skip
    assert not f["stop_reason"], f["stop_reason"]
    np.testing.assert_allclose(got, _FIGURES[ctrl], rtol=0.02)
    assert (f["cut_force_mean_n"] > 1.0) == (ctrl == "ffbvi+dsmod+va")


def test_the_penetration_peak_covers_the_knife_sinking_into_the_tissue(sim) -> None:
    """Tables I and III report the paper's "maximum force during penetration": the largest
    vertical force of phase 1 (approach and penetration). With VA the approach ends at the
    first contact (1 N) and the knife sinks into the tissue as the cut starts. The peak is
    the trace's largest vertical force up to where the knife, out of the approach and in
    contact, first stops sinking (the trace's descent speed, 5 mm/s); the approach's alone
    (the measure before issue 13l: under 1 N with VA) is far below it."""
    run, _cm = _run(sim, run_torque_loop, LoopParams(trace_every=1))
    fz, mode = run.force_world[:, 2], run.mode
    approach = mode == MODES.index("approach")
    sink = -np.gradient(run.x[:, 2], run.t)  # n is straight down
    touched = np.maximum.accumulate(np.linalg.norm(run.force_world, axis=1) > 1.0)
    after = ~approach & touched
    k_sink = int(np.argmax(after & (sink >= STALL_M_S)))
    k_end = k_sink + int(np.argmax(sink[k_sink:] < STALL_M_S))
    assert k_sink > 0 and k_end > k_sink
    want = float(fz[: k_end + 1].max())
    got = run.figures["peak_approach_force_n"]
    assert got == pytest.approx(want, rel=0.02), (got, want, run.t[k_sink], run.t[k_end])
    assert got > fz[approach].max() + 2.0
