"""Settings for the whole suite.

Hypothesis' per-example deadline is off: a test asserts results, never speed
(speed is measured in bench/), and on a loaded 2-core machine a store write can
take longer than the default 200 ms without anything being wrong.
"""

import pytest
from hypothesis import settings

from cutpipe.core.artifacts import Artifact

settings.register_profile("cutpipe", deadline=None)
settings.load_profile("cutpipe")


@pytest.fixture(scope="session")
def vic_skill7(tmp_path_factory: pytest.TempPathFactory) -> Artifact:
    """The small synthetic skill with a variable-impedance part (seed 7, 3 demos, 300
    samples, default config), fitted once for every test that simulates it."""
    from cutpipe.core.artifacts import Store
    from cutpipe.core.config import Config
    from cutpipe.learn.run import run_fit
    from tests.learn.synthetic import aligned_arrays, write_aligned

    root = tmp_path_factory.mktemp("vic_skill7")
    aligned = write_aligned(root, aligned_arrays(7, 3, 300))
    skill, _ = run_fit(Store(root), aligned.path, Config())
    assert (skill.path / "vic.npz").is_file()
    return skill
