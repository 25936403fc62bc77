"""EM with responsibilities shared by the samples of one aligned index, and the 2-demo fit."""

from __future__ import annotations

import warnings

import numpy as np
import pyarrow as pa
import pytest
from sklearn.mixture import GaussianMixture

from cutpipe.learn.demos import demo_set_from_table
from cutpipe.learn.gmr import time_slices
from cutpipe.learn.model import fit_latent_reference
from cutpipe.learn.params import FitParams
from cutpipe.learn.quality import latent_quality
from cutpipe.learn.tied_em import grouped_em
from cutpipe.synth.demos import DemoParams
from tests.learn.synthetic import aligned_arrays


def _curve(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    noise = 0.05 * rng.normal(size=(n, 2))
    return t, np.column_stack([10 * t, np.sin(6 * t) + noise[:, 0], np.cos(4 * t) + noise[:, 1]])


def test_one_sample_per_group_is_scikit_learns_em() -> None:
    t, x = _curve(300, 0)
    w, mu, cov = time_slices(t, x, 6, 1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tol = 0: scikit-learn warns it did not converge
        ref = GaussianMixture(
            6, covariance_type="full", reg_covar=1e-6, max_iter=7, tol=0.0,
            weights_init=w, means_init=mu, precisions_init=np.linalg.inv(cov),
        ).fit(x)  # fmt: skip
    w2, mu2, cov2, _ = grouped_em(x, np.arange(len(t)), w, mu, cov, 1e-6, max_iter=7, tol=0.0)
    np.testing.assert_allclose(w2, ref.weights_, atol=1e-12)
    np.testing.assert_allclose(mu2, ref.means_, atol=1e-10)
    np.testing.assert_allclose(cov2, ref.covariances_, atol=1e-10)


def test_shared_responsibilities_weigh_every_demo_the_same() -> None:
    # Two "demos" 3 units apart in one coordinate: each component's mean lies half-way.
    t, x = _curve(200, 1)
    offset = np.array([0.0, 3.0, 0.0])
    both = np.vstack([x - offset / 2, x + offset / 2])
    key = np.tile(np.arange(len(t)), 2)
    w, mu, cov = time_slices(key, both, 8, 1e-6)
    _, mu2, _, converged = grouped_em(both, key, w, mu, cov, 1e-6)
    assert converged
    own = time_slices(t, x, 8, 1e-6)[1]
    # Every component holds both demos' samples of its indices in equal shares, so its
    # mean stays on the demos' mean curve x (EM only moves it along x, by < 0.02 here),
    # where scikit-learn's EM shifts components towards one demo by 3 % of the offset.
    assert np.max(np.abs(mu2[:, 1] - own[:, 1])) < 0.03
    plain = GaussianMixture(
        8, covariance_type="full", reg_covar=1e-6, weights_init=w, means_init=mu,
        precisions_init=np.linalg.inv(cov),
    ).fit(both)  # fmt: skip
    assert np.max(np.abs(plain.means_[:, 1] - own[:, 1])) > 0.08


def test_slices_hold_every_demo_of_their_indices() -> None:
    key = np.tile(np.arange(166), 2)  # 332 samples: K = 30 slices of 11 or 12 samples
    x = np.column_stack([key, np.repeat([0.0, 1.0], 166)])
    w, mu, _ = time_slices(key.astype(float), x, 30, 1e-6)
    np.testing.assert_allclose(mu[:, 1], 0.5)  # demo 1 is half of every slice
    assert w.sum() == pytest.approx(1.0)


@pytest.mark.parametrize(("seed", "m"), [(16, 166), (20, 250)])
def test_two_demo_sets_are_within_a_millimetre_of_their_mean(seed: int, m: int) -> None:
    """Two demos centimetres apart (the grid's drops + jitter and 60 Hz rows had 1.26, 1.41 mm)."""
    demos = demo_set_from_table(pa.table(aligned_arrays(seed, 2, m, DemoParams())), "gen")
    spread = np.linalg.norm(demos.x_world[0] - demos.x_world[1], axis=-1)
    assert np.median(spread) > 0.02  # the demos are apart: a 5 % tilt of shares is 1 mm
    model = fit_latent_reference(demos, FitParams(), "gen")
    assert latent_quality(model, demos)["gmr_vs_mean_m"] <= 1e-3
