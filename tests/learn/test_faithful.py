"""The default fit is faithful: GMR reference within 1 mm of the demos' mean, any speed profile."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from cutpipe.learn.demos import demo_set_from_table
from cutpipe.learn.model import fit_latent_reference
from cutpipe.learn.params import FitParams
from cutpipe.learn.quality import latent_quality
from cutpipe.synth.demos import DemoParams
from tests.learn.synthetic import aligned_arrays

PROFILES = {
    "default": DemoParams(),
    "strong_warp": DemoParams(warp_amplitude=0.9, speed_jitter=0.3),
    "fast_unwarped": DemoParams(warp_amplitude=0.0, duration_s=4.0),
}


@pytest.mark.parametrize(
    ("profile", "seed"), [("default", 1), ("strong_warp", 3), ("fast_unwarped", 3)]
)
def test_default_reference_is_within_a_millimetre_of_the_mean(profile: str, seed: int) -> None:
    demos = demo_set_from_table(pa.table(aligned_arrays(seed, 6, 166, PROFILES[profile])), "gen")
    model = fit_latent_reference(demos, FitParams(), "gen")
    default = latent_quality(model, demos)
    assert default["gmr_vs_mean_m"] <= 1e-3
    # The depth of the cut, where the plate is placed and the tissue is cut through, follows
    # the mean everywhere in the contact (time slices alone undershoot at its corners).
    x_ref, _, _ = model.reference(demos.t_common)
    z_mean = demos.x_world.mean(axis=0)[:, 2]
    contact = z_mean < z_mean.min() + 0.003
    assert np.max(np.abs(x_ref[contact, 2] - z_mean[contact])) <= 1.5e-3
    # The former default (the paper's K = 10, k-means + EM) misses it on the same demos.
    paper = fit_latent_reference(demos, FitParams(components="paper"), "gen")
    assert paper.gmm.n_components == 10 and paper.gmm.method == "kmeans_em"
    assert latent_quality(paper, demos)["gmr_vs_mean_m"] > 1e-3
