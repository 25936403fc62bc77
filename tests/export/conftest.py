"""Small generated demos, ingested and aligned once per session, for the export tests.

Three demos of one scene and different lengths; the third is ingested without
its cam2 topic (a recording with one camera). The calibration is the
generator's truth, written as a calibration artifact.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from cutpipe.align import run_align
from cutpipe.core.artifacts import Artifact, ArtifactData, InputRef, Store
from cutpipe.core.config import config_from_dict
from cutpipe.ingest.run import run_ingest
from cutpipe.synth import DemoParams, generate_demos
from tests.align.truth import calibration_from_truth

SEED = 5
#: 10 Hz cameras, half-size images, short cuts: a few seconds to make.
PARAMS = DemoParams(duration_s=2.0, pad_s=0.3, scale=0.5, camera_rate_hz=10.0, wrench_rate_hz=250.0)


@dataclass
class Demos:
    recordings: list[Path]
    demos: list[Artifact]
    aligned: Artifact
    store: Store


@pytest.fixture(scope="session")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Demos:
    root = tmp_path_factory.mktemp("export")
    recs = generate_demos(root / "a", seed=SEED, n_demos=2, params=PARAMS)
    recs += generate_demos(root / "b", seed=SEED, n_demos=1, params=replace(PARAMS, duration_s=1.4))
    store = Store(root / "store")
    truth = json.loads(recs[0].with_suffix(".truth.json").read_text())
    tool = {"T_flange_sensor": truth["T_flange_sensor"]}
    cfg = config_from_dict({"tool": tool, "ingest": {"workers": 1}})
    one_cam = config_from_dict(
        {"tool": tool, "ingest": {"workers": 1}, "topics": {"cam2_image": "/no/cam2"}}
    )
    arts = [run_ingest(store, r, cfg if i < 2 else one_cam)[0] for i, r in enumerate(recs)]
    cal = store.write(
        ArtifactData("calibration", arrays={"calibration": calibration_from_truth(recs[0])}),
        key="0" * 64,
        params={},
        inputs={"truth": InputRef(str(recs[0]), "truth")},
    )
    demo_arts, aligned = run_align(store, [a.path for a in arts], cal.path, cfg)
    return Demos(recs, demo_arts, aligned, store)
