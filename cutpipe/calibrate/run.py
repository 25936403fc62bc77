"""The runner of the calibrate stage: ingest if needed, then calibrate into the store."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cutpipe.calibrate.params import CalibrateParams, calibrate_params
from cutpipe.calibrate.stage import ONLY, calibrate
from cutpipe.core.artifacts import MANIFEST, Artifact, InputRef, Store, open_artifact
from cutpipe.core.config import Config
from cutpipe.core.errors import CalibrationError
from cutpipe.core.progress import Progress
from cutpipe.ingest.run import run_ingest

__all__ = ["CALIBRATE_VERSION", "calibrate_stage_params", "run_calibrate"]

#: Bumped when the stage's output changes for the same inputs and parameters.
CALIBRATE_VERSION = 1


def calibrate_stage_params(
    config: Config, params: CalibrateParams, only: str | None
) -> dict[str, Any]:
    """Everything that determines the calibration artifact (hashed into its key)."""
    out = config.params_of("marker", "T_flange_sensor", "sensor_frame")
    out["calibrate"] = {**params.as_dict(), "only": only, "version": CALIBRATE_VERSION}
    return out


def run_calibrate(
    store: Store,
    source: Path,
    config: Config,
    only: str | None = None,
    progress: Progress | None = None,
) -> tuple[Artifact, bool]:
    """Calibrate from a raw recording (ingested first) or a ``recording`` artifact folder.

    Parameters
    ----------
    store : Store
        Where the recording (if ingested here) and the calibration artifact go.
    source : Path
        A recording file or bag folder, or a ``recording`` artifact folder.
    config : Config
    only : {"hand-eye", "gravity"} or None
    progress : Progress, optional

    Returns
    -------
    artifact, skipped : skipped is True when an identical calibration was reused
    """
    if only is not None and only not in ONLY:
        raise CalibrationError(f"--only must be one of {', '.join(ONLY)}, got {only!r}")
    params = calibrate_params(config)
    source = Path(source)
    if source.is_dir() and (source / MANIFEST).is_file():
        recording = open_artifact(source, "recording")
    else:
        recording, _ = run_ingest(store, source, config, progress)
    prog = progress or Progress()
    ref = InputRef(str(source), recording.content_hash)

    def compute() -> Any:
        prog.start("calibrate", 1)
        data = calibrate(recording, config, params, only)
        prog.advance(1)
        return data

    stage_params = calibrate_stage_params(config, params, only)
    return store.run("calibration", stage_params, {"recording": ref}, compute)
