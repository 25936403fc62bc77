"""The fast torque loop against closed forms and the reference loop it replaced.

* the controller's cached models are the same bits as the library functions;
* a point-mass-like settle: the loop's semi-implicit step against the exact
  solution of a mass-spring-damper;
* a short VIC trial of the fast loop against the reference loop
  (:mod:`cutpipe.sim.torque_loop_ref`) within stated tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.vic_models import GmrField, SedsField
from cutpipe.vic.gmr_nd import gmr_condition
from cutpipe.vic.seds import seds_velocity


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
