"""Fixtures of the calibrate tests: numerically synthesised sessions as recording artifacts."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cutpipe.core.artifacts import Artifact, ArtifactData, Store
from cutpipe.core.config import Config
from cutpipe.core.frames import invert_transform
from tests.calibrate.numeric import Session, make_session


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(mm, deg) between two transforms."""
    D = invert_transform(np.asarray(T_est)) @ np.asarray(T_true)
    return float(np.linalg.norm(D[:3, 3]) * 1e3), float(
        np.rad2deg(Rotation.from_matrix(D[:3, :3]).magnitude())
    )


def config_for(session: Session, **kw: object) -> Config:
    return Config(T_flange_sensor=tuple(map(tuple, session.T_flange_sensor)), **kw)  # type: ignore[arg-type]


@pytest.fixture(scope="session")
def recording_of(tmp_path_factory: pytest.TempPathFactory) -> Callable[[Session], Artifact]:
    """Write a session's tables as a ``recording`` artifact."""
    store = Store(tmp_path_factory.mktemp("recordings"))
    counter: list[int] = []

    def write(session: Session) -> Artifact:
        counter.append(1)
        key = hashlib.sha256(f"{id(session)}-{len(counter)}".encode()).hexdigest()
        return store.write(
            ArtifactData("recording", tables=session.tables), key=key, params={}, inputs={}
        )

    return write


@pytest.fixture(scope="session")
def session16() -> Session:
    return make_session(seed=3, n_poses=16)


@pytest.fixture(scope="session")
def store_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("store")
