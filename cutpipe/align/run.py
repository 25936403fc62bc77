"""The runner of the align stage: ingest if needed, check everything, then write."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cutpipe.align.errors import AlignError
from cutpipe.align.params import align_params
from cutpipe.align.stage import align_demo, align_set, check_calibration, check_recording
from cutpipe.core.artifacts import MANIFEST, Artifact, InputRef, Store, open_artifact
from cutpipe.core.config import Config
from cutpipe.core.progress import Progress
from cutpipe.ingest.run import run_ingest

__all__ = ["ALIGN_VERSION", "load_calibration", "run_align"]

#: Bumped when the stage's output changes for the same inputs and parameters.
ALIGN_VERSION = 4


def load_calibration(path: Path) -> tuple[dict[str, np.ndarray], Artifact]:
    """The arrays of a ``calibration`` artifact (its kind and schema version checked)."""
    path = Path(path)
    if not path.exists():
        raise AlignError(f"{path}: calibration artifact not found")
    art = open_artifact(path, "calibration")
    return art.arrays("calibration"), art


def _recording(store: Store, source: Path, config: Config, progress: Progress) -> Artifact:
    if source.is_dir() and (source / MANIFEST).is_file():
        return open_artifact(source, "recording")

    return run_ingest(store, source, config, progress)[0]


def run_align(
    store: Store,
    demos: Sequence[Path],
    calibration: Path,
    config: Config,
    progress: Progress | None = None,
) -> tuple[list[Artifact], Artifact]:
    """Align the demos of one scenario: one ``demo`` artifact each, one ``aligned_set``.

    Parameters
    ----------
    store : Store
    demos : list of Path
        Recordings (ingested here first) or ``recording`` artifact folders.
    calibration : Path
        A ``calibration`` artifact folder.
    config : Config
    progress : Progress, optional

    Every input is checked before anything of this stage is written, so a
    refused demo leaves no demo artifact of the others behind.
    """
    if not demos:
        raise AlignError("no demos given")
    prog = progress or Progress()
    params = align_params(config)
    cal, cal_art = load_calibration(calibration)
    check_calibration(cal, config, str(calibration))  # before any demo is ingested
    recordings = [_recording(store, Path(d), config, prog) for d in demos]
    frames = {}
    for rec in recordings:
        figures = check_recording(rec, params, "T_world_mocap" in cal)
        frames[str(rec.path)] = figures["wrench_frame_id"]
    if len(set(frames.values())) > 1:
        raise AlignError(
            "demos have wrench in different frames: "
            + ", ".join(f"{p}: {f}" for p, f in frames.items())
        )
    stage: dict[str, Any] = config.params_of("marker", "T_flange_sensor")
    stage["align"] = {**params.as_dict(), "version": ALIGN_VERSION}
    cal_ref = InputRef(str(calibration), cal_art.content_hash)
    prog.start("align", len(recordings) + 1)
    out = []
    for src, rec in zip(demos, recordings, strict=True):
        art, _ = store.run(
            "demo",
            stage,
            {"recording": InputRef(str(src), rec.content_hash), "calibration": cal_ref},
            lambda rec=rec: align_demo(rec, cal, config, params),  # type: ignore[misc]
        )
        out.append(art)
        prog.advance(1)
    inputs = {f"demo{i:03d}": InputRef(str(a.path), a.content_hash) for i, a in enumerate(out)}
    aligned, _ = store.run("aligned_set", stage, inputs, lambda: align_set(out, params))
    prog.advance(1)
    return out, aligned
