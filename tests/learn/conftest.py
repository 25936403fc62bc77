"""Fixtures of the learn tests: aligned sets from the generator's truth, and their skills."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import Config
from cutpipe.learn.run import run_fit
from tests.learn.synthetic import aligned_arrays, write_aligned


@pytest.fixture(scope="session")
def arrays4() -> dict[str, np.ndarray]:
    return aligned_arrays(0, 4, 166)


@pytest.fixture(scope="session")
def aligned4(tmp_path_factory: pytest.TempPathFactory, arrays4: dict[str, np.ndarray]) -> Artifact:
    return write_aligned(tmp_path_factory.mktemp("aligned"), arrays4, calibration_hash="c" * 64)


@pytest.fixture(scope="session")
def skill4(tmp_path_factory: pytest.TempPathFactory, aligned4: Artifact) -> Artifact:
    art, _ = run_fit(Store(tmp_path_factory.mktemp("skills")), aligned4.path, Config())
    return art


@pytest.fixture()
def store(tmp_path: Path) -> Store:
    return Store(tmp_path / "store")
