"""Small generated demos, ingested once per test session, for the align tests."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import Config, config_from_dict
from cutpipe.ingest.run import run_ingest
from cutpipe.synth import DemoParams, generate_demos

#: 30 Hz cameras (the generator's default), shorter cuts and smaller images for speed.
FAST = DemoParams(duration_s=3.0, pad_s=0.4, scale=0.75, wrench_rate_hz=500.0)
#: Smaller still (20 Hz cameras, half-size images): DTW, foreign containers, wrench frames.
SMALL = DemoParams(duration_s=4.0, pad_s=0.4, scale=0.5, camera_rate_hz=20.0, wrench_rate_hz=250.0)


@dataclass
class Demos:
    recordings: list[Path]
    artifacts: list[Artifact]
    store: Store
    config: Config


def config() -> Config:
    return config_from_dict({"ingest": {"workers": 2}})


@pytest.fixture(scope="session")
def demos_of(tmp_path_factory: pytest.TempPathFactory) -> Callable[[int, int, DemoParams], Demos]:
    """Generate and ingest ``n`` demos of ``seed`` (cached per arguments)."""
    cache: dict[tuple[int, int, DemoParams], Demos] = {}

    def make(seed: int, n: int, params: DemoParams = FAST) -> Demos:
        key = (seed, n, params)
        if key not in cache:
            out = tmp_path_factory.mktemp(f"demos{seed}")
            recs = generate_demos(out, seed=seed, n_demos=n, params=params)
            store = Store(out / "store")
            cfg = config()
            arts = [run_ingest(store, r, cfg)[0] for r in recs]
            cache[key] = Demos(recs, arts, store, cfg)
        return cache[key]

    return make
