"""Edge mechanics: the slice/push law against its closed form, the fitted blade, the contour."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.core.config import config_from_dict
from cutpipe.core.errors import ConfigError
from cutpipe.sim.contact import ContactModel, TissueBox, atkins_forces, crack_advance
from cutpipe.sim.edge import Blade
from cutpipe.sim.params import sim_params
from cutpipe.sim.tissue import section

G, MU, DY = 200.0, 0.5, 0.004
EYE = np.eye(3)
LONG = np.array([[-0.10, 0.0, -0.10], [0.10, 0.0, -0.10]])  # longer than the block: no front


def _block(contour: np.ndarray | None = None) -> TissueBox:
    return TissueBox(np.zeros(2), np.array([1.0, 0.0]), (0.10, 0.05, 0.04), 0.0, contour)


def _slice(xi: float, steps: int = 100, dn: float = 2e-4) -> tuple[np.ndarray, ContactModel, float]:
    """Descend dn per step and slide xi dn along the edge; forces per step and the knife's work."""
    cm = ContactModel(LONG, _block(), G, MU, 1e5, 0.0, 0.3, 1e-4, DY, 200.0)
    p = np.array([0.0, 0.0, 0.14])
    cm.step(EYE, p, 0.02)
    out, work, f_prev = [], 0.0, np.zeros(3)
    for _ in range(steps):
        dp = np.array([xi * dn, 0.0, -dn])
        p = p + dp
        f = cm.step(EYE, p, 0.02).force_world
        work -= 0.5 * (f + f_prev) @ dp
        f_prev = f
        out.append(f)
    for _ in range(40):  # lift out
        dp = np.array([0.0, 0.0, 1e-3])
        p = p + dp
        f = cm.step(EYE, p, 0.02).force_world
        work -= 0.5 * (f + f_prev) @ dp
        f_prev = f
    return np.array(out), cm, work


@pytest.mark.parametrize("xi", [0.0, 0.5, 1.0, 2.0])
def test_steady_slicing_meets_the_atkins_law_on_a_straight_edge(xi: float) -> None:
    f, cm, work = _slice(xi)
    fn, ft = atkins_forces(G, 0.10, MU, np.array(xi))  # the block's 0.10 m under the edge
    steady = f[-10:].mean(axis=0)
    assert steady[2] == pytest.approx(float(fn), rel=0.02)
    assert -steady[0] == pytest.approx(float(ft), rel=0.03)
    # the energy balance: the knife's work = G x new surface + friction (+ what is stored);
    # off by the pre-slip's start (the slide's first mm stretches it, not the slider)
    e = cm.energy
    parts = e.fracture + e.friction + e.board_friction + e.stored
    assert work == pytest.approx(parts, rel=0.03)
    assert e.fracture == pytest.approx(G * 0.10 * (100 * 2e-4 - DY / (1 + xi**2)), rel=0.02)


def test_the_normal_force_falls_as_the_slice_push_ratio_grows() -> None:
    peaks = [float(_slice(xi, steps=60)[0][:, 2].max()) for xi in (0.0, 0.5, 1.0, 2.0)]
    assert all(a > b for a, b in zip(peaks, peaks[1:], strict=False))
    assert peaks[2] == pytest.approx(0.5 * peaks[0], rel=0.03)  # ratio 1: half, 1 / (1 + 1)


def test_crack_advance_solves_the_yield_condition() -> None:
    A = np.array([0.0, 0.002, 0.004, 0.006, 0.006, 0.01])
    d = np.array([0.0, 0.001, 0.0, 0.0, 0.002, 0.0005])
    c = crack_advance(A, d, DY)
    assert c[0] == 0.0 and c[2] == 0.0  # no slide: elastic up to dy
    assert c[3] == pytest.approx(0.002)  # no slide: a plain yield at dy
    rest = A - c
    with_slide = d > 0
    xi = d[with_slide] / c[with_slide]
    assert rest[with_slide] == pytest.approx(DY / (1 + xi**2), rel=1e-6)


