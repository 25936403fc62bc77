"""SEDS: closed-form linear DS, analytic gradient, stability of every fit, convergence."""

from __future__ import annotations

import itertools
import tempfile
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import approx_fprime, check_grad

from cutpipe.vic.demos import phased_demos
from cutpipe.vic.errors import VicError
from cutpipe.vic.motion import ds_accuracy, fit_motion_model, moving_part, stability_margin
from cutpipe.vic.phases import PhaseParams
from cutpipe.vic.seds import SEDS, SedsVelocity, convex_gains, fit_auto, seds_velocity
from tests.learn.synthetic import aligned_arrays, write_aligned

A_TRUE = np.array([[-1.0, 0.5, 0.0], [-0.5, -2.0, 0.0], [0.0, 0.0, -1.5]])


def _linear_demos(n_demos: int = 5, steps: int = 120) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    xs = []
    for x0 in rng.normal(size=(n_demos, 3)) * 0.05:
        x, tr = x0.copy(), []
        for _ in range(steps):
            tr.append(x.copy())
            x = x + 0.02 * A_TRUE @ x
        xs.append(np.array(tr))
    X = np.concatenate(xs)
    return X, X @ A_TRUE.T


@pytest.mark.parametrize(("objective", "tol"), [("mse", 1e-3), ("likelihood", 0.05)])
def test_seds_recovers_a_closed_form_linear_ds(objective: str, tol: float) -> None:
    X, V = _linear_demos()
    m = SEDS(1, objective, max_iter=200, max_samples=120, n_init=1, tol=1e-12).fit(X, V)
    np.testing.assert_allclose(m.A_[0], A_TRUE, atol=tol)
    np.testing.assert_allclose(m.predict(X), V, atol=tol * 0.1 + 1e-4)


def test_the_analytic_mse_gradient_matches_finite_differences() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=(40, 3))
    v = -x + 0.3 * rng.normal(size=(40, 3))
    m = SEDS(3, "mse")
    th = m._init(np.concatenate([x, v], axis=1), 3, 0) + 0.05 * rng.normal(size=75 - 3 * 6)
    assert check_grad(m._loss, m._mse_grad, th, x, v) < 1e-6 * max(
        1.0, float(np.linalg.norm(m._mse_grad(th, x, v)))
    )
    J = approx_fprime(th, lambda t: m._stability(t, 3, 0.0), 1e-7)
    np.testing.assert_allclose(m._stability_jac(th, 3, 0.0), J, atol=1e-4)


