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
from cutpipe.vic.motion import ds_accuracy, fit_motion_model
from cutpipe.vic.phases import PhaseParams
from cutpipe.vic.seds import SEDS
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


@pytest.fixture(scope="module")
def models():
    art = write_aligned(Path(tempfile.mkdtemp()), aligned_arrays(0, 4, 250))
    pd = phased_demos(art, PhaseParams())
    return pd, fit_motion_model(pd, 2, "mse")


def test_every_learned_A_satisfies_the_stability_constraint(models) -> None:
    _pd, ms = models
    for m in ms.values():
        for A in m.A:
            assert np.linalg.eigvalsh(A + A.T).max() <= -1e-3 + 1e-12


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


def test_seds_refuses_too_few_samples() -> None:
    with pytest.raises(VicError, match=r"phase 2 \(ds1\): 8 samples, too few to fit a DS"):
        SEDS(2).fit(np.ones((8, 3)), np.ones((8, 3)), name="phase 2 (ds1)")