def test_a_curved_edge_is_fitted_through_its_points() -> None:
    chord = np.array([[0.0, 0.0, 0.10], [0.12, 0.0, 0.10]])
    pts = np.array([[0.0, 0.0], [0.03, -0.004], [0.06, -0.006], [0.09, -0.004], [0.12, 0.0]])
    blade = Blade.fit(chord, pts, 2)
    # y' points from the edge to the flange (-z_E here): a belly 6 mm lower in the middle
    mid = blade.points[len(blade.points) // 2]
    assert mid[2] == pytest.approx(0.10 + 0.006, abs=5e-4)  # least squares through 5 points
    assert blade.points[0] == pytest.approx(chord[0], abs=2e-4)
    assert blade.height_m == pytest.approx(0.03, abs=1e-3)  # spine 30 mm above the chord


def test_the_contour_gives_the_material_per_bin() -> None:
    tri = np.array([[-0.05, 0.0], [0.05, 0.0], [0.0, 0.04], [-0.05, 0.0]])
    bot, top = section(tri, np.array([-0.06, -0.025, 0.0, 0.025]))
    assert np.isnan(top[0])
    assert top[1:] == pytest.approx([0.02, 0.04, 0.02])
    assert bot[1:] == pytest.approx([0.0, 0.0, 0.0])
    cm = ContactModel(LONG, _block(tri), G, MU, 1e5, 0.0, 0.3, 1e-4, DY, 200.0)
    p = np.array([0.0, 0.0, 0.15])
    cm.step(EYE, p, 0.02)
    for z in np.linspace(0.15, 0.0995, 200):  # straight down to 0.5 mm above the board
        cm.step(EYE, np.array([0.0, 0.0, z]), 0.02)
    assert cm.separated(0.001)  # the kerf runs through the whole triangle
    assert cm.energy.fracture == pytest.approx(G * (0.5 * 0.10 * 0.04 - 0.10 * DY), rel=0.05)


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"edge_profile_m": [[0, 0], [0.1, 0]], "edge_degree": 2}, "2 points are fewer than"),
        (
            {"edge_profile_m": [[0, 0], [0.1, 0.02], [0.0, 0.02], [0.1, 0.0]], "edge_degree": 3},
            "crosses itself",
        ),
        (
            {"tissue_contour_m": [[-0.05, 0], [0.05, 0], [0.0, 0.04]]},
            "tissue_contour_m: expected at least 4",
        ),
        (
            {"tissue_contour_m": [[-0.05, 0], [0.05, 0], [0.05, 0.04], [0.0, 0.04]]},
            "not closed",
        ),
        ({"toughness_n_m": -1.0}, r"toughness_n_m: expected a positive number, got -1"),
        ({"mu": -0.2}, r"mu: expected a positive number, got -0.2"),
        ({"material": "cheese"}, "material: expected one of foam, onion, potato"),
    ],
)
def test_bad_geometry_and_materials_are_refused_naming_the_key(table: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        sim_params(config_from_dict({"simulate": table}, "bad.toml"))


def test_friction_presets_follow_the_paper() -> None:
    for name, mu in (("onion", 0.477), ("potato", 0.7), ("foam", 0.5)):
        p = sim_params(config_from_dict({"simulate": {"material": name}}, "m.toml"))
        assert p.mu == mu
    p = sim_params(config_from_dict({"simulate": {"material": "onion", "mu": 0.3}}, "m.toml"))
    assert p.mu == 0.3  # an explicit mu wins


@pytest.mark.parametrize("depth", [0.006, 0.012, 0.03])
def test_an_edge_slicing_in_from_the_side_balances_its_energy(depth: float) -> None:
    # a 40 mm edge moves along itself at a constant height through the block's side: its
    # leading end meets the crack front, and the work against the front pays the fracture
    # and the elastic layer the entering bins are left with, (A - dy) + dy/2 per unit G
    edge = np.array([[-0.04, 0.0, 0.0], [0.0, 0.0, 0.0]])
    cm = ContactModel(edge, _block(), G, MU, 1e5, 0.0, 0.3, 1e-4, DY, 200.0)
    p = np.array([-0.06, 0.0, 0.04 - depth])
    cm.step(EYE, p, 0.02)
    work, f_prev = 0.0, np.zeros(3)
    dp = np.array([2e-4, 0.0, 0.0])
    for _ in range(500):  # 100 mm along u: in through one side, out through the other
        p = p + dp
        f = cm.step(EYE, p, 0.02).force_world
        work -= 0.5 * (f + f_prev) @ dp
        f_prev = f
    e = cm.energy
    assert e.fracture > G * 0.06 * (depth - DY)  # it cut
    parts = e.fracture + e.friction + e.board_friction + e.board_damping + e.stored
    assert parts == pytest.approx(work, rel=0.02)
