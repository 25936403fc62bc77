"""The IO models: GMR conditioning, the GPR against sklearn and against the generator's law."""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from cutpipe.synth.damping import arm_damping
from cutpipe.vic.demos import phased_demos
from cutpipe.vic.errors import VicError
from cutpipe.vic.gmr_nd import fit_gmr
from cutpipe.vic.gpr import fit_gpr
from cutpipe.vic.io_models import fit_io_models, force_world
from cutpipe.vic.phases import PhaseParams
from tests.learn.synthetic import aligned_arrays, write_aligned


@pytest.fixture(scope="module")
def pd():
    art = write_aligned(Path(tempfile.mkdtemp()), aligned_arrays(0, 4, 250))
    return phased_demos(art, PhaseParams())


def test_gmr_recovers_a_piecewise_linear_law_and_picks_more_than_one_component() -> None:
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, size=(600, 1))
    y = np.where(u < 0, -2 * u, 3 * u) + 0.01 * rng.normal(size=u.shape)
    m = fit_gmr(u, y, "test")
    assert len(m.priors) > 1 and min(m.bic_by_k, key=m.bic_by_k.get) == len(m.priors)
    q = np.linspace(-0.8, 0.8, 9)[:, None]
    np.testing.assert_allclose(m.predict(q), np.where(q < 0, -2 * q, 3 * q), atol=0.15)


def test_the_stored_gpr_predicts_what_sklearn_does_mean_and_variance() -> None:
    rng = np.random.default_rng(1)
    F = rng.normal(0, 3, size=(150, 3))
    D = arm_damping(F) + rng.normal(0, 0.3, size=(150, 3))
    m = fit_gpr(F, D, "test")
    k = ConstantKernel(m.constant, "fixed") * RBF(m.length_scale, "fixed") + WhiteKernel(
        m.noise, "fixed"
    )
    ref = GaussianProcessRegressor(k, normalize_y=True, optimizer=None).fit(m.x_train, m.y_train)
    q = rng.normal(0, 3, size=(20, 3))
    mu, sd = ref.predict(q, return_std=True)
    mean, var = m.predict(q, return_var=True)
    np.testing.assert_allclose(mean, mu, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(var, sd**2, rtol=1e-6, atol=1e-9)


def test_the_damping_gpr_learns_the_generators_law_from_the_demos(pd) -> None:
    f = force_world(pd)
    io = fit_io_models(pd, arm_damping(f))
    assert io.damping_source.startswith("topic")
    inside = np.linalg.norm(f, axis=-1) < np.percentile(np.linalg.norm(f, axis=-1), 95)
    q = f[inside][::7]
    err = np.abs(np.asarray(io.damping.predict(q)) - arm_damping(q))
    assert err.max() < 0.1 * float(np.ptp(arm_damping(f)))
    _mean, var = io.damping.predict(q, return_var=True)
    assert np.all(var > 0)


def test_without_the_topic_the_damping_is_an_estimate_and_says_so(pd) -> None:
    io = fit_io_models(pd, None)
    assert io.damping_source.startswith("estimate")
    assert set(io.test_rmse) == {"force_n", "damping_n_s_m", "speed_m_s"}
    # the speed model slows the approach down in contact (Fig. 4b)
    free, pressed = io.speed.predict(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 8.0]]))[:, 0]
    assert free > pressed


def test_an_exact_damping_law_fits_without_a_library_warning() -> None:
    """Noise-free damping (an exact law, as a model-written topic is) drives the noise to its
    floor; sklearn's ConvergenceWarning about that must not reach the user's terminal."""
    t = np.linspace(0.0, 6.0, 200)[:, None]
    paths = {  # a straight press ramp; a curved path whose x force barely matters
        "ramp": t / 6.0 * np.array([[2.0, 0.5, 8.0]]),
        "curve": np.c_[np.sin(t), 0.3 * np.cos(t), 4.0 + 3.0 * np.sin(t / 2.0)],
    }
    for name, F in paths.items():
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            m = fit_gpr(F, arm_damping(F), name)
        assert m.noise < 1e-6, name
        np.testing.assert_allclose(m.predict(F[::9]), arm_damping(F[::9]), atol=1e-2)


def test_a_gpr_with_fewer_points_than_hyper_parameters_is_refused() -> None:
    with pytest.raises(VicError, match="force -> damping GPR: 4 points, fewer than the GPR's 5"):
        fit_gpr(np.ones((4, 3)), np.ones((4, 3)), "force -> damping GPR")
