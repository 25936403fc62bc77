"""Fixtures of the simulate tests: a skill fitted from a synthetic aligned set."""

from __future__ import annotations

import pytest

from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import config_from_dict
from cutpipe.learn.run import run_fit
from tests.learn.synthetic import aligned_arrays, write_aligned


@pytest.fixture(scope="session")
def sim_skill(tmp_path_factory: pytest.TempPathFactory) -> Artifact:
    aligned = write_aligned(tmp_path_factory.mktemp("aligned"), aligned_arrays(0, 3, 120))
    cfg = config_from_dict({"fit": {"n_basis": 60, "components": 6}}, "test.toml")
    art, _ = run_fit(Store(tmp_path_factory.mktemp("skills")), aligned.path, cfg)
    return art
