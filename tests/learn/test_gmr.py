"""GMM-GMR: conditioning against the gmr package, derivatives, quaternion continuity."""

from __future__ import annotations

import numpy as np
import pytest
from gmr import GMM
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.mixture import GaussianMixture

from cutpipe.core.frames import quat_from_rotvec
from cutpipe.learn.gmr import (
    TimeGMM,
    derivatives,
    gmm_bic,
    gmr_predict,
    quat_derivatives,
    time_slices,
)
from cutpipe.learn.latent import LatentPCA
from cutpipe.learn.model import LatentReference


def _random_gmm(rng: np.random.Generator, k: int, d: int) -> tuple[np.ndarray, ...]:
    w = rng.uniform(0.2, 1.0, k)
    means = rng.normal(size=(k, 1 + d)) * [3.0] + [[4.0] + [0.0] * d]
    a = rng.normal(size=(k, 1 + d, 1 + d))
    covs = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(1 + d)
    return w / w.sum(), means, covs


def test_gmr_equals_the_gmr_packages_conditioning() -> None:
    rng = np.random.default_rng(3)
    for k, d in ((1, 1), (10, 1), (10, 4), (7, 9)):
        w, mu, cov = _random_gmm(rng, k, d)
        t = np.linspace(-2.0, 10.0, 301)
        ours = gmr_predict(w, mu, cov, t)
        theirs = GMM(k, priors=w, means=mu, covariances=cov).predict(np.array([0]), t[:, None])
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)


def test_timegmm_fit_is_deterministic_and_in_seconds() -> None:
    rng = np.random.default_rng(0)
    t = np.tile(np.linspace(0, 8, 166), 4)
    z = np.column_stack([np.sin(t), np.cos(t)]) + 0.01 * rng.normal(size=(len(t), 2))
    a, b = TimeGMM(10).fit(t, z), TimeGMM(10).fit(t, z)
    np.testing.assert_array_equal(a.means_, b.means_)
    assert np.all(np.diff(a.means_[:, 0]) >= 0) and 0 < a.means_[0, 0] < a.means_[-1, 0] < 8
    err = np.abs(
        a.predict(np.linspace(0.5, 7.5, 50))
        - np.column_stack([np.sin(np.linspace(0.5, 7.5, 50)), np.cos(np.linspace(0.5, 7.5, 50))])
    )
    assert err.max() < 0.08  # 10 linear pieces on 1.3 periods of a unit circle


def test_derivatives_are_backward_differences_zero_at_the_start() -> None:
    t = np.linspace(0.0, 1.0, 101)
    x = np.column_stack([t**2, 3 * t])
    v, a = derivatives(t, x)
    assert np.all(v[0] == 0) and np.all(a[0] == 0)
    np.testing.assert_allclose(v[1:, 1], 3.0)
    np.testing.assert_allclose(a[2:, 0], 2.0, rtol=1e-9)
    q = quat_from_rotvec(np.column_stack([0.5 * t, 0 * t, 0 * t]))
    w, wd = quat_derivatives(t, q)
    assert np.all(w[0] == 0) and np.all(wd[0] == 0)
    np.testing.assert_allclose(w[1:, 0], 0.5, rtol=1e-9)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    flips=st.lists(st.booleans(), min_size=120, max_size=120),
)
def test_reference_quaternions_are_unit_and_sign_continuous(seed: int, flips: list[bool]) -> None:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 4, 120)
    rv = np.column_stack([np.sin(t), 0.5 * t, rng.uniform(2.5, 3.1) + 0.1 * t])  # near π
    q = quat_from_rotvec(rv)
    q[np.array(flips)] *= -1.0  # arbitrary signs in the input
    x = rng.normal(size=(120, 3)) * 0.01
    f = np.zeros((120, 6))
    pca = LatentPCA(3).fit(x, q, f)
    tt = np.tile(t, 1)
    model = LatentReference(pca, TimeGMM(5).fit(tt, pca.transform(x, q, f)), [], [])
    _, q_ref, _ = model.reference(np.linspace(0, 4, 400))
    np.testing.assert_allclose(np.linalg.norm(q_ref, axis=1), 1.0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", q_ref[1:], q_ref[:-1]) > 0)


def test_time_slices_are_the_moments_of_equal_time_slices() -> None:
    rng = np.random.default_rng(1)
    t = np.tile(np.linspace(0.0, 6.0, 60), 3)  # three demos on one grid
    x = np.column_stack([t, np.sin(t), rng.normal(size=len(t))])
    w, mu, cov = time_slices(t, x, 4, 1e-6)
    np.testing.assert_allclose(w, 0.25)
    for k, (lo, hi) in enumerate(((0, 15), (15, 30), (30, 45), (45, 60))):
        part = x[np.isin(np.arange(len(t)) % 60, np.arange(lo, hi))]
        np.testing.assert_allclose(mu[k], part.mean(axis=0), atol=1e-12)
        np.testing.assert_allclose(cov[k], np.cov(part.T, bias=True) + 1e-6 * np.eye(3), atol=1e-12)


def test_gmm_bic_equals_scikit_learns() -> None:
    rng = np.random.default_rng(2)
    x = np.vstack([rng.normal(size=(80, 3)), rng.normal(3.0, 0.5, size=(80, 3))])
    g = GaussianMixture(3, covariance_type="full", random_state=0).fit(x)
    assert gmm_bic(x, g.weights_, g.means_, g.covariances_) == pytest.approx(g.bic(x), rel=1e-10)


@pytest.mark.parametrize("method", ["slices", "slices_em", "kmeans_em"])
def test_every_gmm_method_regresses_a_smooth_curve(method: str) -> None:
    t = np.tile(np.linspace(0, 8, 166), 4)
    z = np.column_stack([np.sin(t), np.cos(t)])
    g = TimeGMM(12, method=method).fit(t, z)
    assert g.method == method and np.isfinite(g.bic_)
    assert np.all(np.diff(g.means_[:, 0]) >= 0)
    tq = np.linspace(0.5, 7.5, 50)
    assert np.abs(g.predict(tq) - np.column_stack([np.sin(tq), np.cos(tq)])).max() < 0.08
