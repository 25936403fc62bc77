"""The DMP of docs/method.md §5: phase, reproduction, new τ and goals, movement_primitives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from movement_primitives.dmp import DMP

from cutpipe.core.artifacts import Artifact
from cutpipe.core.frames import quat_angle
from cutpipe.learn.dmp import ALPHA_S, PhaseDMP, phase
from cutpipe.learn.skill import load_skill


@settings(max_examples=50, deadline=None)
@given(tau=st.floats(0.1, 100.0), u=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20))
def test_phase_runs_from_099_to_001_monotone_and_solves_its_ode(tau: float, u: list[float]) -> None:
    t = np.sort(np.array(u)) * tau
    s = phase(t, tau)
    assert phase(np.array([0.0]), tau)[0] == pytest.approx(0.99, abs=1e-12)
    assert phase(np.array([tau]), tau)[0] == pytest.approx(0.01, abs=1e-12)
    assert np.all(np.diff(s) <= 0) and np.all((s >= 0.01 - 1e-12) & (s <= 0.99 + 1e-12))
    h = 1e-6 * tau
    ds = (phase(t + h, tau) - phase(t - h, tau)) / (2 * h)
    np.testing.assert_allclose(tau * ds, ALPHA_S * s * (1 - s), rtol=1e-5, atol=1e-9)


def _reference(skill: Artifact) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = skill.arrays("skill")
    return a["ref_t"], a["ref_x"], a["ref_quat_wxyz"]


def test_rollout_reproduces_the_reference_within_targets(skill4: Artifact) -> None:
    t, x, q = _reference(skill4)
    r = load_skill(skill4).rollout()
    np.testing.assert_allclose(r.t, t, atol=1e-9)
    rmse = np.sqrt(np.mean(np.sum((r.x_world - x) ** 2, axis=1)))
    rmse_deg = np.rad2deg(np.sqrt(np.mean(quat_angle(r.quat_wxyz, q) ** 2)))
    assert rmse < 0.15e-3 and rmse_deg < 0.05
    assert np.linalg.norm(r.x_world[-1] - x[-1]) < 0.01e-3


def test_new_tau_rescales_time_only(skill4: Artifact) -> None:
    sk = load_skill(skill4)
    a, b = sk.rollout(), sk.rollout(tau=2.0 * sk.dmp.tau_)
    np.testing.assert_allclose(b.t, 2 * a.t)
    np.testing.assert_allclose(b.x_world, a.x_world, atol=1e-12)
    np.testing.assert_allclose(b.wrench, a.wrench, atol=1e-12)


def test_new_goal_is_reached_up_to_the_phase_weight_at_tau(skill4: Artifact) -> None:
    sk = load_skill(skill4)
    shift = np.array([0.02, -0.01, 0.015])
    r = sk.rollout(x_goal=sk.dmp.x_goal_ + shift)
    # The goal term weighs 1 − s, which only dominates late, and at t = τ the forcing term
    # still weighs s = 0.01: the end lies a few % of the shift short of the new goal.
    err = r.x_world[-1] - (sk.dmp.x_goal_ + shift)
    assert np.linalg.norm(err) < 0.05 * np.linalg.norm(shift)
    assert np.dot(err, shift) < 0


def test_dmp_matches_movement_primitives_on_the_same_trajectory(skill4: Artifact) -> None:
    t, x, q = _reference(skill4)
    ours = PhaseDMP(n_basis=50).fit(t, x, q)
    _, xo, _, _ = ours.rollout()
    mp = DMP(3, execution_time=float(t[-1]), dt=float(t[1] - t[0]), n_weights_per_dim=50)
    mp.imitate(t, x)
    mp.configure(start_y=x[0], goal_y=x[-1])
    _, xm = mp.open_loop()
    e_ours = np.sqrt(np.mean(np.sum((xo - x) ** 2, axis=1)))
    e_mp = np.sqrt(np.mean(np.sum((xm[: len(x)] - x) ** 2, axis=1)))
    # Same order of accuracy at 50 weights (both a few mm on this 20 cm, two-segment cut) ...
    assert e_ours < 3 * e_mp and e_mp < 3 * e_ours
    # ... and the skill's 200 weights meet the 0.15 mm target.
    _, x200, _, _ = PhaseDMP(n_basis=200).fit(t, x, q).rollout()
    assert np.sqrt(np.mean(np.sum((x200 - x) ** 2, axis=1))) < 0.15e-3


def test_rollout_meets_targets_on_a_reference_that_starts_in_motion(skill4: Artifact) -> None:
    # Aligned sets are trimmed where the tool starts moving (the sample's reference starts at
    # 41 mm/s): the DMP starts at rest, so its first step asks for an impulse the basis must
    # absorb. β = 3 keeps that within the targets; β = 4 did not on the sample set.
    t, x, q = _reference(skill4)
    speed = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.diff(t)
    i0 = int(np.argmax(speed > 0.04))
    t, x, q = t[i0:] - t[i0], x[i0:], q[i0:]
    dmp = PhaseDMP(n_basis=200, width_factor=3.0).fit(t, x, q)
    _, xr, qr, _ = dmp.rollout()
    assert np.sqrt(np.mean(np.sum((xr - x) ** 2, axis=1))) < 0.15e-3
    assert np.rad2deg(np.sqrt(np.mean(quat_angle(qr, q) ** 2))) < 0.05
    assert np.linalg.norm(xr[-1] - x[-1]) < 0.01e-3
