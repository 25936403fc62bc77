"""The contact model against hand-computed cases.

Block 0.10 x 0.05 x 0.04 m on a plate at z = 0; a horizontal edge of length
L = 0.06 m along x, 0.1 m below the flange; δ_y = 4 mm, so the tissue is a
spring of G/δ_y per metre of edge up to G per metre.
"""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.sim.contact import ContactModel, TissueBox, clip_segment, crack_advance

G, MU, K, C, KT = 200.0, 0.5, 3000.0, 50.0, 400.0
DY = 0.004
L = 0.06
EYE = np.eye(3)


def _model(
    edge: np.ndarray, centre: tuple[float, float] = (0.0, 0.0), plate_mu: float = 0.0
) -> ContactModel:
    box = TissueBox(np.array(centre), np.array([1.0, 0.0]), (0.10, 0.05, 0.04), 0.0)
    return ContactModel(edge, box, G, MU, K, C, plate_mu, 1e-4, DY, KT)


def _edge(dy: float = 0.01) -> np.ndarray:
    """A horizontal edge of length L along x_E, 0.1 m below the flange, dy beside it."""
    return np.array([[-L / 2, dy, -0.10], [L / 2, dy, -0.10]])


def _pressed(z_flange: float = 0.12) -> ContactModel:
    """The edge put on the top face, then pressed down to ``z_flange - 0.1``."""
    cm = _model(_edge())
    cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)
    cm.step(EYE, np.array([0.0, 0.0, z_flange]), 0.02)
    return cm


def test_clip_segment_keeps_the_part_inside_the_box() -> None:
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    t = clip_segment(np.array([-2.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), lo, hi)
    assert t == pytest.approx((0.25, 0.75))
    assert clip_segment(np.array([-2.0, 2.0, 0.0]), np.array([2.0, 2.0, 0.0]), lo, hi) is None


def test_a_shallow_press_is_elastic() -> None:
    cm = _model(_edge())
    above = cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)  # edge on the top face
    assert np.allclose(above.force_world, 0.0)
    c = cm.step(EYE, np.array([0.0, 0.0, 0.139]), 0.02)  # 1 mm in: (G / dy) * 1 mm * L
    assert c.force_world == pytest.approx([0.0, 0.0, G * L * 0.001 / DY], rel=1e-6, abs=1e-9)
    assert c.new_area_m2 == 0.0
    assert c.springs[0, 0] == pytest.approx(G / DY * L, rel=1e-3)  # elastic: a spring
    back = cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)  # and back: no damage left
    assert np.allclose(back.force_world, 0.0)
    assert (cm.z_cut == 0.04).all()


def test_pressing_an_edge_into_fresh_tissue_meets_toughness_times_length() -> None:
    cm = _pressed()  # 20 mm down into fresh tissue
    c = cm.step(EYE, np.array([0.0, 0.0, 0.12]), 0.02)
    assert c.force_world == pytest.approx([0.0, 0.0, G * L], rel=1e-3, abs=1e-9)
    # the force acts on the edge (0.01 m beside and 0.1 m below the flange): tau = r x f
    assert c.wrench_flange[3:] == pytest.approx([0.01 * G * L, 0.0, 0.0], rel=1e-3, abs=1e-9)
    assert c.length_m == pytest.approx(L)
    cm2 = _model(_edge())
    cm2.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)
    first = cm2.step(EYE, np.array([0.0, 0.0, 0.12]), 0.02)
    assert first.new_area_m2 == pytest.approx(L * (0.02 - DY), rel=1e-3)  # crack dy above
    assert not (np.abs(first.springs[:, 7]) > 0.99).any()  # yielding: no normal spring


def test_lifting_unloads_the_tissue_elastically() -> None:
    cm = _pressed()  # crack front at 0.024, the edge at 0.020
    c = cm.step(EYE, np.array([0.0, 0.0, 0.122]), 0.02)  # 2 mm up: half the indentation
    assert c.force_world == pytest.approx([0.0, 0.0, G * L / 2], rel=1e-3, abs=1e-9)
    assert c.new_area_m2 == 0.0
    assert cm.step(EYE, np.array([0.0, 0.0, 0.1245]), 0.02).tissue_fn == 0.0


def _law(A: float, d: float) -> tuple[float, float]:
    """Crack advance and what is left compressed, law (B), for trial A and slide d."""
    c = float(crack_advance(np.array([A]), np.array([d]), DY)[0])
    return c, A - c


