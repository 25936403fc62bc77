"""PCA latent model: features, standardisation, signs, automatic dimension."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from cutpipe.core.frames import quat_angle, quat_from_rotvec, quat_mean, quat_mul
from cutpipe.learn.demos import demo_set_from_table
from cutpipe.learn.latent import LatentPCA, choose_latent_dim


def _samples(arrays: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ds = demo_set_from_table(pa.table(arrays), "test")
    return (
        ds.x_world.reshape(-1, 3),
        ds.quat_wxyz.reshape(-1, 4),
        ds.wrench_flange.reshape(-1, 6),
    )


def test_quat_mean_is_sign_invariant_and_recovers_a_symmetric_spread() -> None:
    q0 = quat_from_rotvec([0.3, -0.2, 1.0])
    offsets = quat_from_rotvec([[0.1, 0, 0], [-0.1, 0, 0], [0, 0.05, 0], [0, -0.05, 0]])
    q = quat_mul(offsets, q0)
    q[1] *= -1
    assert quat_angle(quat_mean(q), q0) < 1e-9


def test_auto_latent_dim_reconstructs_the_demos_within_a_millimetre(arrays4: dict) -> None:
    x, q, f = _samples(arrays4)
    d, trace = choose_latent_dim(x, q, f, 1e-3, 5e-3)
    assert trace[-1]["recon_m"] <= 1e-3 and trace[-1]["recon_rad"] <= 5e-3
    assert all(t["recon_m"] > 1e-3 or t["recon_rad"] > 5e-3 for t in trace[:-1])
    assert d == trace[-1]["d"] < 12
    one = LatentPCA(1).fit(x, q, f).recon_errors(x, q, f)
    assert one[0] > 0.02  # the paper's 1-D latent cannot hold a two-segment cut


def test_pca_signs_are_fixed_and_refits_identical(arrays4: dict) -> None:
    x, q, f = _samples(arrays4)
    a = LatentPCA(4).fit(x, q, f)
    b = LatentPCA(4).fit(x[::-1].copy(), q[::-1].copy(), f[::-1].copy())
    rows = np.arange(4)
    big = np.argmax(np.abs(a.components_), axis=1)
    assert np.all(a.components_[rows, big] > 0)
    np.testing.assert_allclose(a.components_, b.components_, atol=1e-10)


def test_constant_features_are_reported_not_divided_by_zero(arrays4: dict) -> None:
    x, q, f = _samples(arrays4)
    x = x.copy()
    x[:, 2] = 0.25  # planar motion
    f = np.zeros_like(f)  # demos without a wrench
    q = np.tile(q[:1], (len(q), 1))  # fixed orientation
    pca = LatentPCA(2).fit(x, q, f)
    assert pca.constant_features_ == ["z", "rx", "ry", "rz", "fx", "fy", "fz", "tx", "ty", "tz"]
    assert np.all(np.isfinite(pca.components_))
    xr, qr, fr = pca.inverse_transform(pca.transform(x, q, f))
    assert np.max(np.abs(xr - x)) < 1e-9 and np.max(np.abs(fr)) < 1e-12
    assert np.max(quat_angle(qr, q)) < 1e-9
