"""``[vic] seds_select = "data"``: the SEDS's K and onset window chosen from the data."""

from __future__ import annotations

import numpy as np
import pytest

from cutpipe.learn.demos import DemoSet
from cutpipe.vic.demos import PhasedDemos
from cutpipe.vic.phases import Phases
from cutpipe.vic.seds_select import choose_k, onset_window_s, tremor_band_hz


def _piecewise_linear_ds(k: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Samples of ξ̇ = A_j ξ around ``k`` well-separated centres, each its own stable A_j."""
    rng = np.random.default_rng(seed)
    xs, vs = [], []
    for j in range(k):
        centre = 0.05 * np.array([np.cos(2 * np.pi * j / k), np.sin(2 * np.pi * j / k), 0.3 * j])
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        a = -q @ np.diag(rng.uniform(1.0, 4.0, 3)) @ q.T + 2.0 * (rng.random((3, 3)) - 0.5)
        x = centre + rng.normal(scale=4e-3, size=(150, 3))
        xs.append(x)
        vs.append(x @ a.T + rng.normal(scale=1e-3, size=(150, 3)))
    return np.concatenate(xs), np.concatenate(vs)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_the_bic_picks_the_true_number_of_components(k: int) -> None:
    xi, xi_dot = _piecewise_linear_ds(k)
    chosen, scores = choose_k(xi, xi_dot, "ds")
    assert chosen == k, scores
    assert set(scores) == {1, 2, 3, 4}


def _two_demos(t: np.ndarray, paths: list[np.ndarray], tremor_hz: tuple[float, ...]) -> DemoSet:
    """Two demos ``"a"``, ``"b"`` along ``paths`` with a 0.2 mm tremor at ``tremor_hz``."""
    xs = []
    for i, x in enumerate(paths):
        x = x.copy()
        for j, f in enumerate(tremor_hz):
            x += 2e-4 * np.sin(2 * np.pi * f * t[:, None] + np.array([0.3, 1.1, 2.0]) * (i + j + 1))
        xs.append(x)
    n = len(t)
    return DemoSet(
        ("a", "b"),
        np.tile(t, (2, 1)),
        np.array(xs),
        np.tile([1.0, 0.0, 0.0, 0.0], (2, n, 1)),
        np.zeros((2, n, 6)),
    )


def _still_then_move(rate_hz: float, tremor_hz: tuple[float, ...]) -> PhasedDemos:
    """Two demos: 0.6 s still with a 0.2 mm tremor at ``tremor_hz``, then a 100 mm
    min-jerk move over 1.5 s, still again; one phase each at the move."""
    t = np.arange(0.0, 3.0, 1.0 / rate_hz)
    paths = []
    for i in range(2):
        tau = np.clip((t - 0.6 - 0.05 * i) / 1.5, 0.0, 1.0)
        s = 0.1 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
        paths.append(np.column_stack([s, np.zeros_like(t), -s]))
    demos = _two_demos(t, paths, tremor_hz)
    n = len(t)
    ph = Phases(int(2.2 * rate_hz), int(2.6 * rate_hz), n, np.eye(3)[0])
    return PhasedDemos(demos, (ph, ph), "table")


def test_the_tremor_band_is_found_in_the_positions() -> None:
    # equal amplitudes: acceleration power grows as f^4, (8/9)^4 = 0.62 >= 1/2
    pd = _still_then_move(100.0, (8.0, 9.0))
    low, peak = tremor_band_hz(pd.demos.t_common, pd.demos.x_world)
    assert abs(low - 8.0) < 0.5 and abs(peak - 9.0) < 0.5, (low, peak)
    pd = _still_then_move(50.0, (6.0,))
    low, peak = tremor_band_hz(pd.demos.t_common, pd.demos.x_world)
    assert abs(low - 6.0) < 0.5 and abs(peak - 6.0) < 0.5, (low, peak)


def test_the_onset_window_grows_as_the_tremor_slows_and_cuts_the_idle_head() -> None:
    from cutpipe.vic.motion import moving_part

    fast, _ = onset_window_s(_still_then_move(100.0, (10.0, 11.0)))
    slow, band = onset_window_s(_still_then_move(100.0, (5.0, 6.0)))
    assert 0.0 < fast < slow, (fast, slow, band)
    pd = _still_then_move(100.0, (5.0, 6.0))
    assert moving_part(pd, 1)[0][0][0] < 0.3  # the plain gradient: the tremor passes
    starts = [t[0] for t, _x, _v in moving_part(pd, 1, 0.0, slow)]
    assert 0.5 <= starts[0] <= 0.75 and 0.55 <= starts[1] <= 0.8, starts


def _still_then_linear_ds(rate_hz: float = 50.0) -> PhasedDemos:
    """Two demos: 0.6 s still with a 0.2 mm tremor (6, 7 Hz), then a rollout of the
    stable linear DS ξ̇ = A ξ from 0.1 m away, 2.4 s long; one phase each."""
    t = np.arange(0.0, 3.0, 1.0 / rate_hz)
    a = np.array([[-2.0, 1.0, 0.0], [-1.0, -2.0, 0.0], [0.0, 0.0, -3.0]])
    w, v = np.linalg.eig(a)
    paths = []
    for x0 in (np.array([0.1, 0.0, 0.05]), np.array([0.08, 0.04, 0.06])):
        tau = np.clip(t - 0.6, 0.0, None)
        c = np.linalg.solve(v, x0)
        paths.append(np.real((v[None] * (c * np.exp(np.outer(tau, w)))[:, None, :]).sum(axis=2)))
    demos = _two_demos(t, paths, (6.0, 7.0))
    n = len(t)
    ph = Phases(n - 2, n - 1, n, np.eye(3)[0])
    return PhasedDemos(demos, (ph, ph), "table")


def _fit_phase1(pd: PhasedDemos, window: float, k: int) -> dict[str, float]:
    from cutpipe.vic.motion import PhaseDS, ds_accuracy, phase_samples
    from cutpipe.vic.seds import SEDS

    xi, xi_dot, att, _durations = phase_samples(pd, 1, 0.0, window)
    m = SEDS(k, "mse").fit(xi, xi_dot)
    ds = PhaseDS(m.priors_, m.means_, m.covariances_, att, m.A_, 0.0)
    return ds_accuracy(pd, {1: ds}, 0.0, window)["ds2"]


def test_from_the_chosen_onset_a_ds_meets_its_demos_and_the_idle_head_is_counted() -> None:
    # demos that are a linear DS after an idle head: from the chosen onset a linear SEDS
    # follows them in time; with the idle head kept (the plain gradient's onset) it cannot
    # wait. (K = 1, the DS's own; see docs/variable-impedance.md §2.)
    pd = _still_then_linear_ds()
    onset, _band = onset_window_s(pd)
    cut, kept = _fit_phase1(pd, onset, 1), _fit_phase1(pd, 0.0, 1)
    assert cut["pos_rmse_m"] < 3e-3 and kept["pos_rmse_m"] > 10e-3, (cut, kept)
    assert cut["converged_max_m"] < 1e-3
    # over the whole phase, held at the start until the onset: the idle head costs ~nothing;
    # started at the phase's start instead, the DS leaves 0.6 s before the demo does
    assert abs(cut["pos_rmse_held_m"] - cut["pos_rmse_m"]) < 1e-3
    assert cut["pos_rmse_start_m"] > 10e-3


def test_cross_validation_refuses_a_single_demo_and_scores_every_k() -> None:
    from cutpipe.vic.errors import VicError
    from cutpipe.vic.motion import moving_part
    from cutpipe.vic.seds_select import choose_k_cv

    pd = _still_then_linear_ds()
    onset, _band = onset_window_s(pd)
    parts = moving_part(pd, 1, 0.0, onset)
    k, scores = choose_k_cv(parts, "ds2")
    assert set(scores) == {1, 2, 3, 4} and scores[k] == min(scores.values())
    assert scores[1] < 1e-2  # the demos' own class, fitted to the other demo, held out
    with pytest.raises(VicError, match="ds2: 1 demo, too few to cross-validate"):
        choose_k_cv(parts[:1], "ds2")


def test_the_default_fit_cuts_the_idle_head_at_the_onset_the_demos_tremor_gives(tmp_path) -> None:
    """``[vic] seds_onset_s = "auto"`` (the default) is the window of ``onset_window_s`` on
    the fit's own phased demos: the same DS as that window set by hand, and not the DS of
    the idle head kept (``seds_onset_s = 0``, the default before issue 13l)."""
    from cutpipe.core.artifacts import open_artifact
    from cutpipe.vic.demos import phased_demos
    from cutpipe.vic.fit import fit_vic
    from cutpipe.vic.params import VicParams
    from tests.learn.synthetic import aligned_arrays, write_aligned

    aligned = open_artifact(write_aligned(tmp_path, aligned_arrays(7, 3, 300)).path)
    auto_arrays, rep = fit_vic(aligned, VicParams())
    window, band = onset_window_s(phased_demos(aligned, VicParams().phase_params()))
    assert window > 0.0
    assert rep["seds_onset"] == {"onset_s": window, "how": "auto", "tremor_hz": list(band)}
    set_arrays, _ = fit_vic(aligned, VicParams(seds_onset_s=window))
    kept_arrays, kept = fit_vic(aligned, VicParams(seds_onset_s=0.0))
    for k in ("ds2_means", "ds1_means", "ds3_means"):
        np.testing.assert_array_equal(auto_arrays[k], set_arrays[k])
    a, b = auto_arrays["ds2_means"], kept_arrays["ds2_means"]
    assert a.shape != b.shape or not np.allclose(a, b)
    assert kept["seds_onset"] == {"onset_s": 0.0, "how": "set"}