def test_slicing_along_the_edge_cuts_deeper_by_the_slice_law_and_meets_the_front() -> None:
    cm = _pressed()  # edge 20 mm below the top, crack front dy below it, loaded at G
    c = cm.step(EYE, np.array([0.005, 0.0, 0.12]), 0.02)  # 5 mm along the edge
    c_floor, left_floor = _law(DY, 0.005)  # the kerf floor under the edge
    c_front, left_front = _law(0.02, 0.005)  # the 5 mm of fresh tissue the edge slid into
    assert 0.0 < c_floor < DY and left_floor < DY
    assert c.new_area_m2 == pytest.approx(0.005 * c_front + (L - 0.005) * c_floor, rel=0.03)
    fn = G / DY * (0.005 * left_front + (L - 0.005) * left_floor)
    assert c.tissue_fn == pytest.approx(fn, rel=0.03)
    slice_part = G * (
        0.005 * 0.005 * c_front / (c_front**2 + 0.005**2)
        + (L - 0.005) * 0.005 * c_floor / (c_floor**2 + 0.005**2)
    )  # the tangential part of law (A)
    d = 0.04 - 0.02 - DY  # the crack front ahead of the leading end, less dy
    assert c.force_world[0] == pytest.approx(-(MU * fn + slice_part + G * d), rel=0.05)
    assert c.force_world[1] == pytest.approx(0.0, abs=1e-9)


def test_a_small_slide_stays_on_the_pre_slip_spring() -> None:
    cm = _pressed()
    c = cm.step(EYE, np.array([2e-4, 0.0, 0.12]), 0.02)  # 0.2 mm along: within the pre-slip
    assert c.force_world[0] == pytest.approx(-cm.k_slip * 2e-4, rel=1e-6)
    along = c.springs[np.abs(c.springs[:, 5]) > 0.99]
    assert along[0, 0] == pytest.approx(cm.k_slip)
    assert cm.k_slip == pytest.approx(3.0 * G * L / DY)  # PRESLIP_RATIO x the layer's


def test_moving_back_in_the_kerf_meets_friction_and_no_front() -> None:
    cm = _pressed()
    cm.step(EYE, np.array([0.010, 0.0, 0.12]), 0.02)  # 10 mm along: sliding, deeper
    c = cm.step(EYE, np.array([0.005, 0.0, 0.12]), 0.02)  # 5 mm back through the kerf
    # sliding back: the floor cuts deeper by law (B); the trailing end is 5 mm inside the
    # kerf (> dy), so no crack front ahead of it: friction and the slice part only
    assert c.new_area_m2 > 0.0
    assert c.force_world[0] > 0.0  # against the motion (-x)
    assert c.force_world[0] < MU * c.tissue_fn + G * L * 0.5 + 1e-9  # (A): xi/(1+xi^2) <= 1/2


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


def test_plate_friction_is_a_pre_slip_spring_then_coulomb() -> None:
    tilted = np.array([[-L / 2, 0.0, -0.10], [L / 2, 0.0, -0.09]])
    cm = _model(tilted, centre=(1.0, 1.0), plate_mu=0.5)
    p = np.array([L / 2, 0.0, 0.10 - 0.004])  # tip 4 mm in: F_n = 12 N, slider 6 N
    assert cm.step(EYE, p, 0.02).force_world[:2] == pytest.approx([0.0, 0.0])
    c = cm.step(EYE, p + [0.002, 0.0, 0.0], 0.02)  # 2 mm along x: -k_t * 2 mm = -0.8 N
    assert c.force_world == pytest.approx([-KT * 0.002, 0.0, K * 0.004])
    assert len(c.springs) == 3  # normal and the two tangential springs (sticking)
    c = cm.step(EYE, p + [0.05, 0.0, 0.0], 0.02)  # 48 mm more: slides at mu F_n
    assert c.force_world == pytest.approx([-0.5 * K * 0.004, 0.0, K * 0.004])
    c = cm.step(EYE, p + [0.049, 0.0, 0.0], 0.02)  # 1 mm back: the spring unloads
    assert c.force_world[0] == pytest.approx(-0.5 * K * 0.004 + KT * 0.001)


def test_the_kerf_marks_a_through_cut_where_the_edge_reaches_the_plate() -> None:
    cm = _model(_edge())
    cm.step(EYE, np.array([0.0, 0.0, 0.14]), 0.02)
    cm.step(EYE, np.array([0.0, 0.0, 0.1005]), 0.02)  # edge 0.5 mm above the plate
    through = cm.through_cut(0.001)  # ligament 4.5 mm <= dy + 1 mm
    u = -0.05 + (np.arange(cm.n_bins) + 0.5) * cm.du
    inside = np.abs(u) < L / 2 - 2e-4
    assert through[inside].all()
    assert not through[np.abs(u) > L / 2 + 2e-4].any()
    assert cm.depth_fraction(0.001)[inside] == pytest.approx(1.0)
    assert not cm.through_cut(0.0001)[inside].any()  # ligament 4.5 mm > dy + 0.1 mm
    shallow = _pressed()  # crack front 24 mm above the plate
    assert not shallow.through_cut(0.001).any()
    frac = shallow.depth_fraction(0.001)[inside]
    assert frac == pytest.approx((0.04 - 0.024) / (0.04 - DY - 0.001))
