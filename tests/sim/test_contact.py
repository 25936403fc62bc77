"""The contact model against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.contact import ContactModel, TissueBox, clip_segment

G, MU, K, C = 200.0, 0.5, 3000.0, 50.0
L = 0.06
EYE = np.eye(3)


def _model(edge: np.ndarray, centre: tuple[float, float] = (0.0, 0.0)) -> ContactModel:
    box = TissueBox(np.array(centre), np.array([1.0, 0.0]), (0.10, 0.05, 0.04), 0.0)
    return ContactModel(edge, box, G, MU, K, C, plate_mu=0.0, bin_m=1e-4)


def _edge(dy: float = 0.01) -> np.ndarray:
    """A horizontal edge of length L along x_E, 0.1 m below the flange, dy beside it."""
    return np.array([[-L / 2, dy, -0.10], [L / 2, dy, -0.10]])


def test_clip_segment_keeps_the_part_inside_the_box() -> None:
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    t = clip_segment(np.array([-2.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), lo, hi)
    assert t == pytest.approx((0.25, 0.75))
    assert clip_segment(np.array([-2.0, 2.0, 0.0]), np.array([2.0, 2.0, 0.0]), lo, hi) is None


def test_pressing_an_edge_into_fresh_tissue_meets_toughness_times_length() -> None:
    cm = _model(_edge())
    above = cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)  # edge on the top face
    assert np.allclose(above.force_world, 0.0)
    c = cm.step(EYE, np.array([0.0, 0.0, 0.12]), 0.02)  # 20 mm down into fresh tissue
    assert c.new_area_m2 == pytest.approx(L * 0.02, rel=1e-3)
    assert c.force_world == pytest.approx([0.0, 0.0, G * L], rel=1e-3, abs=1e-9)
    # the force acts on the edge (0.01 m beside and 0.1 m below the flange): tau = r x f
    assert c.wrench_flange[3:] == pytest.approx([0.01 * G * L, 0.0, 0.0], rel=1e-3, abs=1e-9)
    assert c.length_m == pytest.approx(L)


def test_slicing_along_the_edge_meets_toughness_times_depth_plus_friction() -> None:
    cm = _model(_edge())
    cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)
    cm.step(EYE, np.array([0.0, 0.0, 0.12]), 0.02)  # pressed in: depth d = 0.02
    c = cm.step(EYE, np.array([0.005, 0.0, 0.12]), 0.02)  # 5 mm along the edge
    d = 0.02
    assert c.new_area_m2 == pytest.approx(0.005 * d, rel=0.03)
    assert c.force_world[0] == pytest.approx(-(1.0 + MU) * G * d, rel=0.03)
    assert c.force_world[1:] == pytest.approx([0.0, 0.0], abs=1e-9)


def test_moving_back_in_the_kerf_meets_no_force() -> None:
    cm = _model(_edge())
    for x, z in ((0.0, 0.14), (0.0, 0.12), (0.005, 0.12)):
        cm.step(EYE, np.array([x, 0.0, z]), 0.02)
    c = cm.step(EYE, np.array([0.0, 0.0, 0.12]), 0.02)
    assert c.new_area_m2 == 0.0
    assert np.allclose(c.force_world, 0.0)


def test_the_plate_is_a_spring_damper_on_the_edge_tip() -> None:
    tilted = np.array([[-L / 2, 0.0, -0.10], [L / 2, 0.0, -0.09]])  # tip: the first end
    cm = _model(tilted, centre=(1.0, 1.0))  # block far away: the plate alone
    p = np.array([L / 2, 0.0, 0.10 - 0.002])  # tip 2 mm into the plate, at rest
    assert cm.step(EYE, p, 0.02).plate_fn == pytest.approx(K * 0.002)
    c = cm.step(EYE, p - [0.0, 0.0, 0.001], 0.02)  # 1 mm further at 0.05 m/s
    assert c.plate_fn == pytest.approx(K * 0.003 + C * 0.05)
    assert c.force_world == pytest.approx([0.0, 0.0, K * 0.003 + C * 0.05])
    leaving = cm.step(EYE, p + [0.0, 0.0, 0.001], 0.02)  # 2 mm up in a step: pulls free
    assert leaving.plate_fn == 0.0
    assert cm.step(EYE, p + [0.0, 0.0, 0.01], 0.02).plate_fn == 0.0


def test_the_kerf_marks_a_through_cut_down_to_the_plate() -> None:
    cm = _model(_edge())
    cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)
    cm.step(EYE, np.array([0.0, 0.0, 0.0995]), 0.02)  # edge 0.5 mm above the plate
    through = cm.through_cut(0.001)
    u = -0.05 + (np.arange(cm.n_bins) + 0.5) * cm.du
    assert through[np.abs(u) < L / 2 - 2e-4].all()
    assert not through[np.abs(u) > L / 2 + 2e-4].any()
