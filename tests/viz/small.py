"""A small store of every artifact kind, built once per session from the generator."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cutpipe.align.run import run_align
from cutpipe.calibrate.run import run_calibrate
from cutpipe.core.artifacts import Artifact, Store
from cutpipe.core.config import Config
from cutpipe.ingest.run import run_ingest
from cutpipe.learn.run import run_fit
from cutpipe.pipeline import load_pipeline
from cutpipe.sim.run import run_simulate
from cutpipe.synth import CalibrationParams, DemoParams, generate_calibration, generate_demos

SEED = 3
CALIBRATION = CalibrationParams(
    n_poses=15, dwell_s=1.0, move_s=0.5, camera_rate_hz=6.0, wrench_rate_hz=200.0, scale=0.4
)
DEMOS = DemoParams(duration_s=2.5, pad_s=0.3, camera_rate_hz=10.0, wrench_rate_hz=200.0, scale=0.4)
#: The small pipeline's config: the plumbing of every stage, not the variable-impedance fit
#: (tests/vic and tests/sim/test_vic_simulate fit and simulate that on their own sets).
FIT = (
    "[ingest]\nworkers = 1\n[fit]\ncomponents = 4\nn_basis = 30\nlatent_dim = 1\n"
    "[vic]\nenabled = false\n"
)


def write_recordings(out: Path) -> Path:
    """The recordings, their cutpipe config and a pipeline file of one scenario; its path."""
    cal = generate_calibration(out / "calibration", seed=SEED, params=CALIBRATION, stem="cal")
    generate_demos(out / "demos", seed=SEED, n_demos=3, params=DEMOS)
    truth = json.loads((out / "calibration" / "cal.truth.json").read_text())
    rows = ", ".join("[" + ", ".join(str(v) for v in r) + "]" for r in truth["T_flange_sensor"])
    (out / "cutpipe.toml").write_text(f"[tool]\nT_flange_sensor = [{rows}]\n" + FIT)
    pipe = out / "pipeline.toml"
    pipe.write_text(
        'config = "cutpipe.toml"\nstore = "store"\n'
        f'calibration = "calibration/{Path(cal).name}"\n'
        '[[scenario]]\nname = "small"\ndemos = ["demos/*.mcap"]\n'
    )
    return pipe


def build_store(pipeline: Path, store: Store) -> dict[str, Artifact]:
    """Run every stage through the runners; one artifact of each kind."""
    pipe = load_pipeline(pipeline)
    cfg: Config = pipe.base_config()
    assert pipe.calibration is not None
    rec, _ = run_ingest(store, pipe.calibration, cfg)
    cal, _ = run_calibrate(store, rec.path, cfg)
    demos, aligned = run_align(store, list(pipe.scenarios[0].demos), cal.path, cfg)
    skill, _ = run_fit(store, aligned.path, cfg)
    sim, _ = run_simulate(store, skill.path, cfg, offsets="0:0.02:0.02")
    demo_rec, _ = run_ingest(store, pipe.scenarios[0].demos[0], cfg)
    return {
        "recording": demo_rec,
        "calibration_recording": rec,
        "calibration": cal,
        "demo": demos[0],
        "aligned_set": aligned,
        "skill": skill,
        "simulation": sim,
    }


@pytest.fixture(scope="session")
def small_pipeline(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_recordings(tmp_path_factory.mktemp("recordings"))


@pytest.fixture(scope="session")
def small_store(
    tmp_path_factory: pytest.TempPathFactory, small_pipeline: Path
) -> dict[str, Artifact]:
    return build_store(small_pipeline, Store(tmp_path_factory.mktemp("store")))