def _bell_demos(seed: int, duration_s: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """Three minimum-jerk motions to the origin (a cut's speed profile: slow, fast, slow)
    with sensor noise: a motion no linear DS follows, whose gain must grow along the path."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration_s, 150)
    s = t / duration_s
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s
    xs, vs = [], []
    for _ in range(3):
        x0 = np.array([0.0, -0.10, -0.003]) + rng.normal(0.0, 0.005, 3)
        xs.append(x0 * (1 - p[:, None]) + rng.normal(0.0, 2e-4, (len(t), 3)))
        vs.append(-x0 * dp[:, None] + rng.normal(0.0, 0.01, (len(t), 3)))
    return np.concatenate(xs), np.concatenate(vs)


@pytest.mark.parametrize("seed", range(4))
def test_more_components_fit_a_bell_shaped_motion_better(seed: int) -> None:
    # A K-component SEDS contains every fit of fewer: its optimum is no worse. The GMM's
    # own gains, shifted stable, used to start SLSQP where it flattened the gates: K = 2
    # ended at K = 1's objective (seed 3) and K = 3 above K = 2 (seeds 1, 2).
    xi, v = _bell_demos(seed)
    f = {k: SEDS(k, "mse", margin=1 / 1.5).fit(xi, v).objective_ for k in (1, 2, 3)}
    assert f[2] <= 0.5 * f[1]
    assert f[3] <= 1.02 * f[2]


def test_the_gain_stage_is_least_squares_when_the_constraint_is_slack() -> None:
    # One component: h = 1, so the stage is min ||X Aᵀ - V||², whose closed form is lstsq.
    X, V = _linear_demos()
    V = V + 0.01 * np.random.default_rng(2).normal(size=V.shape)
    scale = np.sqrt(np.mean(np.sum(X**2, axis=1)))  # as fit() scales: A is invariant
    X, V = X / scale, V / scale
    m = SEDS(1, "mse", margin=1e-3, n_init=1, tol=1e-12)
    th = m._init(np.concatenate([X, V], axis=1), 3, 0)
    A = m._fit_gains(th, X, V, 3)[1 + 3 + 6 : 1 + 3 + 6 + 9].reshape(3, 3)
    A_ls = np.linalg.lstsq(X, V, rcond=None)[0].T
    assert np.linalg.eigvalsh(A_ls + A_ls.T).max() < -0.1  # the constraint is slack there
    np.testing.assert_allclose(A, A_ls, atol=1e-4)


@pytest.mark.parametrize("ridge", [0.0, 1e-2])
def test_the_convex_gains_are_the_ridge_least_squares_solution(ridge: float) -> None:
    """Two gates, the constraint slack: the gains solve the normal equations of the
    ridge-regularised least squares (towards −c I) to 1e-6."""
    X, V = _linear_demos()
    V = V + 0.01 * np.random.default_rng(2).normal(size=V.shape)
    X, V = X / 0.05, V / 0.05
    h = np.stack([1 / (1 + np.exp(-X[:, 0] * 20)), 1 - 1 / (1 + np.exp(-X[:, 0] * 20))])
    A, _f, _nit = convex_gains(h, X, V, margin=1e-3, ridge=ridge)
    c = max(-float(np.sum(X * V)) / float(np.sum(X * X)), 1e-3)
    Phi = np.concatenate([h[k][:, None] * X for k in range(2)], axis=1)  # (n, 2d)
    n = len(X)
    G = Phi.T @ Phi / n + ridge * np.eye(6)
    ref = np.concatenate([-c * np.eye(3), -c * np.eye(3)], axis=1).T  # (2d, d): Aᵀ stacked
    B = np.linalg.solve(G, Phi.T @ V / n + ridge * ref)
    want = np.stack([B[:3].T, B[3:].T])
    assert all(np.linalg.eigvalsh(a + a.T).max() < -0.01 for a in want)  # slack
    np.testing.assert_allclose(A, want, atol=1e-6)


def test_the_convex_fit_moves_with_its_data_not_with_rounding() -> None:
    """A 1e-12 relative perturbation of the samples moves the default fit's field by as
    little (well under 1e-6 of its speed); the joint fit's can move by far more."""
    art = write_aligned(Path(tempfile.mkdtemp()), aligned_arrays(7, 3, 300))
    pd = phased_demos(art, PhaseParams())
    xi, v, *_rest = (np.concatenate(p) for p in zip(*[
        (x - x[-1], np.gradient(x, t, axis=0)) for t, x, _w in pd.segment(1) if len(t) > 3
    ], strict=True))  # fmt: skip
    rng = np.random.default_rng(1)
    noisy = [a * (1 + 1e-12 * rng.standard_normal(a.shape)) for a in (xi, v)]
    m0, _ = fit_auto(xi, v, margin=0.2)
    m1, _ = fit_auto(*noisy, margin=0.2)
    assert len(m0.priors_) == len(m1.priors_)
    f0, f1 = m0.predict(xi), m1.predict(xi)
    assert np.abs(f0 - f1).max() < 1e-6 * np.abs(v).max()


def test_the_cached_field_is_seds_velocity() -> None:
    art = write_aligned(Path(tempfile.mkdtemp()), aligned_arrays(3, 3, 200))
    pd = phased_demos(art, PhaseParams())
    t, x, _w = next(iter(pd.segment(2)))
    m = SEDS(3).fit(x - x[-1], np.gradient(x, t, axis=0))
    xi = x - x[-1] + np.random.default_rng(0).normal(scale=0.01, size=x.shape)
    want = seds_velocity(m.priors_, m.means_, m.covariances_, xi)
    np.testing.assert_allclose(
        SedsVelocity(m.priors_, m.means_, m.covariances_)(xi), want, rtol=1e-12, atol=1e-15
    )


@pytest.fixture(scope="module")
def models():
    art = write_aligned(Path(tempfile.mkdtemp()), aligned_arrays(0, 4, 250))
    pd = phased_demos(art, PhaseParams())
    return pd, fit_motion_model(pd, 2, "mse")


def test_every_learned_A_satisfies_the_stability_constraint(models) -> None:
    """``A + Aᵀ ≼ −I / T``, T the phase's longest demo: a guaranteed rate, not only a sign."""
    pd, ms = models
    for phase, m in ms.items():
        margin = stability_margin([t[-1] - t[0] for t, _x, _v in moving_part(pd, phase)])
        assert 0.05 < margin < 50.0  # 1 / (a phase of 20 ms to 20 s)
        for A in m.A:
            assert np.linalg.eigvalsh(A + A.T).max() <= -margin + 1e-12


def test_rollouts_from_a_grid_of_starts_converge_to_the_attractor(models) -> None:
    _pd, ms = models
    grid = np.array(list(itertools.product((-0.05, 0.0, 0.05), repeat=3)))
    for m in ms.values():
        end = m.rollout(m.attractor + grid, 0.02, 3000)[-1]
        assert np.linalg.norm(end - m.attractor, axis=1).max() < 1e-3


def test_rollouts_from_the_demos_starts_converge_within_1mm(models) -> None:
    pd, ms = models
    acc = ds_accuracy(pd, ms)
    assert set(acc) == {"ds1", "ds2", "ds3"}
    for a in acc.values():
        assert a["converged_max_m"] < 1e-3
        assert a["dtw_m"] > 0 and a["pos_rmse_m"] < 0.05
        # the rollout on the demo's steps is the head of the converged one: pointwise the
        # nearest point is no farther than the same-time point, and mean <= RMS
        assert 0 < a["path_m"] <= a["pos_rmse_m"]
        # DTW-aligned: the timing out, the order kept (no better than the nearest point
        # by more than the interpolation between rollout steps)
        assert 0.9 * a["path_m"] <= a["aligned_mean_m"] <= a["aligned_rmse_m"]


def test_seds_refuses_too_few_samples() -> None:
    with pytest.raises(VicError, match=r"phase 2 \(ds1\): 8 samples, too few to fit a DS"):
        SEDS(2).fit(np.ones((8, 3)), np.ones((8, 3)), name="phase 2 (ds1)")


def test_the_idle_head_ends_where_the_motion_starts_despite_tremor() -> None:
    # 0.6 s still with a 0.3 mm tremor (its plain gradient: ~20 mm/s, above 5 % of the
    # peak), then a 100 mm min-jerk move over 1.5 s: the phase's DS starts with the move
    from cutpipe.learn.demos import DemoSet
    from cutpipe.vic.demos import PhasedDemos
    from cutpipe.vic.motion import moving_part
    from cutpipe.vic.phases import Phases

    t = np.arange(0.0, 3.0, 0.01)
    tau = np.clip((t - 0.6) / 1.5, 0.0, 1.0)
    s = 0.1 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    x = np.column_stack([s, np.zeros_like(t), -s])
    x += np.random.default_rng(0).normal(scale=3e-4, size=x.shape)
    n = len(t)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (1, n, 1))
    demos = DemoSet(("d",), t[None], x[None], quat, np.zeros((1, n, 6)))
    pd = PhasedDemos(demos, (Phases(int(2.2 / 0.01), int(2.6 / 0.01), n, np.eye(3)[0]),), "table")
    ((tm, _xm, vm),) = moving_part(pd, 1, 0.2)
    assert moving_part(pd, 1)[0][0][0] < 0.3  # the plain gradient: the tremor passes
    assert 0.6 <= tm[0] <= 0.75
    # the velocity is the move's, not the tremor's: within 10 mm/s of the closed form
    k = (tm > 0.8) & (tm < 2.0)
    v_true = 0.1 * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / 1.5
    np.testing.assert_allclose(vm[k, 0], v_true[np.isin(t, tm[k])], atol=0.01)
    # seds_onset_s: the same onset from a smoothed speed, the velocities the plain gradient's
    ((to, xo, vo),) = moving_part(pd, 1, 0.0, 0.2)
    assert to[0] == tm[0]
    a = int(np.searchsorted(t, to[0]))
    b = int(2.2 / 0.01)
    np.testing.assert_array_equal(vo, np.gradient(x[:b], t[:b], axis=0)[a:])
