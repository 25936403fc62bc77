"""The contact model's shortcuts give what the full interpolation gives."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.contact_span import count_below, edge_clear, narrow_span


@pytest.mark.parametrize("seed", range(20))
def test_count_below_is_searchsorted(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lu = np.sort(rng.uniform(0, 1, 50).round(2))  # with ties
    uc = np.sort(rng.uniform(-0.1, 1.1, 300).round(2))
    assert np.array_equal(count_below(lu, uc), np.searchsorted(lu, uc))
    shuffled = rng.permutation(lu)  # not sorted: the fallback
    assert np.array_equal(count_below(shuffled, uc), np.searchsorted(shuffled, uc))


@pytest.mark.parametrize("seed", range(20))
def test_the_bins_left_out_are_above_every_kerf_depth(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lu = np.linspace(0.0, 0.1, 41)
    lz = 0.02 + 0.01 * np.sin(lu * rng.uniform(20, 80) + rng.uniform(0, 6))
    zc_max = float(rng.uniform(0.012, 0.028))
    u0, du = -0.01, 1e-3
    j0, j1 = 10, 110
    ja, jb = narrow_span(lu, lz, zc_max, j0, j1, u0, du)
    uc = u0 + du * np.arange(j0, j1 + 1)
    i1 = np.clip(np.searchsorted(lu, uc), 1, len(lu) - 1)
    f = (uc - lu[i1 - 1]) / np.maximum(lu[i1] - lu[i1 - 1], 1e-15)
    z_e = lz[i1 - 1] * (1.0 - f) + lz[i1] * f
    out = (np.arange(j0, j1 + 1) < ja) | (np.arange(j0, j1 + 1) > jb)
    assert np.all(z_e[out] >= zc_max)
    assert jb >= ja or not np.any(z_e < zc_max)  # a bin below zc_max is never left out


def test_an_edge_above_the_kerf_is_clear_and_one_below_is_not() -> None:
    pts = np.column_stack([np.linspace(0, 0.1, 11), np.zeros(11), np.full(11, 0.05)])
    steps = np.diff(pts, axis=0)
    assert edge_clear(pts, steps, np.eye(3), (1.0, 0.0), 0.04)
    assert not edge_clear(pts, steps, np.eye(3), (1.0, 0.0), 0.06)
    # an edge across u (no step along u): never a shortcut
    assert not edge_clear(pts, steps, np.eye(3), (0.0, 1.0), 0.04)


@pytest.mark.parametrize("seed", range(4))
def test_a_straight_edge_read_off_its_end_samples_gives_the_full_steps(seed: int) -> None:
    """The straight edge's shortcut (the bins' w and z on the line through its end samples,
    the lowest sample at an end) against the general interpolation of every sample: a random
    walk of a tilted, turning knife through a block, then down onto the board and along it;
    the same contact to rounding, step by step, and the same kerf."""
    from cutpipe.sim.contact import ContactModel, TissueBox

    rng = np.random.default_rng(seed)
    edge = np.array([[-0.03, 0.0, -0.10], [0.03, 0.0, -0.10 + rng.uniform(-0.01, 0.01)]])
    box = TissueBox(np.array([0.0, 0.0]), np.array([1.0, 0.0]), (0.10, 0.05, 0.04), 0.0)
    models = [ContactModel(edge, box, 300.0, 0.3, 1e5, 10.0, 0.4, 1e-4, 0.004, 200.0)]
    models.append(ContactModel(edge, box, 300.0, 0.3, 1e5, 10.0, 0.4, 1e-4, 0.004, 200.0))
    assert models[0]._straight
    models[1]._straight = False  # the general path
    p, yaw, tilt = np.array([0.0, 0.0, 0.15]), 0.0, 0.0
    for k in range(160):
        p = p + np.array([rng.normal(0, 4e-4), rng.normal(0, 1e-4), -6e-4 if k < 110 else 0.0])
        yaw, tilt = yaw + rng.normal(0, 0.01), tilt + rng.normal(0, 0.005)
        cz, sz, cy, sy = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
        R = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
            [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]]
        )
        a, b = (m.step(R, p, 0.005) for m in models)
        np.testing.assert_allclose(a.wrench_flange, b.wrench_flange, rtol=1e-9, atol=1e-9)
        assert a.springs.shape == b.springs.shape and a.board_row == b.board_row
        assert a.tissue_fn == pytest.approx(b.tissue_fn, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(models[0].z_cut, models[1].z_cut, atol=1e-12)
    assert (models[0].z_cut < models[0].z_top - 1e-3).any()  # it cut
